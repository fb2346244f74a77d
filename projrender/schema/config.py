"""The config's root: every section, and what holds across them (a primary
camera, panels that exist, cameras that render, resource limits); the
digest of what decides the frames; ``validate``.

Every mapping is strict (``types.Strict``). The schema stands on the maths
alone: it checks poses and frusta with the same functions that build the
matrices, so whatever validates can be rendered.
"""

from __future__ import annotations

import hashlib
import json
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from ..errors import ConfigError
from ..options import EXECUTORS, MAX_WORKERS
from ..tracing import BACKENDS, default_backend
from .cameras import CameraConfig, camera_problem
from .figure import FigureConfig
from .limits import LimitsConfig, check_limits
from .messages import format_validation_error, with_source
from .output import OutputConfig
from .overlay import OverlayConfig
from . import panels as panel_options
from .panels import DepthPanelConfig, NdcPanelConfig
from .pinned import PinnedConfig
from .scene import SceneConfig
from .sweep import SweepConfig
from .theme import ThemeConfig, themed_defaults
from .types import PathName, PositiveInt, Strict, named_in, path_name_problem
from .yamlfile import MAX_YAML_DEPTH

class ImageConfig(Strict):
    """The size and sampling of every panel, cameras and panel kinds alike."""

    width: PositiveInt = Field(960, description="Width of each panel, pixels.")
    height: PositiveInt = Field(540, description="Height of each panel, pixels.")
    samples: PositiveInt = Field(1, description="Samples per pixel, stratified and jittered, averaged in linear "
                                                "light; 1 traces each pixel's centre.")
    seed: int = Field(0, description="Seed of the samples' jitter (with `samples` above 1).")
    dpi: PositiveInt = Field(96, description="Pixels per inch of a frame, its physical size: a frame's SVG and "
                                             "PDF pages are width × 72 / dpi points wide (96: a pixel is a CSS "
                                             "pixel, 0.75 pt), and lengths given in pt, mm, cm or in are "
                                             "converted at it.")


class TraceConfig(Strict):
    """How rays are intersected with the triangles. Three backends take the
    same rays in the same rebased frame:

    - ``packets``: Embree's ray packets at the widest width the CPU traces
      natively (16 with AVX-512, 8 with AVX2, 4 with SSE), called
      through ctypes from numba kernels on the Embree library that the
      embreex wheel ships (no compiler needed); each pixel's ray is built in
      its lane, a packet is a tile of pixels (4×4, 4×2, 2×2): the fastest here (its
      speed against the others: docs/bench/README.md). Where that library
      cannot be loaded (not found, not Embree 4) it falls back to ``embree``
      with one line, ``warning: TracerFallback: packets tracing unavailable (...)``;
      ``PROJRENDER_EMBREE_LIBRARY`` points it at another Embree 4 library.
    - ``embree``: Embree's one-ray API, through embreex.
    - ``reference``: projrender's own float64 tracer (a median-split BVH
      traversed in numba, Möller–Trumbore in float64 with edges inclusive):
      exact to float64 and much slower, for tests and accuracy studies.

    Both Embree backends are robust and float32, and ``packets`` gives
    ``embree``'s answer for every pixel (the same triangle, t and normal, bit
    for bit), so their frames are identical: tested on every golden config
    and the stability cases. The few lanes that may be ties at a shared edge
    are traced again with the one-ray call, whose tie-break then decides.
    Against the reference, a test renders every golden config (coverage
    agrees on at least 99.9% of the pixels, refined depth to 1e-6), and the
    stability suite and the bench's hit-precision chart measure against it."""

    refine: bool = Field(True, description="Re-intersect every hit in float64 with the plane of the triangle "
                                           "the tracer reported (the depth AOV uses it).")
    backend: Annotated[str, named_in(BACKENDS)] = Field(
        default_backend(), description="The tracer: `packets`, `embree` or `reference`, or a backend registered "
                                       "by a plug-in.")


class Config(Strict):
    """The top level of a config file: one job. Every mapping is strict: a key
    it does not know is an error (with the closest known key as a suggestion),
    and so is a key given twice in one mapping (naming both lines). An error
    names the key and the rule, e.g.
    ``transition.yaml: sweep.vary.cameras.primary.O.to: must be in [0, 1], got 1.5``.

    Numbers must be finite, with |x| ≤ 1e15, unless a key says otherwise.
    The file must be UTF-8, nested at most 64 levels deep, with
    integers of at most 100 digits and at most 2,000,000 values once its
    aliases are expanded."""

    name: PathName = Field(
        "projrender", description="The job's name, a plain name (ASCII letters, digits, `_ + -`, at most 64 "
                                  "characters): outputs go to `outputs/<name>` and animations are named "
                                  "after it. A config file's default is its file name without the extension.")
    output: OutputConfig = Field(OutputConfig(), description="Where the files go and which are written.")
    image: ImageConfig = Field(ImageConfig(), description="The panels' size and sampling.")
    scene: SceneConfig = Field(SceneConfig(), description="The background, the shading and the objects.")
    cameras: Annotated[dict[str, CameraConfig], Field(
        description="The cameras by name: `primary` is required and is the camera the figures are about; any "
                    "other name is an observer. A name is a plain name, as the job's (it names files: "
                    "`aov/<camera>_NNNN.exr`), and not a panel kind's.")]
    sweep: SweepConfig = Field(SweepConfig(), description="How many frames, and what varies over them.")
    panels: list[str] = Field(["primary"], description="What a frame shows, in order, at least one: camera names "
                                                      "and panel kinds (`ndc`, `depth`).")
    layout: Literal["row", "column", "grid"] = Field("row", description="How the panels are arranged: `row`, "
                                                                         "`column` or `grid`.")
    overlay: OverlayConfig = Field(OverlayConfig(), description="What is drawn over the panels.")
    ndc_panel: NdcPanelConfig = Field(NdcPanelConfig(), description="Options of the `ndc` panel.")
    depth_panel: DepthPanelConfig = Field(DepthPanelConfig(), description="Options of the `depth` panel.")
    trace: TraceConfig = Field(TraceConfig(), description="The ray tracer.")
    figure: FigureConfig | None = Field(None, description="A sheet of frames at chosen values of O; null: no "
                                                          "figure.")
    executor: Literal[EXECUTORS] = Field("local", description="Where the frames are rendered: `local` "
                                                                    "(processes on this machine) or `dask`.")
    scheduler: str | None = Field(None, description="Address of a dask.distributed scheduler; giving one implies "
                                                    "`executor: dask`. Null: with dask, a LocalCluster. Used only "
                                                    "with `render --allow-scheduler-from-config`: a config file "
                                                    "must not choose the host its job is sent to.")
    workers: Annotated[int, Field(ge=1, le=MAX_WORKERS)] = Field(
        1, description="Worker processes, 1 to 1024: processes on this machine (`local`) or the LocalCluster's "
                       "workers (`dask` without a scheduler).")
    limits: LimitsConfig = Field(LimitsConfig(), description="Resource ceilings.")
    theme: ThemeConfig = Field(ThemeConfig(), description="Colours of the text, the backdrops and the overlays: "
                                                          "a theme's name or a mapping.")
    pinned: PinnedConfig = Field(PinnedConfig(), description="Sweep-level choices (the tessellation, the label "
                                                             "corners) given instead of made from the sweep; "
                                                             "written by `projrender serve`.")

    @model_validator(mode="before")
    @classmethod
    def _theme(cls, data: Any) -> Any:
        return themed_defaults(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _cameras_and_panels(self):
        for name in self.cameras:  # before anything uses a name as a path part
            problem = path_name_problem(name)
            if problem:
                raise ValueError(f"cameras: a camera's name {problem}")
        if "primary" not in self.cameras:
            raise ValueError("cameras: a 'primary' camera is required")
        if self.cameras["primary"].framing is not None:
            raise ValueError("cameras.primary.framing: the primary camera is what observers frame; give it a pose")
        if not self.panels:
            raise ValueError("panels: list at least one panel")
        for name in panel_options.PANEL_KINDS:
            if name in self.cameras:
                raise ValueError(f"cameras: '{name}' is a panel kind; give the camera another name")
        for i, p in enumerate(self.panels):
            if p not in self.cameras and p not in panel_options.PANEL_KINDS:
                raise PydanticCustomError("panel", "panels[{i}]: no camera or panel kind named '{p}' "
                                                   "(cameras: {names}; kinds: {kinds})",
                                          {"i": i, "p": p, "names": ", ".join(self.cameras),
                                           "kinds": ", ".join(panel_options.PANEL_KINDS)})
        return self

    @model_validator(mode="after")
    def _cameras_render(self):
        for name, c in self.cameras.items():
            problem = camera_problem(c, self.image.width, self.image.height)
            if problem:
                raise ValueError(f"cameras.{name}: {problem}")
        return self

    @model_validator(mode="after")
    def _figure_frames(self):
        for i, k in enumerate(self.figure.frames or [] if self.figure is not None else []):
            if k >= self.sweep.frames:
                raise ValueError(f"figure.frames[{i}]: frame {k} is not in the sweep (0 to {self.sweep.frames - 1})")
        return self

    @model_validator(mode="after")
    def _pinned(self):
        pinned = self.pinned.tessellation
        if pinned is not None and len(pinned) != len(self.scene.objects):
            raise ValueError(f"pinned.tessellation: {len(pinned)} entries for {len(self.scene.objects)} scene "
                             f"objects; give one per object")
        for name in self.pinned.labels or {}:
            if name not in self.panels:
                raise ValueError(f"pinned.labels.{name}: not a panel (panels: {', '.join(self.panels)})")
        return self

    @model_validator(mode="after")
    def _within_limits(self):
        check_limits(self)
        return self

    def digest(self) -> str:
        """sha256 of the canonical JSON of everything that decides the frames'
        files (not where they go, how they are scheduled, or what is made of
        them afterwards: animations and figures)."""
        data = self.model_dump(mode="json", by_alias=True)
        for key in NOT_IN_DIGEST:
            data.pop(key, None)
        for key in OUTPUT_NOT_IN_DIGEST:
            data["output"].pop(key, None)
        text = json.dumps(data, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


#: Keys that do not change any frame's files.
NOT_IN_DIGEST = ("figure", "executor", "scheduler", "workers", "limits")
OUTPUT_NOT_IN_DIGEST = ("dir", "animation", "fps", "gif_width", "explorer")


def validate(data: dict, prefix: str = "", source: str = "") -> Config:
    """Validate a raw mapping; ConfigError with key paths on failure (one
    line per problem, each starting with ``source``)."""
    try:
        with np.errstate(all="ignore"):  # overflow is judged by the rules, not printed by numpy
            return Config.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(with_source(source, format_validation_error(exc, prefix))) from None
    except RecursionError:
        raise ConfigError(with_source(source, f"nested too deeply (at most {MAX_YAML_DEPTH} levels)")) from None
