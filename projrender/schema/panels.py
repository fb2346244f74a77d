"""Options of the panel kinds: ``ndc_panel`` and ``depth_panel``, and the
names ``panels:`` accepts besides cameras (``PANEL_KINDS``; the panel
registry adds every kind registered later)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, model_validator

from ..maths import spaces
from ..maths.depthbuffer import DEPTH_FORMATS
from .types import Strict, Title, Unit, Vec3, check_finite, check_fov

#: Names of panel kinds ``panels:`` accepts besides cameras: the built-in ones
#: (their sections are below); ``panels.register`` adds any other kind.
PANEL_KINDS = ["ndc", "depth"]


class NdcPanelConfig(Strict):
    """The ``ndc`` panel: the scene as P(O) maps it into the canonical view
    volume (the report's eq. 2), seen by the panel's own camera in display
    space (x_n, y_n, −z_n), where the ndc cube is [−1, 1]³; with the cube, and
    the same sampled rays and hits as the observers. Every projection ray is
    parallel to z there, at every O.

    Method: each world triangle is mapped to clip space, clipped against the
    six planes −w ≤ x, y, z ≤ w (so nothing behind the eye is divided), and
    its vertices divided by w. A projective map keeps straight lines
    straight, so tracing the warped mesh (a fresh Embree scene per frame) is
    exact."""

    eye: Vec3 = Field((3.4, 2.6, 4.6), description="Where the panel's camera stands, display space.")
    target: Vec3 = Field((0.0, 0.0, 0.0), description="The point it looks at, display space; not the eye.")
    up: Vec3 = Field((0.0, 1.0, 0.0), description="Its up direction; not parallel to the view direction.")
    fov_y: Annotated[float, AfterValidator(check_finite), AfterValidator(check_fov)] = Field(
        40.0, description="Its vertical field of view in degrees, in (0, 180).")
    stage: Literal["clip", "ndc"] | None = Field(None, description="`clip` is short for `divide: 0`, `ndc` for "
                                                                   "`divide: 1`; not with `divide`.")
    divide: Unit = Field(1.0, description="The t of the divide shown, xyz_c / w_c^t: 0 clip space, 1 ndc. Sweep it "
                                          "to animate the divide; for 0 < t < 1 the vertices are exact and the "
                                          "triangles between them straight, an approximation.")
    title: Title | None = Field(None, description="The panel's title (one line); null: `ndc`, `clip space` or "
                                                  "the divide shown.")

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
    """The ``depth`` panel: z_n against eye depth for the current O (P(0) and
    P(1) dashed), the sampled hits, and on a log axis the smallest depth step
    a depth buffer can tell apart, step(stored) / |d stored / d depth|; for
    unorm at O = 0 that is z²(f − n) / (f·n·(2^N − 1)). The formats, with z_n
    in OpenGL's [−1, 1]:

    | format | stored value | step |
    |---|---|---|
    | ``unorm16``, ``unorm24`` | window depth (z_n + 1)/2, fixed point | 1/(2^N − 1) |
    | ``float32`` | (z_n + 1)/2 computed directly as float32 ([0, 1] depth) | float32 spacing |
    | ``float32-reversed`` | 1 − (z_n + 1)/2 (near 1, far 0) computed directly: D3D, or OpenGL with ``glClipControl(GL_ZERO_TO_ONE)`` | float32 spacing |
    | ``float32-reversed-gl`` | reversed in OpenGL's [−1, 1] without clip control: z_n (near +1, far −1) rounded to float32 first, then mapped | the larger of the stored value's spacing and half of z_n's |

    Without clip control, z_n near −1 keeps float32's spacing at 1 (2⁻²⁴),
    so reversing gains nothing far away: at z = 500 (n = 0.1, f = 1000) the
    step is 1.8e-5 with clip control and 7.5e-2 without. The float32 spacing
    is taken on the side where the stored values lie (below 1 at 1: no 2×
    jump at the end); stored values within 1e-12 of 0 or 1 count as the end
    (float64's rounding of z_n does not move it), and a stored 0 is followed
    by FLT_MIN (subnormals are flushed). The step at a stored 0 (the far end
    reversed, the near end otherwise) is bounded by FLT_MIN alone and is not
    drawn; the log axis spans whole decades around the rest. The numbers
    behind the chart (400 depths from n to f: ``depth``, ``z_n``, ``stored``,
    ``resolution``, ``shown``, ``resolution_axis``, the P(0) and P(1) curves
    and the hits) go into the frame's sidecar as ``depth_chart``."""

    format: Literal[DEPTH_FORMATS] = Field("unorm24", description="The depth buffer charted: `unorm16`, "
                                                                  "`unorm24`, `float32`, `float32-reversed` or "
                                                                  "`float32-reversed-gl`.")
    title: Title | None = Field(None, description="The chart's title (one line); null: `depth: z_n against eye "
                                                  "depth, O = ...`.")
