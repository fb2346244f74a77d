"""YAML objects -> trimesh meshes in world space (float64), checked and reported.

Analytic shapes are surfaces of revolution of a 2-D profile about their own
+y axis (sphere, cylinder, cone, torus, capsule), or flat (box, plane). Their
``center`` is the centre of their bounding box; the transform is
world_from_object = T(center) @ Rz @ Ry @ Rx @ S(scale) (``rotate`` in degrees,
applied about x first, then y, then z).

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

log = logging.getLogger("projrender")

#: Largest allowed distance (pixels) between a tessellated surface and the
#: analytic one, at the closest view of the sweep: a quarter pixel is below
#: what antialiasing with a few samples per pixel resolves.
CHORD_TOLERANCE_PX = 0.25
#: Fewest segments around any curve (keeps far-away shapes recognisable).
MIN_SEGMENTS = 8
#: Most segments around any curve (a camera grazing a surface would ask for
#: millions of triangles; 1024 keeps a sphere near 1M triangles).
MAX_SEGMENTS = 1024
#: Faces with area below this times the squared bounding-box diagonal are
#: dropped as degenerate: their sides are under float32's resolution of the
#: rebased coordinates, so Embree could not intersect them reliably anyway.
DEGENERATE_AREA_TOLERANCE = 1e-14

SHAPES = ("sphere", "box", "cylinder", "cone", "torus", "capsule", "plane")
#: Shapes curved in two directions get half the tolerance in each.
_CURVED_TWO_WAYS = ("sphere", "torus", "capsule")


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
    objects: list[SceneObject]
    warnings: list[str] = field(default_factory=list)

    @property
    def triangle_count(self) -> int:
        return int(sum(len(o.faces) for o in self.objects))


# -------------------------------------------------------------------- transform


def world_from_object(center=(0.0, 0.0, 0.0), rotate=(0.0, 0.0, 0.0), scale=1.0) -> np.ndarray:
    """T(center) @ Rz @ Ry @ Rx @ S(scale), (4, 4) float64; rotate in degrees."""
    rx, ry, rz = np.radians(np.asarray(rotate, dtype=np.float64))

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    m = np.eye(4)
    m[:3, :3] = rot(2, rz) @ rot(1, ry) @ rot(0, rx) @ np.diag(np.broadcast_to(np.asarray(scale, float), (3,)))
    m[:3, 3] = center
    return m


# ----------------------------------------------------------------- tessellation


def segments_for(radius: float, tolerance: float, forced: int | None = None) -> int:
    """Chords around a circle of ``radius`` keeping the sagitta <= ``tolerance``
    (or ``forced`` chords, for studies of the rule itself)."""
    if forced is not None:
        return int(forced)
    if tolerance >= radius:
        return MIN_SEGMENTS
    angle = math.acos(1.0 - tolerance / radius) if tolerance > 0 else 0.0
    if not angle > 0:  # a tolerance below float64's resolution of the radius: as fine as allowed
        return MAX_SEGMENTS
    n = math.ceil(math.pi / angle)
    return int(min(max(n, MIN_SEGMENTS), MAX_SEGMENTS))


def _revolve(profile: np.ndarray, sections: int) -> trimesh.Trimesh:
    """Revolve an (r, h) polyline about the object's +y axis, outward normals."""
    mesh = trimesh.creation.revolve(np.asarray(profile, dtype=np.float64), sections=sections)
    if mesh.volume < 0:
        mesh.invert()
    # trimesh revolves about +z; the object's axis is +y: (x, y, z) -> (x, z, -y)
    mesh.apply_transform(np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]]))
    return mesh


def _arc(cx: float, cy: float, radius: float, a0: float, a1: float, n: int) -> np.ndarray:
    a = np.linspace(a0, a1, n + 1)
    return np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a)])


def shape_mesh(shape: str, params: Mapping, tolerance: float,
               segments: int | None = None) -> tuple[trimesh.Trimesh, int | None]:
    """An analytic shape in object space, tessellated to ``tolerance`` (object
    units), or with ``segments`` around its curves whatever the tolerance.

    Returns (mesh, segments around the main curve, or None for flat shapes).
    """
    two_ways = 0.5 if shape in _CURVED_TWO_WAYS else 1.0
    if shape == "box":
        return trimesh.creation.box(extents=np.broadcast_to(np.asarray(params["size"], float), (3,))), None
    if shape == "plane":
        sx, sz = params["size"]
        v = np.array([[-sx, 0, -sz], [sx, 0, -sz], [sx, 0, sz], [-sx, 0, sz]]) / 2.0
        return trimesh.Trimesh(v, [[0, 2, 1], [0, 3, 2]], process=False), None
    if shape == "sphere":
        r = params["radius"]
        n = segments_for(r, tolerance * two_ways, segments)
        n += -n % 4  # half the circle in the profile, with a vertex ring on the equator (symmetric)
        return _revolve(_arc(0, 0, r, -math.pi / 2, math.pi / 2, n // 2), n), n
    if shape in ("cylinder", "cone"):
        r, h = params["radius"], params["height"]
        n = segments_for(r, tolerance, segments)
        top = [[r, h / 2], [0, h / 2]] if shape == "cylinder" else [[0, h / 2]]
        return _revolve(np.array([[0, -h / 2], [r, -h / 2]] + top), n), n
    if shape == "capsule":
        r, h = params["radius"], params["height"]
        n = segments_for(r, tolerance * two_ways, segments)
        n += n % 4  # each cap is a quarter of the circle
        half = h / 2 - r
        lower = _arc(0, -half, r, -math.pi / 2, 0, n // 4)
        upper = _arc(0, half, r, 0, math.pi / 2, n // 4)
        return _revolve(np.vstack([lower, upper]), n), n
    if shape == "torus":
        major, minor = params["radii"]
        n_major = segments_for(major + minor, tolerance * two_ways, segments)
        n_minor = segments_for(minor, tolerance * two_ways, segments)
        ring = _arc(major, 0, minor, -math.pi, math.pi, n_minor)
        ring[-1] = ring[0]  # closed profile
        return _revolve(ring, n_major), n_major
    raise ValueError(f"unknown shape {shape!r}; expected one of {', '.join(SHAPES)}")


def bounding_radius(shape: str, params: Mapping) -> float:
    """Radius of a sphere about the object's centre enclosing the shape (object units)."""
    if shape == "sphere":
        return float(params["radius"])
    if shape == "box":
        return float(np.linalg.norm(np.broadcast_to(np.asarray(params["size"], float), (3,)))) / 2
    if shape == "plane":
        return float(np.hypot(*params["size"])) / 2
    if shape == "torus":
        return float(sum(params["radii"]))
    return float(math.hypot(params["radius"], params["height"] / 2))


def max_pixels_per_unit(center: np.ndarray, radius: float, views: Iterable[Camera]) -> float:
    """Largest magnification (pixels per scene unit) any view can give a point
    inside the sphere (center (3,), radius), at its closest eye depth >= near."""
    best = 0.0
    for cam in views:
        depth = -(cam.eye_from_world[2, :3] @ center + cam.eye_from_world[2, 3])
        fr = cam.frustum
        if depth + radius < fr.near or depth - radius > fr.far:
            continue  # entirely outside the depth range of this view
        best = max(best, cam.pixels_per_unit(max(fr.near, depth - radius)))
    return best


# ------------------------------------------------------------------ mesh files


def load_mesh_file(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Any format trimesh reads (OBJ, PLY, STL, glTF/GLB, ...), scenes flattened
    with their node transforms. Returns (vertices (v, 3) float64, faces (f, 3)
    int64), unprocessed so that bad geometry can be reported."""
    try:
        loaded = trimesh.load_scene(str(path), process=False)
        mesh = loaded.to_mesh()
    except (ModuleNotFoundError, UnicodeDecodeError):
        # trimesh guesses the encoding of undecodable text with an optional module
        raise SceneError(f"{path}: cannot read mesh (not valid {path.suffix or 'mesh'} data)") from None
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise SceneError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    vertices = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    return vertices, faces


def clean_triangles(vertices: np.ndarray, faces: np.ndarray, label: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Drop what cannot be rendered, and say how much (DESIGN section 6).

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
        diag2 = float(np.sum((tri.reshape(-1, 3).max(0) - tri.reshape(-1, 3).min(0)) ** 2))
        area2 = np.sum(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) ** 2, axis=1)
        drop(area2 > (2.0 * DEGENERATE_AREA_TOLERANCE * diag2) ** 2, "zero area")
    if not len(faces):
        messages.append(f"{label}: no renderable faces left; skipped")
        return vertices[:0], faces, messages
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    shared = int((counts > 2).sum())
    if shared:
        messages.append(f"{label}: non-manifold ({shared} edges shared by more than two faces); rendered as is")
    used, faces = np.unique(faces, return_inverse=True)  # drop unreferenced (maybe non-finite) vertices
    return vertices[used], faces.reshape(-1, 3), messages


# -------------------------------------------------------------------- building


def build_scene(objects: Sequence[Mapping], views: Sequence[Camera], base_dir: Path = Path("."),
                tolerance_px: float = CHORD_TOLERANCE_PX) -> SceneGeometry:
    """Turn the YAML object list into world-space meshes.

    objects : mappings with 'shape' or 'mesh' and the placement keys
    (center/translate, rotate, scale, color as sRGB in [0, 1]); views : every
    camera that renders a panel in any frame (for the tessellation rule);
    base_dir : where relative mesh paths start.
    """
    out, warnings = [], []
    for index, obj in enumerate(objects):
        label = obj.get("name") or (f"objects[{index}] ({obj['shape']})" if obj.get("shape")
                                    else f"objects[{index}] ({obj['mesh']})")
        center = np.asarray(obj.get("center") or obj.get("translate") or (0, 0, 0), dtype=np.float64)
        scale = obj.get("scale", 1.0)
        m = world_from_object(center, obj.get("rotate", (0, 0, 0)), scale)
        segments = None
        if obj.get("shape"):
            smax = float(np.max(np.abs(np.broadcast_to(np.asarray(scale, float), (3,)))))
            ppu = max_pixels_per_unit(center, bounding_radius(obj["shape"], obj) * smax, views)
            tol = (tolerance_px / ppu / smax) if ppu > 0 else math.inf
            mesh, segments = shape_mesh(obj["shape"], obj, tol)
            if segments == MAX_SEGMENTS:
                warnings.append(f"{label}: tessellation capped at {MAX_SEGMENTS} segments; "
                                f"chord error may exceed {tolerance_px} px at the closest view")
            vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
        else:
            try:
                vertices, faces = load_mesh_file(base_dir / obj["mesh"])
            except SceneError as exc:
                raise SceneError(f"scene.objects[{index}].mesh: {exc}") from None
        with np.errstate(invalid="ignore", over="ignore"):  # non-finite input is dropped below
            vertices = vertices @ m[:3, :3].T + m[:3, 3]
        if np.linalg.det(m[:3, :3]) < 0:
            faces = faces[:, ::-1]  # a mirroring scale keeps the winding outward
        vertices, faces, messages = clean_triangles(vertices, faces, label)
        warnings.extend(messages)
        if len(faces):
            color = spaces.srgb_to_linear(obj["color"])  # YAML colours are sRGB-encoded
            out.append(SceneObject(label, vertices, faces, color, index, segments))
    if not out:
        warnings.append("the scene is empty: frames show the background only")
    for w in warnings:
        log.warning(w)
    return SceneGeometry(out, warnings)
