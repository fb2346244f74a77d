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
from pydantic import AfterValidator, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from ..errors import ConfigError
from ..tracing import BACKENDS, default_backend
from .cameras import CameraConfig, camera_problem
from .figure import FigureConfig
from .limits import LimitsConfig, check_limits
from .messages import format_validation_error, with_source
from .output import OutputConfig
from .overlay import OverlayConfig
from . import panels as panel_options
from .panels import DepthPanelConfig, NdcPanelConfig
from .scene import SceneConfig
from .sweep import SweepConfig
from .theme import ThemeConfig, themed_defaults
from .types import PositiveInt, Strict, check_file_stem, named_in
from .yamlfile import MAX_YAML_DEPTH

class ImageConfig(Strict):
    width: PositiveInt = 960
    height: PositiveInt = 540
    samples: PositiveInt = 1
    seed: int = 0


class TraceConfig(Strict):
    refine: bool = True  # float64 re-intersection of every hit with its triangle
    # packets: Embree's 16-ray packets (falls back to embree, with a warning, where its library will not load);
    # embree: embreex's one-ray API; reference: float64 BVH, exact and slow (tests, accuracy studies)
    backend: Annotated[str, named_in(BACKENDS)] = default_backend()


#: More worker processes than any machine has cores is a typo.
MAX_WORKERS = 1024


class Config(Strict):
    name: Annotated[str, AfterValidator(check_file_stem)] = "projrender"
    output: OutputConfig = OutputConfig()
    image: ImageConfig = ImageConfig()
    scene: SceneConfig = SceneConfig()
    cameras: dict[str, CameraConfig]
    sweep: SweepConfig = SweepConfig()
    panels: list[str] = ["primary"]
    layout: Literal["row", "column", "grid"] = "row"
    overlay: OverlayConfig = OverlayConfig()
    ndc_panel: NdcPanelConfig = NdcPanelConfig()
    depth_panel: DepthPanelConfig = DepthPanelConfig()
    trace: TraceConfig = TraceConfig()
    figure: FigureConfig | None = None
    executor: Literal["local", "dask"] = "local"
    scheduler: str | None = None  # a dask.distributed scheduler address
    workers: Annotated[int, Field(ge=1, le=MAX_WORKERS)] = 1  # processes (local) or LocalCluster workers
    limits: LimitsConfig = LimitsConfig()
    theme: ThemeConfig = ThemeConfig()

    @model_validator(mode="before")
    @classmethod
    def _theme(cls, data: Any) -> Any:
        return themed_defaults(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _cameras_and_panels(self):
        if "primary" not in self.cameras:
            raise ValueError("cameras: a 'primary' camera is required")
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
