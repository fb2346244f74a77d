"""``pinned``: the choices projrender otherwise makes from a whole sweep,
written out so that one frame renders exactly as it did in its sweep.

Three things in a frame depend on the other frames of its sweep: the
tessellation (fine enough for the closest view of any frame,
``geometry.scene``), the origin of the float32 frame Embree traces in (the
centre of what any frame's cameras see, ``geometry.frame32``) and the
corners of the panels' labels (chosen over a few frames so that they keep
still, ``pipeline.sweepplan``). A config with ``pinned`` takes them as
given instead. ``projrender serve`` writes them
into every state it renders, so that the state's YAML, rendered by
``projrender.frame`` or as a sweep of keyframes, gives the page's pixels;
a user rarely writes them by hand.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..drawing.labelplan import CORNERS, PRIORITY
from .types import Positive, Strict, Vec3

Corner = Literal[CORNERS]
LabelKind = Literal[PRIORITY]


class PinnedPanel(Strict):
    """One panel's label plan: where its corner labels go."""

    corners: dict[LabelKind, Corner] = Field(default_factory=dict, description="The corner of each corner label "
                                             "(`matrix`, `legend`, `key`, `title`): `lt`, `rt`, `lb` or `rb`.")
    strip: list[LabelKind] = Field(default_factory=list, description="The labels shown in the strip under the "
                                                                     "panels instead of a corner.")
    eye_side: int | None = Field(None, ge=0, le=7, description="The side of the virtual eye its label keeps "
                                                               "(0-7, clockwise from the right); null: any.")


class PinnedConfig(Strict):
    """Sweep-level choices given instead of made; null: made from the sweep."""

    tessellation: list[Positive | None] | None = Field(
        None, description="Per scene object, in order: the chord tolerance its curves are tessellated to, in "
                          "its own units (null: from the cameras); one entry per object.")
    origin: Vec3 | None = Field(None, description="The origin of the float32 frame the tracer works in, world "
                                                 "coordinates; null: the centre of what the cameras see.")
    labels: dict[str, PinnedPanel] | None = Field(
        None, description="Per panel: its label plan. Null: planned over the sweep.")
