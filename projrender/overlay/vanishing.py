"""Vanishing points and the horizon in the primary panel (``overlay.vanishing``).

For each family of parallel scene edges (world direction d) the panel shows
where they meet: the exact image of (d, 0) under the frame's clip_from_world
(``maths.vanishing``). The family's visible crease edges are extended,
dashed, from their end nearer the point to it (their supporting lines pass
through it, since the picture of a line is a line); a point in the panel
gets a marker, one outside an arrow at the border with its distance from
the panel's centre in panel widths, one at infinity (every family at O = 1)
parallel extensions to the border and "at infinity". The horizon, the
vanishing line of the planes with the given normal, is drawn across the
panel unless it is the line at infinity. Every drawn extension is recorded
(family, start and end in raster pixels) for the sidecar.
"""

from __future__ import annotations

import math

import numpy as np

from ..drawing import labelboxes, labels, raster
from ..drawing.clip import liang_barsky
from ..drawing.labels import Label
from ..drawing.target import Target
from ..geometry.edges import EdgeSet
from ..maths import vanishing as vp
from ..maths.clipspace import display_from_clip
from ..maths.spaces import srgb_to_linear
from ..maths.tolerances import VANISHING_FAMILY_DEG
from . import eye as eyes
from .colours import Colours

#: The families' colours (linear RGB of sRGB #e4572e, #1b98e0, #e8c547).
FAMILY_SRGB = ((0.894, 0.341, 0.180), (0.106, 0.596, 0.878), (0.910, 0.773, 0.278),
               (0.6, 0.4, 0.8), (0.4, 0.8, 0.4), (0.9, 0.5, 0.7))
#: Dash (on, off) of the extensions, in line widths.
DASH_WIDTHS = (6.0, 4.0)


def family_colour(i: int) -> np.ndarray:
    """Family i's colour, linear RGB (3,)."""
    return srgb_to_linear(np.array(FAMILY_SRGB[i % len(FAMILY_SRGB)]))


def records(clip_from_world: np.ndarray, directions: list[np.ndarray], normal, width: int, height: int) -> dict:
    """The manifest's ``vanishing`` and ``horizon`` of one camera: for each
    direction its unit world ``direction``, ``point_h`` (x, y, w ndc),
    ``pixel`` (or None at infinity) and ``in_panel``; the horizon as a line
    (a, b, c) on raster pixels, None when there is none or it is at infinity."""
    out = []
    for d in directions:
        d = np.asarray(d, np.float64) / np.linalg.norm(d)
        h = vp.vanishing_point_h(clip_from_world, d)
        px = vp.point_pixel(h, width, height)
        inside = px is not None and bool(0 <= px[0] < width and 0 <= px[1] < height)
        out.append({"direction": d.tolist(), "point_h": h.tolist(), "pixel": None if px is None else px.tolist(),
                    "in_panel": inside})
    horizon = None
    if normal is not None:
        line = vp.horizon_h(clip_from_world, normal)
        if not vp.line_at_infinity(line):
            horizon = vp.line_in_pixels(line, width, height).tolist()
    return {"vanishing": out, "horizon": horizon}


def family_edges(edge_sets: list[EdgeSet], d: np.ndarray) -> np.ndarray:
    """The crease edges within VANISHING_FAMILY_DEG of direction d, as (n, 2, 3) world endpoints."""
    cos_family = math.cos(math.radians(VANISHING_FAMILY_DEG))
    out = []
    for es in edge_sets:
        e = es.edges[es.crease]
        a, b = es.vertices[e[:, 0]], es.vertices[e[:, 1]]
        v = b - a
        n = np.linalg.norm(v, axis=1)
        ok = (n > 0) & (np.abs(v @ d) >= cos_family * np.maximum(n, 1e-300))
        out.append(np.stack([a[ok], b[ok]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2, 3))


def draw(target: Target, edge_sets: list[EdgeSet], directions: list[np.ndarray], opts,
         size: int, colours: Colours) -> tuple[list[Label], list[dict]]:
    """Draw the vanishing overlay into the primary panel ``target``, whose
    traced depth decides which edge ends are seen. Returns the labels to
    place (a point's name, an arrow's distance) and the drawn extensions
    ({family, a, b, edge} raster pixels)."""
    w, h = target.width, target.height
    width = float(opts.width)
    dash = (DASH_WIDTHS[0] * max(width, 1.0), DASH_WIDTHS[1] * max(width, 1.0))
    out_labels, drawn = [], []
    normal = opts.horizon_normal
    if normal is not None:
        line = vp.horizon_h(target.clip_from_world, normal)
        if not vp.line_at_infinity(line):
            a, b = _across(vp.line_in_pixels(line, w, h), w, h)
            if a is not None and np.hypot(*(b - a)) > 0:
                raster.draw_screen_segments(target, a[None], b[None], np.append(colours.dim, 1.0), width=width)
                label = labelboxes.block("horizon", "horizon", [("horizon", size, labelboxes.FONT, colours.dim)],
                                         labelboxes.pad_for(size), colours.backdrop_opacity)
                left = a if a[0] <= b[0] else b
                label.candidates = [(int(left[0]) + 2, int(left[1]) - label.height - 2),
                                    (int(left[0]) + 2, int(left[1]) + 2)]
                out_labels.append(label)
    for i, d in enumerate(directions):
        d = np.asarray(d, np.float64) / np.linalg.norm(d)
        if target.eye_from_world[2, :3] @ d > 0:
            d = -d  # the way the lines recede: at infinity (O = 1) the extensions go where the point ran off to
        colour = np.append(family_colour(i), 1.0)
        point = vp.vanishing_point_h(target.clip_from_world, d)
        if vp.along_the_view(point, target.clip_from_world):
            continue  # a parallel camera looking along d: its lines are points, they meet nowhere
        pix = vp.point_pixel(point, w, h)
        ends = family_edges(edge_sets, d)
        starts, ends_px, edges_px = _extensions(target, ends, pix, point, w, h)
        if len(starts):
            raster.draw_screen_segments(target, starts, ends_px, colour, width=width, dash=dash)
            drawn += [{"family": i, "a": s.tolist(), "b": e.tolist(), "edge": g.tolist()}
                      for s, e, g in zip(starts, ends_px, edges_px)]
        out_labels.append(_point_label(target, i, point, pix, colour, size, colours))
    return [lb for lb in out_labels if lb is not None], drawn


def _extensions(seen: Target, ends: np.ndarray, pix, point, w: int, h: int):
    """From each family edge's end nearer the vanishing point (visible, in
    the panel) to the point, or at infinity to beyond the panel along the
    family's image direction: (n, 2) starts and ends in raster pixels, and
    (n, 2, 2) the edges' own pictures."""
    if not len(ends):
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2))
    flat = ends.reshape(-1, 3)
    ok, xy, z = raster.project_points(seen, flat)
    inside, visible = seen.centre_test(xy, z)
    good = (ok & inside & visible).reshape(-1, 2)
    xy = xy.reshape(-1, 2, 2)
    starts, stops, edges = [], [], []
    far = 4.0 * math.hypot(w, h)
    for k in range(len(ends)):
        if pix is not None:
            j = int(np.argmin(np.linalg.norm(xy[k] - pix, axis=1)))
            if good[k, j]:
                starts.append(xy[k, j])
                stops.append(np.asarray(pix, np.float64))
                edges.append(xy[k])
        else:  # parallel in the picture: on along the family's image direction, from the end that leads
            along = vp.image_direction(point, w, h)
            step = xy[k, 1] - xy[k, 0]
            j = 1 if step @ along >= 0 else 0
            if good[k, j]:
                starts.append(xy[k, j])
                stops.append(xy[k, j] + far * along)  # the leading end, on the way it leads
                edges.append(xy[k])
    return np.array(starts).reshape(-1, 2), np.array(stops).reshape(-1, 2), np.array(edges).reshape(-1, 2, 2)


def _point_label(target: Target, i: int, point, pix, colour, size: int, colours: Colours) -> Label | None:
    """The family's marker and label, or the arrow towards its point."""
    w, h = target.width, target.height
    text_colour = colour[:3]
    if pix is not None and 0 <= pix[0] < w and 0 <= pix[1] < h:
        raster.draw_screen_discs(target, np.asarray(pix)[None], colour, 4.0)
        label = labelboxes.block("vanishing", "vanishing point", [("vanishing point", size, labelboxes.FONT,
                                                                   text_colour)],
                                 labelboxes.pad_for(size), colours.backdrop_opacity)
        keep = (int(pix[0]) - 5, int(pix[1]) - 5, int(pix[0]) + 6, int(pix[1]) + 6)
        label.keep_out = [keep]
        label.candidates = labels.around(keep, label.width, label.height, (2, size))
        return label
    centre = np.array([w / 2.0, h / 2.0])
    if pix is not None:
        toward = np.asarray(pix, np.float64)
        text = f"vanishing point: {np.linalg.norm(toward - centre) / w:.1f} widths"
    else:
        toward = centre + 1e6 * vp.image_direction(point, w, h)
        text = "vanishing point: at infinity"
    arrow = eyes.arrow_shape(toward, w, h, max(6.0, size * 0.6))
    eyes.draw_arrow(target, arrow, colour)
    label = labelboxes.block("vanishing", text, [(text, size, labelboxes.FONT, text_colour)],
                             labelboxes.pad_for(size), colours.backdrop_opacity)
    label.keep_out = [arrow.box]
    label.candidates = labels.around(arrow.box, label.width, label.height, (2, size))
    return label


def _across(line, w: int, h: int):
    """Where the pixel line a*x + b*y + c = 0 (unit (a, b)) crosses the
    panel: its ends (2,) each, or (None, None); the shared Liang-Barsky clip
    of a segment longer than the panel laid along it."""
    a, b, c = line
    foot, along = -c * np.array([a, b]), np.array([-b, a])  # the line's point nearest the origin, its direction
    reach = abs(c) + math.hypot(w, h)
    p, q = (foot - reach * along)[None], (foot + reach * along)[None]
    s0, s1, ok = liang_barsky(p, q, 0.0, float(w), 0.0, float(h))
    if not ok[0]:
        return None, None
    return p[0] + s0[0] * (q[0] - p[0]), p[0] + s1[0] * (q[0] - p[0])


def ndc_marks(clip_from_world: np.ndarray, directions: list[np.ndarray], normal) -> tuple[list, np.ndarray | None]:
    """The vanishing points in display space at divide 1 (ndc: x_n, y_n,
    -z_n), where they are finite: [(family, (3,) point)], each direction
    taken the way it recedes (w > 0); and the horizon there as a (2, 3)
    segment across the cube (x_n from -1 to 1), or None. A point at
    infinity (w = 0) has no place in ndc."""
    points = []
    for i, d in enumerate(directions):
        d = np.asarray(d, np.float64) / np.linalg.norm(d)
        clip = np.asarray(clip_from_world, np.float64) @ np.append(d, 0.0)
        if vp.at_infinity(clip[[0, 1, 3]]):
            continue
        if clip[3] < 0:
            clip = -clip  # the receding direction: in front of the eye
        points.append((i, display_from_clip(clip[None], 1.0)[0]))
    horizon = None
    if normal is not None:
        n = np.asarray(normal, np.float64) / np.linalg.norm(normal)
        d1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 0.0, 1.0])
        ends = []
        for d in (d1, np.cross(n, d1)):
            clip = np.asarray(clip_from_world, np.float64) @ np.append(d / np.linalg.norm(d), 0.0)
            if vp.at_infinity(clip[[0, 1, 3]]):
                break
            ends.append(display_from_clip((clip if clip[3] > 0 else -clip)[None], 1.0)[0])
        if len(ends) == 2 and abs(ends[1][0] - ends[0][0]) > 0:
            a, b = ends
            t0, t1 = ((-1.0 - a[0]) / (b[0] - a[0]), (1.0 - a[0]) / (b[0] - a[0]))
            horizon = np.array([a + t0 * (b - a), a + t1 * (b - a)])
    return points, horizon
