"""Options of the panel kinds: ``ndc_panel`` and ``depth_panel``, and the
names ``panels:`` accepts besides cameras (``PANEL_KINDS``; the panel
registry adds every kind registered later)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, model_validator

from ..maths import spaces
from ..maths.depthbuffer import DEPTH_FORMATS
from .types import Strict, Unit, Vec3, check_finite, check_fov

#: Names of panel kinds ``panels:`` accepts besides cameras: the built-in ones
#: (their sections are below); ``panels.register`` adds any other kind.
PANEL_KINDS = ["ndc", "depth"]


class NdcPanelConfig(Strict):
    """The canonical view volume panel: the scene as P(O) maps it, seen by its
    own camera in display space (x_n, y_n, -z_n), where the ndc cube is [-1, 1]^3."""

    eye: Vec3 = (3.4, 2.6, 4.6)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: Annotated[float, AfterValidator(check_finite), AfterValidator(check_fov)] = 40.0
    stage: Literal["clip", "ndc"] | None = None  # shorthand for divide 0 or 1
    divide: Unit = 1.0  # xyz_c / w_c^divide: 0 clip space, 1 ndc; sweep it to animate the divide

    @model_validator(mode="before")
    @classmethod
    def _stage_is_a_divide(cls, data: Any) -> Any:
        """``stage: clip`` is ``divide: 0`` and ``stage: ndc`` is ``divide: 1`` (the model stays frozen)."""
        if isinstance(data, dict) and data.get("stage") in ("clip", "ndc"):
            if "divide" in data:
                raise ValueError("give stage or divide, not both")
            data = {**data, "divide": 0.0 if data["stage"] == "clip" else 1.0}
        return data

    @model_validator(mode="after")
    def _pose(self):
        try:
            spaces.look_at(self.eye, self.target, self.up)
        except ValueError as exc:
            raise ValueError(f"eye/target/up: {exc}") from None
        return self


class DepthPanelConfig(Strict):
    """The depth panel: z_n against eye depth, and a depth buffer's resolution."""

    format: Literal[DEPTH_FORMATS] = "unorm24"
