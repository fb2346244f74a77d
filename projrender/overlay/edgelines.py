"""Feature edges (``overlay.edges``): the engineering drawing's lines.

Each panel's camera sees the scene's crease edges (faces meeting at more
than the crease angle, and boundaries) and its silhouette edges (between a
face turned towards the camera's centre of projection and one turned away:
for P(O) that is the virtual eye, a direction at O = 1). Their visible parts
are drawn solid and their hidden parts dashed, each decided pixel by pixel
against the panel's traced depth (the rasteriser's depth test, with the
bias that keeps a line on its own surface visible). Tessellation edges of
smooth surfaces are neither creases nor, away from the outline, silhouettes.
"""

from __future__ import annotations

import numpy as np

from ..drawing import raster
from ..drawing.target import Target
from ..geometry.edges import EdgeSet, creases, silhouette
from ..maths.camera import Camera

#: The hidden edges' dash (on, off), in line widths.
HIDDEN_DASH_WIDTHS = (4.0, 3.0)


def panel_edges(edge_sets: list[EdgeSet], camera: Camera, crease_angle: float) -> np.ndarray:
    """(n, 2, 3) world endpoints of the edges ``camera`` draws: creases at
    ``crease_angle`` degrees and its silhouette."""
    c = camera.center_of_projection_h()
    out = []
    for es in edge_sets:
        sil = silhouette(es, c[:3] / c[3] if abs(c[3]) > 0 else None, None if abs(c[3]) > 0 else c[:3])
        keep = creases(es, crease_angle) | sil
        e = es.edges[keep]
        out.append(np.stack([es.vertices[e[:, 0]], es.vertices[e[:, 1]]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2, 3))


def draw(target: Target, edge_sets: list[EdgeSet], camera: Camera, opts, colour, dim, space=None) -> int:
    """Draw the feature edges seen by ``camera`` into ``target`` (its traced
    depth decides what is hidden): visible solid in ``colour``, hidden dashed
    in ``dim`` (linear RGB), each as ``opts`` asks. ``space``: maps world
    points (n, 3) to the panel's space (the ndc panel's warp: lines stay
    lines; NaN behind the eye, left out). Returns the edges drawn."""
    edges = panel_edges(edge_sets, camera, opts.crease_angle)
    if space is not None and len(edges):
        edges = space(edges.reshape(-1, 3)).reshape(-1, 2, 3)
        edges = edges[np.isfinite(edges).all(axis=(1, 2))]
    if not len(edges):
        return 0
    width = float(opts.width)
    if opts.hidden == "dashed":
        dash = (HIDDEN_DASH_WIDTHS[0] * width, HIDDEN_DASH_WIDTHS[1] * width)
        raster.draw_segments(target, edges[:, 0], edges[:, 1], np.append(dim, 1.0), width=width, dash=dash,
                             depth_test="hidden")
    if opts.visible:
        raster.draw_segments(target, edges[:, 0], edges[:, 1], np.append(colour, 1.0), width=width)
    return len(edges)
