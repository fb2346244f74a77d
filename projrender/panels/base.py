"""Panel kinds: what each kind of panel is and how it draws, and their registry.

A panel named in ``panels:`` is either a camera (``primary`` or an observer,
``panels/camera.py``) or a panel kind (``ndc``, ``depth``, one module each).
Each kind declares, in one ``PanelKind`` subclass that its module registers
(``register``, or ``register_camera`` for the two camera kinds):

- ``name``: the name listed in ``panels:`` (camera panels: the camera's name);
- ``config_key``: its config section (``cfg.ndc_panel``), or None; the
  section's model is part of the schema (``schema/panels.py``);
- ``matrix_priority``: whether it may carry the live matrix P(O) (None: never)
  and its rank (lowest first; ties go to the panel listed first);
- ``corner_labels``: whether it places a title, the matrix or a legend in
  its corners (``overlay.draw``), which the sweep's label plan then chooses;
- ``uses_samples``, ``files``, ``writes_sidecar`` and ``sidecar``: whether it
  shows the primary camera's sampled rays, the extra files of a frame it
  writes (besides its PNG), and whether and what it adds to the rays sidecar;
- ``trace(job, cfg, cameras, options) -> View | None``: what the panel traces
  of its own (the ndc panel's warped scene), or None; ``frame.renderer.trace_views``
  calls it with the camera panels, so a frame drawn again with other
  overlays (the explorer's layers) does not trace again;
- ``draw(ctx, name) -> (image (H, W, 3) float32 linear, PanelLayout)``,
  taking the frame's ``FrameContext``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..drawing.labels import PanelLayout
from ..maths.camera import Camera
from ..overlay.rays import RaySamples
from ..registry import Registry
from ..schema import panels as panel_options
from ..schema.config import Config
from ..schema.types import path_name_problem


@dataclass(frozen=True)
class FrameContext:
    """What every panel of one frame is drawn from (built once per frame).

    job : frame.jobs.Job; cfg : the frame's Config; cameras : every camera of
    the frame, by name; views : views.View per camera panel (depth: inf where
    nothing was hit) and per panel kind that traces (``PanelKind.trace``); samples : the primary camera's sampled rays, or None;
    primary_image : (H, W, 3) float32 linear, the primary camera's picture
    over the background (never drawn on); background : (3,) linear; size :
    label text size (px); bounds : the scene's bounding sphere (centre (3,),
    radius); far_depth : eye depth of the drawn far face; matrix : (P(O), the
    previous frame's P(O) or None), shown in the panel named ``matrix_panel``;
    plan : where each panel's corner labels go, chosen once for the sweep."""

    job: Any
    cfg: Config
    cameras: dict[str, Camera]
    views: dict[str, Any]
    samples: RaySamples | None
    primary_image: np.ndarray
    background: np.ndarray
    size: int
    bounds: tuple[np.ndarray, float]
    far_depth: float
    matrix: tuple[np.ndarray, np.ndarray | None]
    matrix_panel: str | None
    plan: dict = field(default_factory=dict)  # panel -> drawing.labelplan.PanelPlan: the sweep's corners
    extensions: list = field(default_factory=list)  # the vanishing extensions drawn ({family, a, b} px)
    given: dict = field(default_factory=dict)  # panel -> labels.PanelLayout the text follows (renderer.text_layouts)

    @property
    def primary(self) -> Camera:
        return self.cameras["primary"]

    def matrix_in(self, name: str) -> tuple | None:
        """The live matrix if panel ``name`` carries it, else None."""
        return self.matrix if self.matrix_panel == name else None


class PanelKind:
    """One kind of panel (see the module docstring). Subclass, then ``register``."""

    name: str = ""
    config_key: str | None = None
    matrix_priority: int | None = None
    uses_samples: bool = True
    corner_labels: bool = False  # draws a title, matrix or legend in its corners (the sweep's label plan)

    def files(self, cfg: Config, name: str, number: str) -> dict[str, str]:
        """Extra files of a frame (key -> path relative to the output folder;
        ``number`` is the frame's zero-padded index, ``0012``). The PNG of a separate panel, the
        sidecar and the vector files are the pipeline's."""
        return {}

    def writes_sidecar(self, cfg: Config) -> bool:
        """Whether a frame with this panel writes the rays sidecar."""
        return self.uses_samples and cfg.overlay.rays.show

    def sidecar(self, job, cfg: Config, primary: Camera, samples: RaySamples | None) -> dict:
        """Extra keys of the frame's sidecar (the numbers the panel shows)."""
        return {}

    def trace(self, job, cfg: Config, cameras: dict[str, Camera], options: dict):
        """The View of what this panel traces itself, or None (most panels
        draw over the cameras' views). ``options``: render_view's keywords
        for the frame (samples, seed, ambient, refine, object_index, timings)."""
        return None

    def draw(self, ctx: FrameContext, name: str) -> tuple[np.ndarray, PanelLayout]:
        raise NotImplementedError(f"panel kind {self.name!r} does not say how it draws")


#: Panel kinds by name (the camera kinds are found through ``kind_of``).
PANELS = Registry("panel kind")
#: The two camera kinds: "primary" (the primary camera's own panel) and "observer" (any other camera).
CAMERA_KINDS: dict[str, PanelKind] = {}


def register(kind: PanelKind) -> PanelKind:
    """Add a panel kind to PANELS (and its name to the names ``panels:``
    accepts, ``schema.panels.PANEL_KINDS``). Its name must be new, it must say
    how it draws, and its ``config_key``, if any, must be a section of the
    config."""
    _check(kind)
    if kind.config_key is not None and Config.model_fields.get(kind.config_key) is None:
        raise ValueError(f"panel kind {kind.name!r}: config has no section {kind.config_key!r}")
    PANELS.register(kind.name, kind)
    if kind.name not in panel_options.PANEL_KINDS:
        panel_options.PANEL_KINDS.append(kind.name)
    return kind


def register_camera(role: str, kind: PanelKind) -> PanelKind:
    """Set the kind of camera panels of ``role``: "primary" or "observer"."""
    if role not in ("primary", "observer") or role in CAMERA_KINDS:
        raise ValueError(f"camera panel role {role!r}: primary or observer, once each")
    _check(kind)
    CAMERA_KINDS[role] = kind
    return kind


def _check(kind: PanelKind) -> None:
    if not kind.name or kind.name in PANELS:
        raise ValueError(f"panel kind {kind.name!r}: give it a new name")
    problem = path_name_problem(kind.name)  # it names files: panels/<name>/ and its own
    if problem:
        raise ValueError(f"panel kind: the name {problem}")
    if type(kind).draw is PanelKind.draw:
        raise TypeError(f"panel kind {kind.name!r}: define draw(ctx, name)")


def kind_of(cfg: Config, name: str) -> PanelKind:
    """The kind of panel ``name`` in a frame with config ``cfg``: the primary
    camera's, an observer's (any other camera) or a registered kind."""
    if name == "primary":
        return CAMERA_KINDS["primary"]
    if name in cfg.cameras:
        return CAMERA_KINDS["observer"]
    return PANELS.get(name)


def matrix_panel(cfg: Config) -> str | None:
    """The panel that shows the live matrix: the lowest ``matrix_priority``
    among the listed panels, the first listed on a tie (None: no panel may)."""
    ranked = [(kind_of(cfg, p).matrix_priority, i, p) for i, p in enumerate(cfg.panels)]
    ranked = [r for r in ranked if r[0] is not None]
    return min(ranked)[2] if ranked else None
