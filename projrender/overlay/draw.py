"""The primary camera's overlays drawn into a panel (its own, an observer's,
the ndc panel's), and the panel's text placed by one solver on top.

World points go through a ``space`` into the target's 3-D space first (the
identity for camera panels, the P(O) warp for the ndc panel), so one
function draws the primary camera at work in every kind of panel. Text boxes
are built by ``drawing.labelboxes`` and placed by ``drawing.labels.solve``.
"""

from __future__ import annotations

import functools

import numpy as np

from ..drawing import labelboxes, labelplan, labels, raster
from ..drawing.labelplan import PanelPlan
from ..drawing.labels import Box, Label, PanelLayout
from ..drawing.marks import record_base
from ..drawing.target import Target
from ..drawing.text import FONT, FONT_BOLD, MIN_TEXT_PX
from ..maths import clipspace
from ..maths.camera import Camera
from . import colours as col
from . import eye as eyes
from . import volume
from .colours import Colours, linear, ray_colors
from .rays import RaySamples, extension_rays

#: In the ndc panel the near face shows the primary image over the warped
#: scene it is made of: half transparent, so both are seen.
NDC_IMAGE_PLANE_OPACITY = 0.5


# ------------------------------------------------------------------ panels


def primary_panel(image: np.ndarray, primary: Camera, samples: RaySamples | None, opts, bounds,
                  size: int, matrix: tuple | None = None, theme=None, plan: PanelPlan | None = None,
                  title: str | None = None, background=None, extra=None,
                  given: PanelLayout | None = None) -> PanelLayout:
    """Decorate the primary panel in place: sampled pixels, title, O, matrix
    (in the corners of ``plan``, the sweep's). ``background``: the panel's
    (linear), against which what a label would hide is counted; ``extra``:
    called with the panel's target, draws more (the vanishing points) and
    returns their labels, placed with the rest. ``given``: the layout the
    text follows (``_place_and_draw``). Returns where its text went."""
    record_base(image)
    discs = samples is not None and opts.rays.show and opts.rays.pixels
    target = Target.blank(image, primary.clip_from_eye, primary.eye_from_world)
    if discs:
        colors, _ = ray_colors(samples, opts.rays, primary, bounds, background)
        m = samples.mask
        ring = max(2.0, opts.rays.marker_radius)
        raster.draw_screen_discs(target, samples.pixel[m], np.column_stack([np.zeros((m.sum(), 3)), np.full(m.sum(), 0.8)]),
                                 ring + 1.0)
        raster.draw_screen_discs(target, samples.pixel[m], colors[m], ring)
    colours = col.theme_colours(theme)
    more = extra(target) if extra is not None else []
    texts = _headline(target, "primary", primary, opts.labels, size, matrix, colours, plan, title)
    if not opts.labels.show:
        more = []
    return _place_and_draw(target, background, texts + more, [k for lb in more for k in lb.keep_out], colours,
                           given)


def title_block(name: str, O: float, shown, size: int, colours: Colours, title: str | None = None) -> Label:
    """A panel's title block: its ``title`` (or name), bold, and in the
    primary panel O."""
    lines = [(title or name, size, FONT_BOLD, colours.text)]
    if shown.O and name == "primary":
        lines.append((f"O = {O:.3f}", size, FONT, colours.text))
    return labelboxes.block("title", " / ".join(line[0] for line in lines), lines, labelboxes.pad_for(size), 0.0)


def corner_margin(size: int) -> int:
    """How far corner labels stay from a panel's edges (px)."""
    return max(2, size // 4)


def _headline(target, name: str, cam: Camera, shown, size: int, matrix, colours: Colours,
              plan: PanelPlan | None = None, title: str | None = None) -> list[Label]:
    """The title block (name, O) and the live matrix, as Labels to place:
    each in its corner of ``plan`` first (chosen for the sweep: they keep
    still), then the others; without a plan the matrix takes the corner
    hiding the fewest overlay pixels."""
    out = []
    if not shown.show:
        return out
    w, h = target.width, target.height
    if shown.titles:
        block = title_block(name, cam.O, shown, size, colours, title)
        block.candidates = labels.corners(w, h, block.width, block.height, corner_margin(size),
                                          labelplan.corner_order("title", plan))
        out.append(block)
    if _shows_matrix(matrix, shown) and not (plan is not None and "matrix" in plan.strip):
        m, previous = matrix
        box = labelboxes.matrix_box(m, previous, size, colours)
        box.candidates = labels.corners(w, h, box.width, box.height, corner_margin(size),
                                        labelplan.corner_order("matrix", plan))
        box.by_cost = plan is None or "matrix" not in plan.corners
        out.append(box)
    return out


#: A pixel is lesson (geometry or overlay ink: what a label must not hide)
#: when it differs from the panel's background by more than this (linear).
LESSON_DELTA = 1e-3
#: A box's cost is counted on every second pixel in each direction: the
#: ranking of a few candidate boxes does not need every pixel (4x cheaper at 1080p).
COST_STRIDE = 2


def _shows_matrix(matrix, shown) -> bool:
    """Whether a panel with ``matrix`` (None if it has none) draws it."""
    return matrix is not None and shown.show and shown.matrix


def _place_and_draw(target, background, texts: list[Label], obstacles, colours: Colours,
                    given: PanelLayout | None = None) -> PanelLayout:
    """Solve the panel's layout (the ``by_cost`` labels ranked by the lesson
    pixels, those differing from ``background``, their box would hide) and
    draw it. With ``given`` (the panel laid out with every layer drawn,
    ``OverlayConfig.for_layout``) the labels keep its places, backdrops and
    colours: no label depends on which layers are shown."""
    h, w = target.image.shape[:2]

    @functools.lru_cache(maxsize=None)  # the search asks again for the same few boxes
    def cost(box) -> int:
        x0, y0, x1, y1 = max(0, int(box[0])), max(0, int(box[1])), min(w, int(box[2])), min(h, int(box[3]))
        if x0 >= x1 or y0 >= y1:
            return 0
        rows, cols = slice(y0, y1, COST_STRIDE), slice(x0, x1, COST_STRIDE)
        lesson = np.abs(target.image[rows, cols] - background).max(-1) > LESSON_DELTA
        return int(lesson.sum()) * COST_STRIDE * COST_STRIDE

    ranked = cost if background is not None else None
    if given is None:
        layout = labels.solve(texts, target.width, target.height, obstacles, ranked)
    else:
        layout = labels.follow(given, texts, target.width, target.height, obstacles, ranked)
    labelboxes.draw_labels(target, layout, colours)
    return layout


def observer_panel(image: np.ndarray, depth: np.ndarray, observer: Camera, name: str, primary: Camera,
                   primary_image: np.ndarray, samples: RaySamples | None, opts, bounds, size: int,
                   matrix: tuple | None = None, theme=None, plan: PanelPlan | None = None,
                   title: str | None = None, background=None, before=None,
                   given: PanelLayout | None = None) -> PanelLayout:
    """Draw the primary camera at work, seen from ``observer``, into ``image``
    (in place). depth : (H, W) float32, the observer's traced eye depth (inf = nothing);
    ``before``: called with the panel's target after the overlays, before
    the virtual eye and the text (the feature edges); ``given``: as
    ``primary_panel``'s. Returns where its text went."""
    colours = col.theme_colours(theme)
    target = Target(image, depth, observer.clip_from_eye, observer.eye_from_world)
    scale = _primary_at_work(target, lambda p: p, primary, primary_image, samples, opts, bounds, size, colours,
                             background=background)
    if before is not None:
        before(target)
    cop, _ = volume.virtual_eye(primary)
    side = plan.eye_side if plan is not None else None  # the sweep's, so the label keeps its side
    eye = _virtual_eye(target, primary, cop, opts.virtual_eye, size, colours, side) if opts.virtual_eye.show else None
    real = _real_eye(target, primary, cop, opts.virtual_eye, size, colours, bounds) if opts.virtual_eye.camera else []
    return _panel_text(target, background, title or name, observer, primary, samples, opts, size, matrix, scale,
                       lambda p: p, colours, eye, plan, real, given)


def ndc_panel(image: np.ndarray, depth: np.ndarray, viewer: Camera, primary: Camera, primary_image: np.ndarray,
              samples: RaySamples | None, opts, bounds, size: int, divide: float,
              matrix: tuple | None = None, theme=None, plan: PanelPlan | None = None,
              title: str | None = None, background=None, before=None,
              given: PanelLayout | None = None) -> PanelLayout:
    """The same overlays in display space (x_n, y_n, -z_n) / w^divide: the view
    volume is the cube at divide 1, every projection ray is parallel to z,
    and the centre of projection has gone to infinity. ``before``: called
    with the panel's target after the overlays (the vanishing points in ndc).
    Returns where its text went."""
    colours = col.theme_colours(theme)
    target = Target(image, depth, viewer.clip_from_eye, viewer.eye_from_world)

    def space(p):
        return clipspace.display_from_world(p, primary.clip_from_world, divide)

    scale = _primary_at_work(target, space, primary, primary_image, samples, opts, bounds, size, colours,
                             extend=False, image_opacity=NDC_IMAGE_PLANE_OPACITY, background=background)
    if before is not None:
        before(target)
    name = title or ("ndc" if divide == 1.0 else ("clip space" if divide == 0.0 else f"divide^{divide:.2f}"))
    return _panel_text(target, background, name, viewer, primary, samples, opts, size, matrix, scale, space,
                       colours, plan=plan, given=given)


#: Dashed extensions to the centre of projection: opacity at the near plane
#: and at the centre (they fade where they converge, but never below the
#: opacity at which they have INK_CONTRAST on the panel), width relative to
#: the rays' (with a floor in px: thinner lines alias into dots and lose
#: their contrast to antialiasing).
EXTENSION_ALPHA = 0.6
EXTENSION_END_ALPHA = 0.12
EXTENSION_WIDTH = 0.5
EXTENSION_MIN_WIDTH = 1.0
#: Far-plane probes: the rays' colour, dimmed, this opaque at least; rays
#: that hit nothing (``misses``): the theme's secondary text colour, this
#: opaque at least.
PROBE_ALPHA = 0.45
MISS_ALPHA = 0.35


def _primary_at_work(target: Target, space, primary: Camera, primary_image, samples, opts, bounds,
                     size: int, colours: Colours, extend: bool = True, image_opacity: float = 1.0,
                     background=None):
    """Volume faces, image plane, volume edges, an off-axis screen, probes,
    rays and their continuations to the centre of projection, markers; world
    points go through ``space`` into the target's 3-D space first. Every
    line's ink, translucent ones included, has INK_CONTRAST against the
    panel's ``background`` (their opacity raised, a colour scale kept to the
    colours that read on it). Returns the colour scale of the rays (or None)."""
    against = background if background is not None else np.zeros(3)
    far_depth = volume.far_depth(primary, opts.view_volume.far, bounds)
    vv = opts.view_volume
    corners = space(volume.view_volume(primary, far_depth))
    vv_color = linear(vv.color)
    if vv.show and vv.faces and vv.opacity > 0:
        for face in volume.VOLUME_FACES:
            raster.draw_polygon(target, corners[face], np.append(vv_color, vv.opacity))
    if opts.image_plane.show:
        quad, uv = volume.near_plane_quad(primary)
        raster.draw_polygon(target, space(quad), (1.0, 1.0, 1.0, opts.image_plane.opacity * image_opacity),
                            texture=primary_image, uv=uv)
    record_base(target.image)  # areas stay raster; lines, markers and text can be vectors
    if vv.show and vv.edges:
        e = volume.VOLUME_EDGES
        raster.draw_segments(target, corners[e[:, 0]], corners[e[:, 1]], np.append(vv_color, 0.9), width=vv.width)
    if primary.screen is not None:  # an off-axis camera's physical screen
        s = space(primary.screen)
        raster.draw_segments(target, s, np.roll(s, -1, axis=0), np.append(colours.screen, 1.0),
                              width=max(2.0, vv.width * 1.5))
    cop, _ = volume.virtual_eye(primary)
    rays = opts.rays
    if samples is None or not rays.show:
        return None
    colors, scale = ray_colors(samples, rays, primary, bounds, against)
    m = samples.mask
    dash = (0.9 * size / 2, 0.6 * size / 2)
    hit, near = space(samples.hit), space(samples.near)
    if samples.probe_start is not None and rays.probes:
        probe_end = np.where(np.isfinite(samples.probe_hit), samples.probe_hit, samples.near)
        faint = np.column_stack([colors[:, :3] * 0.8, _ink_alphas(colors[:, :3] * 0.8, against, PROBE_ALPHA)])
        raster.draw_segments(target, space(samples.probe_start), space(probe_end), faint, width=1.0, dash=dash)
    if rays.misses and (~m).any():
        missed = np.append(colours.dim, col.ink_alpha(colours.dim, against, MISS_ALPHA))
        raster.draw_segments(target, near[~m], space(samples.far)[~m], missed, width=1.0, dash=dash)
    raster.draw_segments(target, hit[m], near[m], colors[m], width=rays.width)
    if extend and rays.extend and cop is not None:
        # many converging dashed lines merge into one striped band near the centre
        # of projection: a lattice of them, thin, fading out as they converge, each
        # dashed from the centre out, so lines that coincide on screen (a side view)
        # have their dashes in the same places
        e = m & extension_rays(rays.grid)
        at_near = np.column_stack([colors[e, :3], _ink_alphas(colors[e, :3], against, EXTENSION_ALPHA)])
        at_centre = np.column_stack([colors[e, :3], _ink_alphas(colors[e, :3], against, EXTENSION_END_ALPHA)])
        raster.draw_segments(target, np.broadcast_to(space(cop[None])[0], (e.sum(), 3)), near[e], at_centre, at_near,
                             width=max(EXTENSION_MIN_WIDTH, rays.width * EXTENSION_WIDTH), dash=dash)
    if rays.markers:
        raster.draw_discs(target, hit[m], colors[m], rays.marker_radius)
    return scale


def _ink_alphas(rgb: np.ndarray, against, alpha: float) -> np.ndarray:
    """Per line (n, 3 linear), the opacity at least ``alpha`` at which it reads on ``against``."""
    return np.array([col.ink_alpha(c, against, alpha) for c in rgb])


def _panel_text(target: Target, background, name: str, cam: Camera, primary: Camera, samples, opts, size: int,
                matrix, scale, space, colours: Colours, eye=None, plan: PanelPlan | None = None,
                more: list | None = None, given: PanelLayout | None = None) -> PanelLayout:
    """Titles, matrix, legend, the virtual-eye, screen and per-ray labels,
    placed together on top of the geometry. ``eye``: the virtual eye's
    (Label, the marker's or arrow's box), drawn already. With a ``plan``
    the corner labels come first, in their corners, and the virtual eye's
    label goes where they leave room: the corner labels keep still."""
    rays = opts.rays
    texts = _headline(target, name, cam, opts.labels, size, matrix, colours, plan)
    obstacles = []
    w, h = target.width, target.height
    if scale is not None and rays.legend and not (plan is not None and "legend" in plan.strip):
        ramp = col.colormap_rgba(rays.colormap, np.linspace(scale[0], scale[1], 64), *scale, background)
        box = labelboxes.legend_box(target, ramp, scale[0], scale[1], rays.color_by, size, colours)
        if box is not None:
            box.candidates = labels.corners(w, h, box.width, box.height, corner_margin(size),
                                            labelplan.corner_order("legend", plan))
            texts.append(box)
    if eye is not None:
        if plan is None:  # tied to its marker or arrow, so placed before the matrix, which has four corners
            texts.insert(1 if texts and texts[0].kind == "title" else 0, eye[0])
        else:
            texts.append(eye[0])
        obstacles.append(eye[1])
    if more and opts.labels.show:  # the real camera's marker and the distance to the virtual eye
        if not (plan is not None and "key" in plan.strip):
            key = eyes_key(opts.virtual_eye, size, colours)
            key.candidates = labels.corners(w, h, key.width, key.height, corner_margin(size),
                                            labelplan.corner_order("key", plan))
            texts.append(key)
        texts += more
        obstacles += [k for lb in more for k in lb.keep_out]
    small = max(MIN_TEXT_PX, int(size * 0.8))
    if primary.screen is not None and opts.labels.show:
        _, xy, _ = raster.project_points(target, space(primary.screen[:1]))
        if np.isfinite(xy).all() and 0 <= xy[0, 0] < w and 0 <= xy[0, 1] < h:
            texts.append(_anchored("screen", "screen", xy[0], 3.0, small, colours.screen, colours))
    ray_labels, dropped = [], []
    if samples is not None and rays.show and rays.labels:
        m = samples.mask
        hit = space(np.where(m[:, None], samples.hit, np.nan))
        ok, xy, z = raster.project_points(target, hit)
        inside, visible = target.centre_test(xy, z)
        hidden = m & ok & inside & ~visible  # on the panel, behind a surface: dropped, saying why
        xy[~(ok & inside & visible)] = np.nan  # off the panel or hidden: no label
        dropped = [{"text": f"{samples.distance[i]:.2f}", "kind": "ray", "reason": "its hit is hidden in this view"}
                   for i in np.flatnonzero(hidden)]
        for i in labels.spread_order(xy):
            ray_labels.append(_anchored("ray", f"{samples.distance[i]:.2f}", xy[i], rays.marker_radius + 1, small,
                                        colours.text, colours))
    layout = _place_and_draw(target, background, texts + ray_labels, obstacles, colours, given)
    layout.dropped.extend(dropped)
    return layout


def _one_line(kind: str, text: str, size: int, colour, colours: Colours) -> Label:
    """A one-line label block in the regular font on the theme's backdrop."""
    return labelboxes.block(kind, text, [(text, size, FONT, colour)], labelboxes.pad_for(size), colours.backdrop_opacity)


def _anchored(kind: str, text: str, xy, radius: float, size: int, colour, colours: Colours) -> Label:
    """A one-line label naming the marker at raster ``xy`` (of ``radius``):
    beside it first, then farther out with a leader line."""
    label = _one_line(kind, text, size, colour, colours)
    r = radius
    keep = (int(np.floor(xy[0] - r)), int(np.floor(xy[1] - r)), int(np.ceil(xy[0] + r)), int(np.ceil(xy[1] + r)))
    label.keep_out = [keep]
    label.anchor = (float(xy[0]), float(xy[1]))
    label.candidates = labels.around(keep, label.width, label.height, (1, 1.5 * size, 3 * size))
    label.leader_from = 8
    label.avoid_markers = True
    label.by_cost = kind != "ray"  # a long label takes the side beside its marker that hides the least
    return label


def _virtual_eye(target: Target, primary: Camera, cop, opts, size: int,
                 colours: Colours, side: int | None = None) -> tuple[Label, Box]:
    """A marker on the centre of projection, or an arrow at the edge towards
    it (``eyes.eye_place``, drawn now); returns its label to place and the box
    it covers. ``side``: the sweep's plan for the label (``eyes.SIDES``), tried
    first; without one, of the places beside it the one that hides least."""
    color = np.append(linear(opts.color), 1.0)
    place = eyes.eye_place(target, primary, cop, opts.radius, size)
    if place.kind == "marker":
        raster.draw_discs(target, cop[None], color, opts.radius, depth_test=False)
        label = _anchored("virtual_eye", place.text, place.xy, opts.radius + 1, size, color[:3], colours)
        label.avoid_markers = False
        if side is not None:
            label.candidates = eyes.planned_first(label.candidates, side, len(place.gaps))
            label.by_cost = False
        return label, label.keep_out[0]
    arrow, d = eyes.draw_arrow(target, place.arrow, color)
    label = _one_line("virtual_eye", place.text, size, color[:3], colours)
    mid = np.array([(arrow[0] + arrow[2]) / 2, (arrow[1] + arrow[3]) / 2])
    rings = []
    for gap in place.gaps:  # inwards first, within each ring
        ring = labels.around(arrow, label.width, label.height, (gap,))
        if side is None:
            inward = [-float(np.dot(np.array([x + label.width / 2, y + label.height / 2]) - mid, d)) for x, y in ring]
            ring = [ring[i] for i in sorted(range(len(ring)), key=lambda i: (-inward[i], i))]
        rings += ring
    if side is not None:
        rings = eyes.planned_first(rings, side, len(place.gaps))
    label.candidates = rings + labels.corners(target.width, target.height, label.width, label.height, 2)
    label.anchor = (float(mid[0]), float(mid[1]))
    label.leader_from = 2 * eyes.SIDES
    label.by_cost = side is None  # of the places beside the arrow, the one that hides the least
    return label, arrow


#: The real camera's ring: outer and inner radii in virtual-eye radii.
CAMERA_RING = (0.85, 0.45)
#: The segment from the real eye to the virtual one: dash (on, off) px and width.
EYE_SEGMENT_DASH = (5.0, 3.0)
EYE_SEGMENT_WIDTH = 1.5
#: The two eyes count as one point closer than this (share of the scene's radius): float noise at O = 0.
EYES_APART_RTOL = 1e-9


def _real_eye(target: Target, primary: Camera, cop, opts, size: int, colours: Colours, bounds) -> list[Label]:
    """The primary camera's real eye (the frustum's apex at O = 0), a ring
    unlike the virtual eye's disc, and the dashed segment from it to the
    virtual eye, d O / (1 - O) behind it (at O = 1 on along the direction of
    projection, to infinity). Returns their labels ("camera", the distance)."""
    eye = np.asarray(primary.eye, np.float64)
    ok, xy, _ = raster.project_points(target, eye[None])
    if not (ok[0] and np.isfinite(xy).all()):
        return []
    text = None
    if cop is not None:  # the segment ends at the virtual eye; its label at the middle
        end = np.asarray(cop, np.float64)
        if np.linalg.norm(end - eye) > EYES_APART_RTOL * bounds[1]:  # at O = 0 the two are one point
            text, at = f"d O/(1-O) = {np.linalg.norm(end - eye):.3g}", 0.5 * (eye + end)
    else:  # the virtual eye at infinity: on along the direction of projection; the label a scene radius out
        c = primary.center_of_projection_h()
        along = c[:3] / np.linalg.norm(c[:3])
        end, text, at = eye + along * 1e3 * bounds[1], "to infinity", eye + along * bounds[1]
    seg = np.append(linear(opts.color), 0.9)
    if text is not None:
        raster.draw_segments(target, eye[None], end[None], seg, width=EYE_SEGMENT_WIDTH, dash=EYE_SEGMENT_DASH,
                             depth_test=False)
    if not (0 <= xy[0, 0] < target.width and 0 <= xy[0, 1] < target.height):
        return []
    r = opts.radius
    raster.draw_discs(target, eye[None], np.append(colours.text, 1.0), CAMERA_RING[0] * r, depth_test=False)
    raster.draw_discs(target, eye[None], np.append(colours.backdrop, 1.0), CAMERA_RING[1] * r, depth_test=False)
    label = _anchored("camera", "camera", xy[0], r + 1, size, colours.text, colours)
    label.avoid_markers = False
    out = [label]
    if text is not None:
        okm, mid, _ = raster.project_points(target, at[None])
        if okm[0] and np.isfinite(mid).all() and 0 <= mid[0, 0] < target.width and 0 <= mid[0, 1] < target.height:
            dist = _anchored("eye_distance", text, mid[0], 2.0, max(MIN_TEXT_PX, int(size * 0.8)), seg[:3], colours)
            dist.keep_out = []
            out.append(dist)
    return out


def eyes_key(opts, size: int, colours: Colours) -> Label:
    """The key of the two eyes: the ring, the real camera; the disc, the
    virtual eye (the centre of projection), each line in its marker's colour."""
    lines = [("o  camera: the real eye", size, FONT, colours.text),
             ("\u2022  virtual eye: the centre of projection", size, FONT, linear(opts.color))]
    return labelboxes.block("key", "key: camera, virtual eye", lines, labelboxes.pad_for(size),
                            colours.backdrop_opacity)


def eye_label_size(text: str, size: int, colours: Colours) -> tuple[int, int]:
    """(width, height) px of the virtual eye's label box for ``text``."""
    label = _one_line("virtual_eye", text, size, colours.text, colours)
    return label.width, label.height


# ------------------------------------------------------------------ the frame's label strip

#: The strip's legend bar is this many text sizes long, or as long as the
#: room beside the matrix allows down to STRIP_LEGEND_MIN_EMS.
STRIP_LEGEND_EMS = 12
STRIP_LEGEND_MIN_EMS = 4


def _legend_min_width(color_by: str, size: int, colours: Colours) -> int:
    """The width of a strip legend at its shortest (STRIP_LEGEND_MIN_EMS), with
    two-digit ticks: what the strip must hold beside the matrix."""
    bar = labelboxes.legend_bar(None, np.zeros((2, 4)), 0.0, 10.0, color_by, size, colours,
                                STRIP_LEGEND_MIN_EMS * size)
    return bar.width + size  # a text size of room for longer tick labels


def strip_stacked(width: int, size: int, colours: Colours, color_by: str) -> bool:
    """Whether a strip ``width`` px wide holds the legend under the matrix (no
    room beside it)."""
    pad = labelboxes.pad_for(size)
    matrix_w = labelboxes.matrix_box_size(size, compact=False)[0]
    return matrix_w + pad + _legend_min_width(color_by, size, colours) > width - 2 * pad


def strip_fits(kinds, width: int, size: int, colours: Colours, color_by: str = "distance") -> set[str]:
    """Which of ``kinds`` ("matrix", "legend") a label strip ``width`` px wide
    can hold at all (a frame narrower than the matrix has no strip for it)."""
    pad = labelboxes.pad_for(size)
    fits = set()
    if "matrix" in kinds and labelboxes.matrix_box_size(size, compact=False)[0] <= width - 2 * pad:
        fits.add("matrix")
    if "legend" in kinds and _legend_min_width(color_by, size, colours) <= width - 2 * pad:
        fits.add("legend")
    return fits


def strip_height(kinds, size: int, colours: Colours, width: int | None = None, color_by: str = "distance") -> int:
    """The height (px) of a label strip ``width`` px wide that holds ``kinds``
    ("matrix", "legend") at text ``size``, side by side or, with no room for
    that, the legend under the matrix: the sweep's plan decides it, whatever
    a frame (or an explorer layer with one of them off) shows in it."""
    pad = labelboxes.pad_for(size)
    matrix_h = labelboxes.matrix_box_size(size, compact=False)[1] if "matrix" in kinds else 0
    legend_h = (labelboxes.legend_bar(None, np.zeros((2, 4)), 0.0, 1.0, "", size, colours, 8).height
                if "legend" in kinds else 0)
    if matrix_h and legend_h and width is not None and strip_stacked(width, size, colours, color_by):
        return matrix_h + pad + legend_h + 2 * pad
    return max(matrix_h, legend_h) + 2 * pad


def label_strip(width: int, height: int, matrix: tuple | None, legend: tuple | None, size: int, colours: Colours,
                background) -> tuple[np.ndarray, PanelLayout]:
    """The strip (``height`` px, ``strip_height``'s) under a frame's panels
    holding what the sweep's plan took out of them (it would hide more of a
    panel than MAX_HIDDEN_SHARE): the live matrix (``matrix``: (P(O),
    previous)) at the left and the legend (``legend``: (colormap, lo, hi,
    color_by)) at the right, on the panels' ``background``. Returns its
    image (height, width, 3) linear and its layout; a legend with no room
    beside the matrix goes under it when the strip's height allows (see
    ``strip_height``), else it is dropped, saying why."""
    pad = labelboxes.pad_for(size)

    def legend_box(target, length):
        cmap, lo, hi, by = legend
        ramp = col.colormap_rgba(cmap, np.linspace(lo, hi, 64), lo, hi, background)
        return labelboxes.legend_bar(target, ramp, lo, hi, by, size, colours, length)

    strip = np.empty((height, width, 3), np.float32)
    strip[:] = background
    record_base(strip)  # the vector files' raster layer: the plain strip, the labels on it as marks
    target = Target.blank(strip, np.eye(4), np.eye(4))
    layout = PanelLayout()
    boxes = [labelboxes.matrix_box(matrix[0], matrix[1], size, colours)] if matrix is not None else []
    if legend is not None:
        length = max(8, STRIP_LEGEND_EMS * size)
        box = legend_box(target, length)
        room = width - 2 * pad - (boxes[0].width + pad if boxes else 0)
        if box.width > room and length - (box.width - room) >= STRIP_LEGEND_MIN_EMS * size:
            length -= box.width - room
            box = legend_box(target, length)  # shorter, beside the matrix
        boxes.append(box)
    x, y = pad, pad
    for box in boxes:
        if box.kind == "legend":
            if x + box.width > width - pad and pad + boxes[0].height + pad + box.height <= height - pad:
                x, y = pad, pad + boxes[0].height + pad  # no room beside the matrix: under it
                if box.width > width - 2 * pad:
                    box = legend_box(target, max(STRIP_LEGEND_MIN_EMS * size, length - (box.width - width + 2 * pad)))
            else:
                x = max(x, width - pad - box.width)
        if x + box.width > width - pad or y + box.height > height:
            layout.dropped.append({"text": box.text, "kind": box.kind, "reason": "no room in the label strip"})
            continue
        box.floor = 0.0  # on the strip's own background: a backdrop only where the contrast needs one
        layout.placed.append(labels.Placed(box, (x, y, x + box.width, y + box.height)))
        x += box.width + pad
    labelboxes.draw_labels(target, layout, colours)
    return strip, layout
