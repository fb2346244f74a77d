"""Embree's ray packets from Python: the ``packets`` tracer backend.

embreex offers Embree's one-ray API only. The Embree library its wheel ships
(``embreex.libs/libembree4-*.so*`` on Linux, ``embreex/.dylibs`` on macOS,
DLLs beside the package on Windows) also has ``rtcIntersect4/8/16``, which
trace 4, 8 or 16 rays at once with Embree's SIMD packet kernels. This module
loads that library with ctypes (no compiler), builds one scene through its C
API (shared vertex and index buffers, the robust flag, as the embree
backend's scene) and calls the packet entry point from numba kernels that
release the GIL, so the tracer's threads trace in parallel.

The packet width is the widest the library's CPU code path traces natively
(``rtcGetDeviceProperty``'s NATIVE_RAY4/8/16_SUPPORTED: 16 with AVX-512, 8
with AVX2, 4 with SSE): a wider packet than the hardware's is split by
Embree into narrower ones, at a cost (on AVX2, rtcIntersect8 is 1.4-2.1x
rtcIntersect16, issue 24). ``PacketTracer(width=...)`` or
``PROJRENDER_PACKET_WIDTH`` forces one. Hits are the same at every width
(t, ids and normals bit for bit) except where two surfaces coincide to
float32 rounding (a box standing on the ground: z-fighting): Embree's 4-,
8- and 16-wide kernels may round such a t a unit apart and pick the other
surface, as two CPUs could before (lecture.yaml: 10 of 518,400 rays).

Two kernels: ``_cast`` takes rays already built (the Tracer protocol's
``cast``), W consecutive rays a packet; ``_trace_pixels`` builds each lane's
ray itself from the camera's affine unprojection (camera.py, "Rays by
unprojection": origin c0 + x a_x + y a_y on the near plane, direction
dc + x da_x + y da_y to the far plane), over pixel tiles of W lanes (4 x 4,
4 x 2, 2 x 2: TILES), which keeps a packet's rays coherent, and writes the
hits straight into the band's arrays. The lanes compute the rays with the
same float32 operations in the same order as ``Camera.pixel_rays``, so both
kernels trace bit-identical rays and every backend sees the same rays.

The C structures (Embree 4, include/embree4/rtcore_ray.h): RTCRayHitW is
the struct-of-arrays RTCRayW (org_x, org_y, org_z, tnear, dir_x, dir_y,
dir_z, time, tfar, mask, id, flags: W lanes each) followed by RTCHitW
(Ng_x, Ng_y, Ng_z, u, v, primID, geomID, then instance ids whose count
depends on how the library was built, so the buffer is given room for
any). Field f of lane k is word f * W + k. The library's version is checked
when it is loaded (``rtcGetDeviceProperty``): only Embree 4 has this layout.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import threading
import weakref
from functools import lru_cache
from pathlib import Path

import numba
import numpy as np

from ..maths.tolerances import EDGE_TIE_BARYCENTRIC
from .base import MISS, UNBOUNDED_T, BackendUnavailable, Hits, Meshes, RebasedTracer, affine_ray

#: Set to a path to load that Embree library instead of the one embreex ships.
LIBRARY_ENV = "PROJRENDER_EMBREE_LIBRARY"
#: The major version whose structure layout this module writes.
EMBREE_MAJOR = 4

# Embree enums (include/embree4/rtcore_*.h)
_DEVICE_PROPERTY_VERSION = 0
_DEVICE_PROPERTY_VERSION_MAJOR = 1
#: RTC_DEVICE_PROPERTY_NATIVE_RAY{4,8,16}_SUPPORTED, by packet width.
_DEVICE_PROPERTY_NATIVE = {4: 32, 8: 33, 16: 34}
_DEVICE_PROPERTY_TRIANGLES = 96
_SCENE_FLAG_ROBUST = 1 << 2
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX = 0
_BUFFER_TYPE_VERTEX = 1
_FORMAT_UINT3 = 0x5003
_FORMAT_FLOAT3 = 0x9003
_RAY_QUERY_FLAG_COHERENT = 1 << 16  # the packet's rays are close together: Embree's coherent traversal
_FEATURE_FLAG_ALL = 0xFFFFFFFF
_INVALID_ID = 0xFFFFFFFF

# RTCRayHitW fields, in order: field f of lane k is word f * W + k
_ORG_X, _ORG_Y, _ORG_Z, _TNEAR = 0, 1, 2, 3
_DIR_X, _DIR_Y, _DIR_Z, _TIME = 4, 5, 6, 7
_TFAR, _MASK, _ID, _FLAGS = 8, 9, 10, 11
_NG_X, _NG_Y, _NG_Z = 12, 13, 14
_U, _V, _PRIM_ID, _GEOM_ID = 15, 16, 17, 18
# RTCRayHit (one ray) word offsets: the same fields, one word each
_ONE_ORG, _ONE_TNEAR, _ONE_DIR, _ONE_TIME, _ONE_TFAR, _ONE_MASK, _ONE_ID, _ONE_FLAGS = 0, 3, 4, 7, 8, 9, 10, 11
_ONE_NG, _ONE_PRIM_ID, _ONE_GEOM_ID = 12, 17, 18
#: Words reserved for one RTCRayHit (19 up to the instance ids).
ONE_RAY_WORDS = 64
#: Words reserved for one RTCRayHitW: 19 W up to the instance ids, which take
#: W (or 2 W) per instance level of the build; 1024 leaves room for 22 levels at 16.
PACKET_WORDS = 1024
#: Embree reads packets with aligned SIMD loads.
PACKET_ALIGN = 64
#: The packet widths Embree's API has, and the pixel tile (columns, rows) of each.
WIDTHS = (4, 8, 16)
TILES = {4: (2, 2), 8: (4, 2), 16: (4, 4)}
#: Forces the packet width (4, 8 or 16) instead of the widest native one.
WIDTH_ENV = "PROJRENDER_PACKET_WIDTH"


class PacketsUnavailable(BackendUnavailable):
    """The Embree library could not be found, loaded or is not Embree 4."""


def library_candidates() -> list[Path]:
    """Where the Embree 4 library that embreex ships can be, in order: the
    ``PROJRENDER_EMBREE_LIBRARY`` override, then the wheel's own folders
    (Linux auditwheel ``embreex.libs``, macOS delocate ``embreex/.dylibs``,
    Windows delvewheel ``embreex.libs`` or the package folder)."""
    override = os.environ.get(LIBRARY_ENV)
    if override:
        return [Path(override)]
    spec = importlib.util.find_spec("embreex")
    if spec is None or spec.origin is None:
        return []
    package = Path(spec.origin).parent
    site = package.parent
    found: list[Path] = []
    for folder, pattern in ((site / "embreex.libs", "libembree4*.so*"), (package / ".dylibs", "libembree4*.dylib"),
                            (site / "embreex.libs", "embree4*.dll"), (package, "embree4*.dll"),
                            (package, "libembree4*.so*")):
        found += sorted(folder.glob(pattern))
    return found


class Library:
    """The Embree C API through ctypes: the calls this backend makes, typed."""

    def __init__(self, path: Path):
        self.path = path
        try:
            lib = ctypes.CDLL(str(path))
        except OSError as e:
            raise PacketsUnavailable(f"cannot load {path}: {e}") from None
        p, i, u, s = ctypes.c_void_p, ctypes.c_int, ctypes.c_uint, ctypes.c_size_t
        for name, restype, argtypes in (
            ("rtcNewDevice", p, [ctypes.c_char_p]),
            ("rtcReleaseDevice", None, [p]),
            ("rtcGetDeviceProperty", ctypes.c_ssize_t, [p, i]),
            ("rtcGetDeviceError", i, [p]),
            ("rtcNewScene", p, [p]),
            ("rtcSetSceneFlags", None, [p, i]),
            ("rtcCommitScene", None, [p]),
            ("rtcReleaseScene", None, [p]),
            ("rtcNewGeometry", p, [p, i]),
            ("rtcSetSharedGeometryBuffer", None, [p, i, u, i, p, s, s, s]),
            ("rtcCommitGeometry", None, [p]),
            ("rtcAttachGeometry", u, [p, p]),
            ("rtcReleaseGeometry", None, [p]),
        ):
            try:
                fn = getattr(lib, name)
            except AttributeError:
                raise PacketsUnavailable(f"{path} has no {name}: not an Embree 4 library") from None
            fn.restype, fn.argtypes = restype, argtypes
            setattr(self, name[3:], fn)
        # the kernels' entry points, pointers passed as 64-bit integers (numba hands array addresses over so)
        word = ctypes.c_uint64
        self.intersect = {}  # packet width -> rtcIntersectW
        for name, arguments in (("rtcIntersect4", 4), ("rtcIntersect8", 4), ("rtcIntersect16", 4),
                                ("rtcIntersect1", 3)):
            try:
                address = ctypes.cast(getattr(lib, name), ctypes.c_void_p).value
            except AttributeError:
                raise PacketsUnavailable(f"{path} has no {name}") from None
            entry = ctypes.CFUNCTYPE(None, *[word] * arguments)(address)
            if name == "rtcIntersect1":
                self.intersect1 = entry
            else:
                self.intersect[int(name[len("rtcIntersect"):])] = entry
        self._lib = lib
        self.device = self.NewDevice(None)
        if not self.device:
            raise PacketsUnavailable(f"{path}: rtcNewDevice failed (error {self.GetDeviceError(None)})")
        self.version = int(self.GetDeviceProperty(self.device, _DEVICE_PROPERTY_VERSION))
        major = int(self.GetDeviceProperty(self.device, _DEVICE_PROPERTY_VERSION_MAJOR))
        if major != EMBREE_MAJOR:
            raise PacketsUnavailable(f"{path} is Embree {major} ({self.version}); the packet layout "
                                     f"written here is Embree {EMBREE_MAJOR}'s")
        if not self.GetDeviceProperty(self.device, _DEVICE_PROPERTY_TRIANGLES):
            raise PacketsUnavailable(f"{path} was built without triangle geometry")
        #: the packet widths the library's code path for this CPU traces natively, narrowest first
        self.native_widths = [w for w in WIDTHS if self.GetDeviceProperty(self.device, _DEVICE_PROPERTY_NATIVE[w])]

    @property
    def width(self) -> int:
        """The packet width to trace with: WIDTH_ENV's if set, else the widest
        native one (4 if the library reports none)."""
        forced = os.environ.get(WIDTH_ENV)
        if forced:
            if forced not in {str(w) for w in WIDTHS}:
                raise PacketsUnavailable(f"{WIDTH_ENV}={forced!r}: not one of {', '.join(map(str, WIDTHS))}")
            return int(forced)
        return max(self.native_widths, default=WIDTHS[0])

    def check(self, what: str) -> None:
        code = self.GetDeviceError(self.device)
        if code:
            raise RuntimeError(f"Embree error {code} in {what}")


@lru_cache(maxsize=1)
def library() -> Library:
    """The Embree library, loaded once per process; raises PacketsUnavailable
    with the reason when no candidate loads."""
    candidates = library_candidates()
    if not candidates:
        raise PacketsUnavailable("the embreex wheel's Embree library was not found")
    problems = []
    for path in candidates:
        try:
            return Library(path)
        except PacketsUnavailable as e:
            problems.append(str(e))
    raise PacketsUnavailable("; ".join(problems))


def aligned_words(n: int, dtype=np.float32) -> np.ndarray:
    """Zeroed (n,) array of 4-byte ``dtype`` whose data starts on a PACKET_ALIGN boundary."""
    raw = np.zeros(n + PACKET_ALIGN // 4, dtype)
    skip = (-raw.ctypes.data % PACKET_ALIGN) // 4
    return raw[skip:skip + n]


# ------------------------------------------------------------------ kernels


@numba.njit(inline="always")
def _start_lane(ray, word, lanes, k, ox, oy, oz, dx, dy, dz, t_far):
    ray[_ORG_X * lanes + k] = ox
    ray[_ORG_Y * lanes + k] = oy
    ray[_ORG_Z * lanes + k] = oz
    ray[_TNEAR * lanes + k] = 0.0
    ray[_DIR_X * lanes + k] = dx
    ray[_DIR_Y * lanes + k] = dy
    ray[_DIR_Z * lanes + k] = dz
    ray[_TIME * lanes + k] = 0.0
    ray[_TFAR * lanes + k] = t_far
    word[_MASK * lanes + k] = _INVALID_ID  # every bit: no masking
    word[_ID * lanes + k] = 0
    word[_FLAGS * lanes + k] = 0
    word[_GEOM_ID * lanes + k] = _INVALID_ID


@numba.njit(inline="always")
def _settle_ties(intersect1, scene, ray, word, lanes, one, valid, t_far, tie):
    """Trace again, one ray at a time, the hit lanes that may be edge ties
    (smallest barycentric <= ``tie``, EDGE_TIE_BARYCENTRIC), writing
    rtcIntersect1's answer into the packet.
    one : (ONE_RAY_WORDS,) float32 scratch, 16-byte aligned."""
    one_word = one.view(np.uint32)
    for k in range(lanes):
        if valid[k] == 0 or word[_GEOM_ID * lanes + k] == _INVALID_ID:
            continue
        u = ray[_U * lanes + k]
        v = ray[_V * lanes + k]
        if min(u, v, 1.0 - u - v) > tie:
            continue
        for a in range(3):
            one[_ONE_ORG + a] = ray[(_ORG_X + a) * lanes + k]
            one[_ONE_DIR + a] = ray[(_DIR_X + a) * lanes + k]
        one[_ONE_TNEAR] = 0.0
        one[_ONE_TIME] = 0.0
        one[_ONE_TFAR] = t_far
        one_word[_ONE_MASK] = _INVALID_ID
        one_word[_ONE_ID] = 0
        one_word[_ONE_FLAGS] = 0
        one_word[_ONE_GEOM_ID] = _INVALID_ID
        intersect1(scene, one.ctypes.data, 0)  # no arguments: as embreex calls it
        ray[_TFAR * lanes + k] = one[_ONE_TFAR]
        for a in range(3):
            ray[(_NG_X + a) * lanes + k] = one[_ONE_NG + a]
        word[_PRIM_ID * lanes + k] = one_word[_ONE_PRIM_ID]
        word[_GEOM_ID * lanes + k] = one_word[_ONE_GEOM_ID]


@numba.njit(inline="always")
def _trace_packet(intersect, intersect1, scene, arguments, ray, word, lanes, one, valid, t_far, tie):
    """rtcIntersectW on the packet's valid lanes, then the possible edge ties one ray at a time."""
    intersect(valid.ctypes.data, scene, ray.ctypes.data, arguments)
    _settle_ties(intersect1, scene, ray, word, lanes, one, valid, t_far, tie)


@numba.njit(inline="always")
def _finish_lane(ray, word, lanes, k, i, t_out, geom_out, prim_out, normal_out):
    geom = word[_GEOM_ID * lanes + k]
    if geom == _INVALID_ID:
        t_out[i] = np.inf
        geom_out[i] = MISS
        prim_out[i] = MISS
        normal_out[i, 0] = 0.0
        normal_out[i, 1] = 0.0
        normal_out[i, 2] = 0.0
    else:
        t_out[i] = ray[_TFAR * lanes + k]
        geom_out[i] = geom
        prim_out[i] = word[_PRIM_ID * lanes + k]
        normal_out[i, 0] = ray[_NG_X * lanes + k]
        normal_out[i, 1] = ray[_NG_Y * lanes + k]
        normal_out[i, 2] = ray[_NG_Z * lanes + k]


@numba.njit(nogil=True, cache=True)
def _cast(intersect, intersect1, scene, arguments, origins, directions, t_far, tie, ray, one, valid,
          t_out, geom_out, prim_out, normal_out):
    """Trace n rays ((n, 3) float32 each), W consecutive rays a packet
    (``intersect``: rtcIntersectW, W = len(valid)).
    tie : EDGE_TIE_BARYCENTRIC (passed in: a cached kernel keeps an imported
    constant's old value); ray : (PACKET_WORDS,) float32, PACKET_ALIGN-aligned scratch; one :
    (ONE_RAY_WORDS,) the same for single rays; valid : (W,) int32 scratch;
    outputs (n,) float32, (n,) int32, (n,) int32, (n, 3) float32."""
    word = ray.view(np.uint32)
    lanes = valid.shape[0]
    n = origins.shape[0]
    for first in range(0, n, lanes):
        used = min(lanes, n - first)
        for k in range(lanes):
            if k < used:
                i = first + k
                _start_lane(ray, word, lanes, k, origins[i, 0], origins[i, 1], origins[i, 2],
                            directions[i, 0], directions[i, 1], directions[i, 2], t_far)
                valid[k] = -1
            else:
                valid[k] = 0
        _trace_packet(intersect, intersect1, scene, arguments, ray, word, lanes, one, valid, t_far, tie)
        for k in range(used):
            _finish_lane(ray, word, lanes, k, first + k, t_out, geom_out, prim_out, normal_out)


@numba.njit(nogil=True, cache=True)
def _trace_pixels(intersect, intersect1, scene, arguments, bases, x_n, y_n, t_far, tie, ray, one, valid,
                  tile_w, t_out, geom_out, prim_out, normal_out, direction_out):
    """Build and trace the rays of an (h, w) block of pixels in tiles of
    ``tile_w`` x W / ``tile_w`` pixels (W = len(valid), TILES).

    bases : (6, 3) float32 rows c0, a_x, a_y (near plane, rebased) and dc,
    da_x, da_y (far minus near), Camera.ray_bases; x_n, y_n : (h, w) float32
    ndc of each pixel's sample (broadcast views are fine). Outputs are
    row-major over the block: t, geometry id, triangle id, Ng, and the ray
    directions (n, 3) float32 for shading. A lane's ray is ``affine_ray``'s,
    in float32: Camera.pixel_rays's, bit for bit."""
    word = ray.view(np.uint32)
    lanes = valid.shape[0]
    tile_h = lanes // tile_w
    h, w = x_n.shape
    for tile_row in range(0, h, tile_h):
        for tile_col in range(0, w, tile_w):
            for k in range(lanes):
                row = tile_row + k // tile_w
                col = tile_col + k % tile_w
                if row < h and col < w:
                    ox, oy, oz, dx, dy, dz = affine_ray(bases, x_n[row, col], y_n[row, col])
                    _start_lane(ray, word, lanes, k, ox, oy, oz, dx, dy, dz, t_far)
                    i = row * w + col
                    direction_out[i, 0] = dx
                    direction_out[i, 1] = dy
                    direction_out[i, 2] = dz
                    valid[k] = -1
                else:
                    valid[k] = 0
            _trace_packet(intersect, intersect1, scene, arguments, ray, word, lanes, one, valid, t_far, tie)
            for k in range(lanes):
                row = tile_row + k // tile_w
                col = tile_col + k % tile_w
                if row < h and col < w:
                    _finish_lane(ray, word, lanes, k, row * w + col, t_out, geom_out, prim_out, normal_out)


# ------------------------------------------------------------------ the tracer


class PacketTracer(RebasedTracer):
    """The Tracer protocol on Embree's rtcIntersect4/8/16 (see the module docstring).

    meshes : sequence of (vertices (v, 3) float64 world, faces (f, 3) int);
    the geometry id of a hit is the index in this sequence. origin : the
    rebased frame's origin (default the bounding-box centre). width : the
    packet width (WIDTHS), default the library's (``Library.width``). Raises
    PacketsUnavailable when the library cannot be used.
    """

    def __init__(self, meshes: Meshes, threads: int | None = None, origin=None, width: int | None = None):
        lib = library()
        super().__init__(meshes, threads, origin)
        self.library = lib
        self.width = int(width) if width is not None else lib.width
        if self.width not in WIDTHS:
            raise ValueError(f"packet width {width!r}: one of {', '.join(map(str, WIDTHS))}")
        self._buffers = []  # Embree reads the shared buffers in place: they live as long as the scene
        scene = lib.NewScene(lib.device)
        self._scene = scene
        self._finalizer = weakref.finalize(self, lib.ReleaseScene, scene)
        lib.SetSceneFlags(scene, _SCENE_FLAG_ROBUST)  # no leaks at shared edges, as the embree backend
        for rebased, faces in self.local_meshes:
            vertices = np.zeros((len(rebased) + 1, 3), np.float32)  # one spare row: Embree reads 16 bytes
            with np.errstate(over="ignore", invalid="ignore"):  # beyond float32: inf, skipped as in embreex
                vertices[:-1] = rebased
            index = np.ascontiguousarray(faces, dtype=np.uint32)
            geometry = lib.NewGeometry(lib.device, _GEOMETRY_TYPE_TRIANGLE)
            lib.SetSharedGeometryBuffer(geometry, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3, vertices.ctypes.data,
                                        0, 12, len(rebased))
            lib.SetSharedGeometryBuffer(geometry, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3, index.ctypes.data,
                                        0, 12, len(index))
            lib.CommitGeometry(geometry)
            lib.AttachGeometry(scene, geometry)  # ids 0, 1, ... in order: the meshes' index
            lib.ReleaseGeometry(geometry)
            self._buffers += [vertices, index]
        lib.CommitScene(scene)
        lib.check("building the packet scene")
        self._arguments = aligned_words(16, np.uint32)  # RTCIntersectArguments, zeroed: no context or callbacks
        self._arguments[0] = _RAY_QUERY_FLAG_COHERENT
        self._arguments[1] = _FEATURE_FLAG_ALL
        self._local = threading.local()  # each thread's scratch (_scratch)

    def close(self):
        super().close()
        self._finalizer()

    def __getstate__(self):
        raise TypeError("a PacketTracer holds an Embree scene; build one per process")

    def _handles(self):
        """The kernels' first arguments: the two entry points, the scene, the arguments' address."""
        return self.library.intersect[self.width], self.library.intersect1, self._scene, self._arguments.ctypes.data

    def _scratch(self):
        """This thread's scratch (calls run on several threads, one at a time on
        each): a packet, a single ray, the lane mask; made on a thread's first call."""
        scratch = getattr(self._local, "scratch", None)
        if scratch is None:
            scratch = self._local.scratch = (aligned_words(PACKET_WORDS), aligned_words(ONE_RAY_WORDS),
                                             aligned_words(self.width, np.int32))
        return scratch

    @staticmethod
    def _outputs(n: int):
        return (np.empty(n, np.float32), np.empty(n, np.int32), np.empty(n, np.int32),
                np.empty((n, 3), np.float32))

    def cast(self, origins: np.ndarray, directions: np.ndarray, t_max: float = 1.0) -> Hits:
        """Nearest hit of each ray in [0, t_max], ``width`` rays a packet, on this thread.

        origins, directions : (n, 3) float32 in the rebased frame. Returns Hits
        (t inf, ids MISS and normal zero where missed)."""
        n = len(origins)
        if self.empty or n == 0:
            return self.misses(n)
        out = self._outputs(n)
        _cast(*self._handles(), np.ascontiguousarray(origins, dtype=np.float32),
              np.ascontiguousarray(directions, dtype=np.float32), np.float32(min(t_max, UNBOUNDED_T)),
              float(EDGE_TIE_BARYCENTRIC), *self._scratch(), *out)
        return Hits(*out)

    def trace_pixels(self, camera, rows, offsets, t_max: float = 1.0):
        """Rays of the pixels of rows [r0, r1), built lane by lane, and their hits.

        The rays are Camera.pixel_rays's (bit for bit); offsets : None for
        pixel centres or (H, W, 2) jitter. Returns (Hits, directions (n, 3) float32)."""
        if self.empty:
            _, direction = camera.pixel_rays(self.origin, offsets, rows)
            return self.misses(len(direction)), direction
        x_n, y_n = camera.sample_grid(rows, offsets, np.float32)
        n = x_n.size
        direction = np.empty((n, 3), np.float32)
        out = self._outputs(n)
        _trace_pixels(*self._handles(), camera.ray_bases(self.origin, np.float32), x_n, y_n,
                      np.float32(min(t_max, UNBOUNDED_T)), float(EDGE_TIE_BARYCENTRIC), *self._scratch(),
                      TILES[self.width][0], *out, direction)
        return Hits(*out), direction
