"""YAML objects -> meshes in world space (float64), checked and reported.

Analytic shapes are surfaces of revolution of a 2-D profile about their own
+y axis (sphere, cylinder, cone, torus, capsule), or flat (box, plane), centred on their origin. The transform is
world_from_object = T(translate) @ Rz @ Ry @ Rx @ S(scale) (``rotate`` in
degrees, applied about x first, then y, then z): ``translate`` moves the
object's (or the file's) origin; ``center`` instead chooses translate so that
the centre of the world bounding box of the rotated, scaled object lands there.

Nothing here depends on the unit of length: shapes are revolved without any
absolute tolerance, boxes are made at unit size and scaled, and the cleanup
tolerance is relative to each object's size.

Tessellation rule (chord error <= CHORD_TOLERANCE_PX at the closest camera
distance of the sweep): for every camera that renders a panel in any frame,
the magnification m (pixels per scene unit) at the object's closest possible
eye depth max(n, depth(centre) - radius_bound) is measured from P(O) itself
(``Camera.pixels_per_unit``); the world tolerance is eps = 0.25 px / max m,
divided by the largest scale factor for object space. A circle of radius rho
cut into N chords has sagitta rho (1 - cos(pi / N)), so

    N = ceil(pi / acos(1 - eps' / rho)),

with eps' = eps for surfaces curved one way (cylinder, cone) and eps / 2 for
each direction of surfaces curved two ways (sphere, torus, capsule), whose
facets bend both ways. N is clamped to [MIN_SEGMENTS, MAX_SEGMENTS].
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..maths import spaces
from ..maths.camera import Camera
from ..maths.tolerances import SAME_TOLERANCE_RTOL
from ..schema.shapes import MAX_SEGMENTS, SHAPES, Mesh
from ..schema.shapes.tessellate import counting
from .clean import clean_triangles
from .meshfile import SceneError, load_mesh_file

log = logging.getLogger("projrender")

#: Largest allowed distance (pixels) between a tessellated surface and the
#: analytic one, at the closest view of the sweep: a quarter pixel is below
#: what antialiasing with a few samples per pixel resolves.
CHORD_TOLERANCE_PX = 0.25


@dataclass
class SceneObject:
    """One object of the scene after loading: world-space float64 geometry."""

    name: str
    vertices: np.ndarray  # (v, 3) float64, world space
    faces: np.ndarray  # (f, 3) int64
    color: np.ndarray  # (3,) float64, linear RGB
    index: int = 0  # position in the YAML list (the object_id AOV)
    segments: int | None = None  # tessellation used, for analytic shapes
    tolerance: float | None = None  # the chord tolerance it was tessellated to (object units), for analytic shapes


@dataclass
class SceneGeometry:
    """The scene's objects and the warnings (for stderr and the manifest)."""

    objects: list[SceneObject]
    warnings: list[str] = field(default_factory=list)

    @property
    def triangle_count(self) -> int:
        return int(sum(len(o.faces) for o in self.objects))


# -------------------------------------------------------------------- transform


def world_from_object(translate=(0.0, 0.0, 0.0), rotate=(0.0, 0.0, 0.0), scale=1.0) -> np.ndarray:
    """T(translate) @ Rz @ Ry @ Rx @ S(scale), (4, 4) float64; rotate in degrees."""
    rx, ry, rz = np.radians(np.asarray(rotate, dtype=np.float64))

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    m = np.eye(4)
    m[:3, :3] = rot(2, rz) @ rot(1, ry) @ rot(0, rx) @ np.diag(np.broadcast_to(np.asarray(scale, float), (3,)))
    m[:3, 3] = translate
    return m


# ----------------------------------------------------------------- tessellation


def shape_mesh(shape: str, params: Mapping, tolerance: float,
               segments: int | None = None) -> tuple[Mesh, int | None]:
    """An analytic shape in object space, tessellated to ``tolerance`` (object
    units), or with ``segments`` around its curves whatever the tolerance: the
    shape's own ``tessellate`` (``schema.shapes``).

    Returns (mesh, segments around the main curve, or None for flat shapes).
    """
    return _shape(shape).tessellate(params, tolerance, segments)


def bounding_radius(shape: str, params: Mapping) -> float:
    """Radius of a sphere about the object's centre enclosing the shape (object
    units): the shape's own ``bounding_radius`` (``schema.shapes``)."""
    return float(_shape(shape).bounding_radius(params))


def _shape(name: str) -> type:
    return SHAPES.get(name)  # ValueError for an unknown name: there is no fallback


def max_pixels_per_unit(center: np.ndarray, radius: float, views: Iterable[Camera]) -> float:
    """Largest magnification (pixels per scene unit) any view can give a point
    inside the sphere (center (3,), radius), at its closest eye depth >= near.

    Where the arithmetic overflows (an eye at 1e308), the depth is unknown and
    the near plane is assumed; an infinite magnification returns inf (the
    finest tessellation)."""
    best = 0.0
    for cam in views:
        fr = cam.frustum
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite results are handled below
            depth = float(-(cam.eye_from_world[2, :3] @ center + cam.eye_from_world[2, 3]))
            if not math.isfinite(depth):
                closest = fr.near
            elif depth + radius < fr.near or depth - radius > fr.far:
                continue  # entirely outside the depth range of this view
            else:
                closest = max(fr.near, depth - radius)
            m = float(cam.pixels_per_unit(closest))
        if m == math.inf:
            return math.inf
        if math.isfinite(m):
            best = max(best, m)
    return best


# -------------------------------------------------------------------- building


def _label(obj: Mapping, index: int) -> str:
    return obj.get("name") or (f"objects[{index}] ({obj['shape']})" if obj.get("shape")
                               else f"objects[{index}] ({obj['mesh']})")


def _object_tolerance(obj: Mapping, origin: np.ndarray, views: Sequence[Camera], tolerance_px: float) -> float:
    """Chord tolerance (object units) of an analytic shape whose origin is at ``origin`` (3,)."""
    smax = float(np.max(np.abs(np.broadcast_to(np.asarray(obj.get("scale", 1.0), float), (3,)))))
    ppu = max_pixels_per_unit(origin, bounding_radius(obj["shape"], obj) * smax, views)
    return (tolerance_px / ppu / smax) if ppu > 0 else math.inf


def _placed_shape(obj: Mapping, m: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, int | None]:
    """An analytic shape tessellated to ``tol`` and placed by ``m`` (4, 4).
    Returns (world vertices (v, 3), faces (f, 3), segments)."""
    mesh, segments = shape_mesh(obj["shape"], obj, tol)
    return _placed(m, np.asarray(mesh.vertices)), np.asarray(mesh.faces), segments


def _placed(world_from_object: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Object-space (v, 3) vertices in world space; what overflows is left
    non-finite (clean_triangles drops its faces)."""
    with np.errstate(invalid="ignore", over="ignore"):
        return spaces.homogeneous(world_from_object, vertices)[:, :3]


def bounding_box(geometry: SceneGeometry) -> np.ndarray | None:
    """The (2, 3) lower and upper corners of every vertex of the scene, or None when it is empty."""
    if not geometry.objects:
        return None
    v = np.concatenate([o.vertices for o in geometry.objects])
    return np.array([v.min(axis=0), v.max(axis=0)])


def bounding_sphere(geometry: SceneGeometry) -> tuple[np.ndarray, float]:
    """(centre (3,), radius) of the sphere about the scene's bounding box (the
    origin and 1 for an empty scene; a radius of at least 1e-9)."""
    box = bounding_box(geometry)
    if box is None:
        return np.zeros(3), 1.0
    lo, hi = box
    return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-9)


def bbox_centre(vertices: np.ndarray) -> np.ndarray:
    """Centre of the bounding box of (v, 3) vertices, (3,)."""
    return 0.5 * vertices.min(axis=0) + 0.5 * vertices.max(axis=0)  # halves first: no overflow


def shape_triangles(shape: str, params: Mapping, tolerance: float) -> int:
    """The triangles ``shape_mesh`` makes of a shape at ``tolerance``, counted
    without building the surfaces of revolution (``tessellate.counting``)."""
    with counting() as tally:
        mesh, _ = shape_mesh(shape, params, tolerance)
    return tally[0] + len(mesh.faces)


def check_triangles(objects: Sequence[Mapping], views: Sequence[Camera], limit: int,
                    tolerance_px: float = CHORD_TOLERANCE_PX, pinned: Sequence[float | None] | None = None) -> None:
    """SceneError, before any is built, when the analytic shapes'
    tessellation for ``views`` (or the ``pinned`` tolerances) needs more
    than ``limit`` triangles (limits.triangles)."""
    counts = {}
    for index, obj in enumerate(objects):
        if obj.get("shape"):
            tol = pinned[index] if pinned is not None and pinned[index] is not None else None
            if tol is None:
                origin = np.asarray(obj.get("center") or obj.get("translate") or (0.0, 0.0, 0.0), dtype=np.float64)
                tol = _object_tolerance(obj, origin, views, tolerance_px)
            counts[_label(obj, index)] = shape_triangles(obj["shape"], obj, tol)
    total = sum(counts.values())
    if total > limit:
        largest = sorted(counts.items(), key=lambda kv: -kv[1])[:3]
        named = ", ".join(f"{label} {n:,}" for label, n in largest)
        raise SceneError(f"scene.objects: the shapes' tessellation needs {total:,} triangles ({named}), more than "
                         f"limits.triangles ({limit:,}): a view magnifies them (a narrow fov_y, a camera close "
                         f"by); raise limits.triangles if you mean it")


def build_scene(objects: Sequence[Mapping], views: Sequence[Camera], base_dir: Path = Path("."),
                tolerance_px: float = CHORD_TOLERANCE_PX, max_triangles: int | None = None,
                pinned: Sequence[float | None] | None = None) -> SceneGeometry:
    """Turn the YAML object list into world-space meshes.

    objects : mappings with 'shape' or 'mesh' and the placement keys (center
    or translate, rotate, scale, color as sRGB in [0, 1]); views : every
    camera that renders a panel in any frame (for the tessellation rule);
    base_dir : where relative mesh paths start.

    ``translate`` moves the object's origin; ``center`` moves the object so
    that the centre of the bounding box of its world vertices (after rotate,
    scale and the dropping of bad faces) is exactly ``center``.
    ``max_triangles``: check_triangles first (limits.triangles). ``pinned``:
    per object, the chord tolerance (object units) to tessellate it to
    instead of the one the views ask for (``pinned.tessellation``; None
    entries: from the views); each object records the one it was built with.
    """
    first = []  # each shape's tolerance where its origin is placed: computed once, for the check and the build
    for index, obj in enumerate(objects):
        given = pinned[index] if pinned is not None else None
        if obj.get("shape") and given is None:
            origin = np.asarray(obj.get("center") or obj.get("translate") or (0.0, 0.0, 0.0), dtype=np.float64)
            given = _object_tolerance(obj, origin, views, tolerance_px)
        first.append(given)
    if max_triangles is not None:
        check_triangles(objects, views, max_triangles, tolerance_px, first)
    out, warnings = [], []
    for index, obj in enumerate(objects):
        label = _label(obj, index)
        center = None if obj.get("center") is None else np.asarray(obj["center"], dtype=np.float64)
        translate = np.asarray(obj.get("translate") or (0.0, 0.0, 0.0), dtype=np.float64)
        m = world_from_object(translate, obj.get("rotate", (0, 0, 0)), obj.get("scale", 1.0))
        segments = tol = None
        if obj.get("shape") and pinned is not None and pinned[index] is not None:
            tol = float(pinned[index])
            vertices, faces, segments = _placed_shape(obj, m, tol)
        elif obj.get("shape"):
            tol = first[index]
            vertices, faces, segments = _placed_shape(obj, m, tol)
            if center is not None:  # the origin is off the bbox centre (a turned cone): tessellate where it lands
                with np.errstate(invalid="ignore", over="ignore"):
                    landed = _object_tolerance(obj, center - bbox_centre(vertices), views, tolerance_px)
                if not math.isclose(landed, tol, rel_tol=SAME_TOLERANCE_RTOL):
                    tol = landed
                    vertices, faces, segments = _placed_shape(obj, m, landed)
            if segments == MAX_SEGMENTS:
                warnings.append(f"{label}: tessellation capped at {MAX_SEGMENTS} segments; "
                                f"chord error may exceed {tolerance_px} px at the closest view")
        else:
            try:
                vertices, faces = load_mesh_file(base_dir / obj["mesh"])
            except SceneError as exc:
                raise SceneError(f"scene.objects[{index}].mesh: {exc}") from None
            vertices = _placed(m, vertices)
        if np.linalg.det(m[:3, :3]) < 0:
            faces = faces[:, ::-1]  # a mirroring scale keeps the winding outward
        vertices, faces, messages = clean_triangles(vertices, faces, label)
        warnings.extend(messages)
        if len(faces) and center is not None:
            with np.errstate(invalid="ignore", over="ignore"):
                vertices = vertices + (center - bbox_centre(vertices))
            if not np.isfinite(vertices).all():
                warnings.append(f"{label}: moving it to center {center.tolist()} overflows float64; skipped")
                continue
        if len(faces):
            color = spaces.srgb_to_linear(obj["color"])  # YAML colours are sRGB-encoded
            out.append(SceneObject(label, vertices, faces, color, index, segments, tol))
    if not out:
        warnings.append("the scene is empty: frames show the background only")
    for w in warnings:
        log.warning(w)
    return SceneGeometry(out, warnings)
