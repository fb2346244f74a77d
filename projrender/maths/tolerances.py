"""Every numerical tolerance of projrender, each with why it has its value.

Only tolerances live here: thresholds below which a number is treated as
zero, equal or degenerate. Resource limits (config.LimitsConfig), layout
constants (layout, labels) and quality targets (scene.CHORD_TOLERANCE_PX)
stay with the modules they describe. The modules that use a tolerance import
it from here, so the old names (``trace.GRAZING_TOLERANCE``, ...) still work.
"""

# ------------------------------------------------------------------ geometry

#: |up x forward| (both unit vectors) below this means a look-at pose is
#: singular: the right axis would be mostly rounding.
PARALLEL_TOLERANCE = 1e-9
#: |screen edges' cosine| above this means an off-axis screen's three corners
#: do not make a rectangle (a typo, not float64 rounding, which is ~1e-16).
RECTANGLE_TOLERANCE = 1e-6
#: |w| of the centre of projection's homogeneous null vector, relative to its
#: length, below which the centre is at infinity (O = 1 exactly: P_o); O = 1 -
#: 1e-9 still gives a finite centre. The same share of |depth row| |c| is
#: where the depth row's z_c of a centre at infinity is zero, so it cannot
#: orient the direction of projection (the limit P_o with far = inf, whose
#: depth row is exactly (0, 0, 0, -1): the z_c of a direction is exactly 0).
COP_AT_INFINITY_TOLERANCE = 1e-14
#: Largest condition number of P(O): inverting it (rays by unprojection) loses
#: about log10 of it of float64's 16 digits; past 1e12 fewer than four remain.
#: Ordinary cameras are below 1e7 (near 1e-3, far 1e4).
MAX_PROJECTION_CONDITION = 1e12
#: Stored depths within this of 0 or 1 are the ends of [n, f]: float64's
#: rounding of z_n (about 1e-16) must not decide the depth step there.
STORED_END_TOLERANCE = 1e-12

# --------------------------------------------------------------------- scene

#: Faces with area below this times the squared bounding-box diagonal are
#: dropped as degenerate: their sides are under float32's resolution of the
#: rebased coordinates, so Embree could not intersect them reliably anyway.
DEGENERATE_AREA_TOLERANCE = 1e-14
#: Chord tolerances this close give the same segment counts (but at a ceil
#: boundary): a centred symmetric shape is not tessellated twice.
SAME_TOLERANCE_RTOL = 1e-9

# ------------------------------------------------------------------- tracing

#: |n . d| / (|n| |d|) below this means the ray grazes the hit triangle's
#: plane: the float64 refinement keeps Embree's t rather than divide by almost zero.
GRAZING_TOLERANCE = 1e-12
#: Barycentric slack of the reference tracer's triangle test: a ray through a
#: shared edge or vertex computes its barycentrics with different rounding in
#: each neighbour, and with exact bounds (0, 1) both may reject it; 1e-12
#: (about 1e4 ulps of 1) closes that gap and moves no hit measurably.
EDGE_TOLERANCE = 1e-12
#: A packet hit this close to an edge of its triangle (smallest barycentric
#: coordinate) may be a tie: a ray through a shared edge or vertex meets the
#: neighbouring triangles at the same t, and which one is reported depends on
#: the traversal order, which differs between packets and single rays. Such
#: lanes (a handful per frame) are traced again with rtcIntersect1, so they
#: report what the embree backend reports. Ties exactly on an edge have a
#: barycentric of 0 (Embree's watertight test); 1e-6 covers the rounding of
#: 1 - u - v.
EDGE_TIE_BARYCENTRIC = 1e-6
#: The reference tracer's boxes are inflated by this share of the scene's size
#: (and slab tests are inclusive), so a ray grazing a box face at a vertex is
#: not culled by rounding.
BOX_TOLERANCE = 1e-12

# ---------------------------------------------------------------- rasterising

#: Segments shorter than this on the screen (pixels) are not drawn: their
#: direction would be rounding.
MIN_SEGMENT_PX = 1e-6
#: Screen triangles whose doubled area (px^2) is below this are not drawn:
#: their edge functions would divide by almost zero.
MIN_TRIANGLE_AREA_PX2 = 1e-12
#: An edge arrow pointing from the panel centre at a point closer than this
#: (px) has no direction: it points up instead.
MIN_ARROW_DIRECTION_PX = 1e-9

# ------------------------------------------------------------------- overlays

#: A matrix entry counts as changed from the previous frame when it moved by
#: more than this (relative to the largest entry): rounding noise is not news.
MATRIX_CHANGE_TOLERANCE = 1e-9
#: A colour scale of one value is widened by this share of it (or by the
#: absolute floor), so that lo < hi and the colormap does not divide by zero.
RANGE_MIN_SPREAD = 1e-6
RANGE_MIN_SPREAD_ABS = 1e-9
#: A vanishing point (x, y, w) is at infinity when |w| is within this of its
#: size, and a vanishing line (a, b, c) is the line at infinity when |(a, b)|
#: is: the float rounding of an exact zero (O = 1 gives w = 0 exactly; at
#: O = 1 - 1e-9 w is about 1e-9 of the size and the point is finite).
VANISHING_INFINITY_RTOL = 1e-13
#: Scene edges within this angle (degrees) of a vanishing direction belong to
#: its family; ``auto`` merges edge directions within it into one.
VANISHING_FAMILY_DEG = 2.0
