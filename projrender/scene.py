"""YAML objects -> trimesh meshes in world space (float64), checked and reported.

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
import trimesh

from . import spaces
from .camera import Camera
from .config import SHAPES
from .tessellate import MAX_SEGMENTS, MIN_SEGMENTS, segments_for  # noqa: F401  (the tessellation rule's names)
from .tolerances import DEGENERATE_AREA_TOLERANCE, SAME_TOLERANCE_RTOL

log = logging.getLogger("projrender")

#: Largest allowed distance (pixels) between a tessellated surface and the
#: analytic one, at the closest view of the sweep: a quarter pixel is below
#: what antialiasing with a few samples per pixel resolves.
CHORD_TOLERANCE_PX = 0.25
#: Vertices per object (an even stride through its list) tested against each
#: view when choosing the float32 frame: enough to find what a camera sees,
#: and the cost stays linear in views rather than in triangles.
FRAME_SAMPLES = 4096
#: Largest float32 spacing of the rebased coordinates, in pixels at the
#: point, tolerated for geometry a camera sees (or a camera's own rays).
FLOAT32_PRECISION_PX = 0.1

#: Largest float32 (Embree skips triangles with a vertex beyond it).
FLOAT32_MAX = float(np.finfo(np.float32).max)



class SceneError(ValueError):
    """A mesh file that cannot be read (bad input: the CLI exits with status 2)."""


@dataclass
class SceneObject:
    """One object of the scene after loading: world-space float64 geometry."""

    name: str
    vertices: np.ndarray  # (v, 3) float64, world space
    faces: np.ndarray  # (f, 3) int64
    color: np.ndarray  # (3,) float64, linear RGB
    index: int = 0  # position in the YAML list (the object_id AOV)
    segments: int | None = None  # tessellation used, for analytic shapes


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
               segments: int | None = None) -> tuple[trimesh.Trimesh, int | None]:
    """An analytic shape in object space, tessellated to ``tolerance`` (object
    units), or with ``segments`` around its curves whatever the tolerance: the
    shape's own ``tessellate`` (``config.SHAPES``).

    Returns (mesh, segments around the main curve, or None for flat shapes).
    """
    return _shape(shape).tessellate(params, tolerance, segments)


def bounding_radius(shape: str, params: Mapping) -> float:
    """Radius of a sphere about the object's centre enclosing the shape (object
    units): the shape's own ``bounding_radius`` (``config.SHAPES``)."""
    return float(_shape(shape).bounding_radius(params))


def _shape(name: str) -> type:
    if name not in SHAPES:
        raise ValueError(f"unknown shape {name!r}; expected one of {', '.join(SHAPES)}")
    return SHAPES[name]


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


# ------------------------------------------------------------------ mesh files


#: Longest path quoted in a message (a typo can be kilobytes long).
MAX_QUOTED_PATH = 120


def _quoted_path(path: Path) -> str:
    text, half = str(path), MAX_QUOTED_PATH // 2
    return text if len(text) <= MAX_QUOTED_PATH else f"{text[:half]}...{text[-half:]}"


def mesh_file_problem(path: Path) -> str | None:
    """Why the mesh file ``path`` cannot be opened ("file not found: PATH",
    "cannot read PATH: File name too long", ...), or None if it is a file."""
    try:
        if Path(path).is_file():
            return None
    except OSError as exc:  # e.g. ENAMETOOLONG, EACCES: is_file only swallows "missing"
        return f"cannot read {_quoted_path(path)}: {exc.strerror or exc}"
    return f"file not found: {_quoted_path(path)}"


def _read_obj_faces(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of an OBJ file with the indices as written (0-based,
    negative ones resolved, polygons fanned into triangles), for files that
    trimesh's loader refuses because a face index is out of range: the bad
    faces are then dropped and counted by clean_triangles. Returns
    (vertices (v, 3) float64, faces (f, 3) int64)."""
    vertices, faces = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v" and len(parts) >= 4:
                vertices.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f" and len(parts) >= 4:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
                idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]  # 1-based, or relative if < 0
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    return np.asarray(vertices, np.float64).reshape(-1, 3), np.asarray(faces, np.int64).reshape(-1, 3)


def load_mesh_file(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Any format trimesh reads (OBJ, PLY, STL, glTF/GLB, ...), scenes flattened
    with their node transforms. Returns (vertices (v, 3) float64, faces (f, 3)
    int64), unprocessed so that bad geometry can be reported. Every failure
    is a SceneError naming the file."""
    problem = mesh_file_problem(path)
    if problem is not None:
        raise SceneError(problem)
    try:
        loaded = trimesh.load_scene(str(path), process=False)
        mesh = loaded.to_mesh()
    except OSError as exc:
        raise SceneError(f"cannot read {path}: {exc.strerror or exc}") from None
    except IndexError as exc:
        if path.suffix.lower() != ".obj":
            raise SceneError(f"{path}: cannot read mesh (a face index is out of range: {exc})") from None
        try:  # trimesh's OBJ loader fails on a face index out of range: read the faces as written
            return _read_obj_faces(path)
        except (OSError, ValueError) as exc2:
            raise SceneError(f"{path}: cannot read mesh ({type(exc2).__name__}: {exc2})") from None
    except (ModuleNotFoundError, UnicodeDecodeError):
        # trimesh guesses the encoding of undecodable text with an optional module
        raise SceneError(f"{path}: cannot read mesh (not valid {path.suffix or 'mesh'} data)") from None
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise SceneError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    return vertices, faces


def clean_triangles(vertices: np.ndarray, faces: np.ndarray, label: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Drop what cannot be rendered, and say how much (docs/design.md, "Where methods fail").

    vertices : (v, 3) float64; faces : (f, 3) int. Drops faces with indices
    out of range, faces touching non-finite vertices and zero-area faces;
    reports non-manifold edges (kept: they render). Returns (vertices, faces,
    messages).
    """
    messages = []
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces).reshape(-1, 3)
    total = len(faces)
    if total == 0 or len(vertices) == 0:
        return vertices[:0], np.zeros((0, 3), np.int64), [f"{label}: empty mesh (no faces); nothing to render"]
    faces = faces.astype(np.int64)

    def drop(keep, why):
        nonlocal faces
        n = int((~keep).sum())
        if n:
            messages.append(f"{label}: dropped {n} of {total} faces ({why})")
            faces = faces[keep]

    drop(((faces >= 0) & (faces < len(vertices))).all(axis=1), "vertex index out of range")
    finite = np.isfinite(vertices).all(axis=1)
    drop(finite[faces].all(axis=1), "non-finite vertex")
    if len(faces):
        tri = vertices[faces]
        lo, hi = tri.reshape(-1, 3).min(0), tri.reshape(-1, 3).max(0)
        half = hi / 2.0 - lo / 2.0  # halves first: no overflow at 1e308
        unit = float(half.max()) or 1.0
        tri = (tri / 2.0 - lo / 2.0) / unit  # in [0, 2]: no under- or overflow at any size
        diag2 = float(np.sum((half / unit) ** 2))
        area2 = np.sum(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) ** 2, axis=1)
        drop(area2 > (2.0 * DEGENERATE_AREA_TOLERANCE * diag2) ** 2, "zero area")
    if not len(faces):
        messages.append(f"{label}: no renderable faces left; skipped")
        return vertices[:0], faces, messages
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges[:, 0] * len(vertices) + edges[:, 1], return_counts=True)  # one key per edge
    shared = int((counts > 2).sum())
    if shared:
        messages.append(f"{label}: non-manifold ({shared} edges shared by more than two faces); rendered as is")
    used, faces = np.unique(faces, return_inverse=True)  # drop unreferenced (maybe non-finite) vertices
    return vertices[used], faces.reshape(-1, 3), messages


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


def _bbox_centre(vertices: np.ndarray) -> np.ndarray:
    """Centre of the bounding box of (v, 3) vertices, (3,)."""
    return 0.5 * vertices.min(axis=0) + 0.5 * vertices.max(axis=0)  # halves first: no overflow


def build_scene(objects: Sequence[Mapping], views: Sequence[Camera], base_dir: Path = Path("."),
                tolerance_px: float = CHORD_TOLERANCE_PX) -> SceneGeometry:
    """Turn the YAML object list into world-space meshes.

    objects : mappings with 'shape' or 'mesh' and the placement keys (center
    or translate, rotate, scale, color as sRGB in [0, 1]); views : every
    camera that renders a panel in any frame (for the tessellation rule);
    base_dir : where relative mesh paths start.

    ``translate`` moves the object's origin; ``center`` moves the object so
    that the centre of the bounding box of its world vertices (after rotate,
    scale and the dropping of bad faces) is exactly ``center``.
    """
    out, warnings = [], []
    for index, obj in enumerate(objects):
        label = _label(obj, index)
        center = None if obj.get("center") is None else np.asarray(obj["center"], dtype=np.float64)
        translate = np.asarray(obj.get("translate") or (0.0, 0.0, 0.0), dtype=np.float64)
        m = world_from_object(translate, obj.get("rotate", (0, 0, 0)), obj.get("scale", 1.0))
        segments = None
        if obj.get("shape"):
            tol = _object_tolerance(obj, translate if center is None else center, views, tolerance_px)
            vertices, faces, segments = _placed_shape(obj, m, tol)
            if center is not None:  # the origin is off the bbox centre (a turned cone): tessellate where it lands
                with np.errstate(invalid="ignore", over="ignore"):
                    landed = _object_tolerance(obj, center - _bbox_centre(vertices), views, tolerance_px)
                if not math.isclose(landed, tol, rel_tol=SAME_TOLERANCE_RTOL):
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
                vertices = vertices + (center - _bbox_centre(vertices))
            if not np.isfinite(vertices).all():
                warnings.append(f"{label}: moving it to center {center.tolist()} overflows float64; skipped")
                continue
        if len(faces):
            color = spaces.srgb_to_linear(obj["color"])  # YAML colours are sRGB-encoded
            out.append(SceneObject(label, vertices, faces, color, index, segments))
    if not out:
        warnings.append("the scene is empty: frames show the background only")
    for w in warnings:
        log.warning(w)
    return SceneGeometry(out, warnings)


# ------------------------------------------------------------ the float32 frame


def _samples(vertices: np.ndarray) -> np.ndarray:
    """At most FRAME_SAMPLES of (v, 3) vertices, an even stride through them."""
    return vertices[:: max(1, -(-len(vertices) // FRAME_SAMPLES))]


def _visible(cam: Camera, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which of (n, 3) world points are inside the view volume of ``cam``, and
    their eye depths. Returns (mask (n,), depth (n,))."""
    eye = spaces.homogeneous(cam.eye_from_world, points)[:, :3]
    clip = spaces.homogeneous(cam.clip_from_eye, eye)
    depth, w = -eye[:, 2], clip[:, 3]
    fr = cam.frustum
    inside = (depth >= fr.near) & (depth <= fr.far) & (w > 0)
    inside &= (np.abs(clip[:, 0]) <= w) & (np.abs(clip[:, 1]) <= w)
    return inside, depth


def float32_frame(geometry: SceneGeometry, views: Sequence[Camera]) -> np.ndarray:
    """The origin (3,) float64 of the float32 frame Embree traces in, chosen
    so that what the cameras see is precise; warns (log and
    ``geometry.warnings``) about what is not.

    Float32 resolves a coordinate to about 6e-8 of its magnitude, so the
    precision of a hit depends on its distance from the frame's origin. The
    origin is the centre of the bounding box of the geometry inside the view
    volume of at least one view (tested on up to FRAME_SAMPLES vertices per
    object, in float64, for every camera of every frame in ``views``): what no
    camera sees (a far-away object outside every view) does not pull it away.
    If no vertex is inside any view (the camera looks between a large plane's
    corners, or at nothing), it is the first view's eye, where the rays start.

    The warning: for each object a camera sees, the float32 spacing at the
    larger of |point - origin| and |camera's near-plane centre - origin| (the
    rays start there) is converted into pixels at the point's depth
    (``Camera.pixels_per_unit``); above FLOAT32_PRECISION_PX the object is
    named. Objects far apart that the cameras see together cannot all be
    precise in one float32 frame. Objects with vertices beyond float32's
    range from the origin (not rendered) are named too.
    """
    views = list(views)
    objects = geometry.objects
    if not objects:
        return np.zeros(3)
    samples = [_samples(o.vertices) for o in objects]
    points = np.concatenate(samples)  # (n, 3), every object's samples
    owner = np.repeat(np.arange(len(objects)), [len(p) for p in samples])  # (n,) object index
    seen = []  # per view that sees something: (view, indices into points, depths)
    with np.errstate(over="ignore", invalid="ignore"):  # a point that overflows is not inside any view
        for cam in views:
            mask, depth = _visible(cam, points)
            if mask.any():
                seen.append((cam, np.flatnonzero(mask), depth[mask]))
    if seen:
        inside = points[np.unique(np.concatenate([idx for _, idx, _ in seen]))]
        origin = _bbox_centre(inside)
    else:  # nothing seen: precise rays at least (and large triangles around the camera)
        origin = views[0].eye if views else _bbox_centre(points)
    worst = np.zeros(len(objects))  # per object: float32 spacing in pixels where a camera sees it
    with np.errstate(over="ignore", invalid="ignore"):
        for cam, idx, depth in seen:
            start = cam.plane_bases[0][0]  # the near-plane centre: where the camera's rays start
            reach = np.maximum(np.abs(points[idx] - origin).max(axis=1), np.abs(start - origin).max())
            px = np.spacing(reach.astype(np.float32)).astype(np.float64) * cam.pixels_per_unit(depth)
            np.maximum.at(worst, owner[idx], np.where(np.isfinite(px), px, np.inf))  # beyond float32: inf
    for obj, bad in zip(objects, worst):
        with np.errstate(over="ignore", invalid="ignore"):
            lost = ~(np.abs(obj.vertices - origin) <= FLOAT32_MAX).all(axis=1)
        messages = []
        if lost.any():
            messages.append(f"{obj.name}: {int(lost.sum())} of {len(lost)} vertices are beyond float32's range "
                            f"(3.4e38) from what the cameras see; their triangles are not rendered")
        if bad > FLOAT32_PRECISION_PX:
            messages.append(f"{obj.name}: float32 resolves it only to {bad:.2g} px where a camera sees it "
                            f"(limit {FLOAT32_PRECISION_PX} px): the cameras see objects too far apart for one "
                            f"float32 frame; move them closer or keep the far ones out of view")
        for message in messages:
            geometry.warnings.append(message)
            log.warning(message)
    return origin
