# Mutants no test can tell from the original, each with the reason.
# function: the mutated function's name (as in benchmarks/results/mutation.json);
# changed: the mutated line(s), as the survivor lists them; reason: why it is equivalent.
- function: maths.projection._projection_null_vector
  changed: return null, bool(abs(null[3]) < COP_AT_INFINITY_TOLERANCE * scale)
  reason: at infinity |w| is exactly 0, and 0 < a positive threshold as 0 <= it; finite centres are far above it
- function: maths.projection.center_of_projection_h
  changed: m = np.asarray(clip_from_x, dtype=None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.projection.center_of_projection_h
  changed: m = np.asarray(clip_from_x, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.projection.center_of_projection_h
  changed: 'if abs(side) < COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[2]) * np.linalg.norm(null):'
  reason: 'side is exactly 0 (the depth row does not see depth) or of the order of the matrix''s norm: any positive
    threshold, < or <=, tells them apart'
- function: maths.projection.center_of_projection_h
  changed: 'if abs(side) <= COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[2]) / np.linalg.norm(null):'
  reason: 'side is exactly 0 (the depth row does not see depth) or of the order of the matrix''s norm: any positive
    threshold, < or <=, tells them apart'
- function: maths.projection.center_of_projection_h
  changed: 'if abs(side) <= COP_AT_INFINITY_TOLERANCE / np.linalg.norm(m[2]) * np.linalg.norm(null):'
  reason: 'side is exactly 0 (the depth row does not see depth) or of the order of the matrix''s norm: any positive
    threshold, < or <=, tells them apart'
- function: maths.projection.center_of_projection_h
  changed: 'if abs(side) <= COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[3]) * np.linalg.norm(null):'
  reason: 'side is exactly 0 (the depth row does not see depth) or of the order of the matrix''s norm: any positive
    threshold, < or <=, tells them apart'
- function: maths.projection.center_of_projection_h
  changed: side = -float(np.asarray(back, dtype=None) @ null[:3])
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.projection.center_of_projection_h
  changed: side = -float(np.asarray(back, ) @ null[:3])
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.projection.center_of_projection_h
  changed: sign = -1.0 if side >= 0.0 else 1.0
  reason: 'the value is never exactly 0 here: a zero side was replaced by the back axis''s, and a zero w took the
    branch at infinity'
- function: maths.projection.center_of_projection_h
  changed: sign = 1.0 if null[3] >= 0.0 else -1.0
  reason: 'the value is never exactly 0 here: a zero side was replaced by the back axis''s, and a zero w took the
    branch at infinity'
- function: maths.projection.unproject
  changed: ndc = np.asarray(ndc, dtype=None).reshape(-1, 3)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.projection.unproject
  changed: ndc = np.asarray(ndc, ).reshape(-1, 3)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.projection.unproject
  changed: ndc = np.asarray(ndc, dtype=np.float64).reshape(-2, 3)
  reason: 'numpy takes any negative size as the one it works out: the same reshape'
- function: maths.projection.unproject
  changed: return h[:, :3] / h[:, 3:5]
  reason: 'h has four columns: 3:5 is column 3, as 3:4'
- function: maths.projection.screen_frustum
  changed: 'if abs(vr @ vu) >= RECTANGLE_TOLERANCE:'
  reason: differs only where |vr . vu| is exactly the tolerance
- function: maths.spaces.raster_from_ndc
  changed: out = np.empty(ndc.shape[:-1] + (2,), dtype=None)
  reason: 'np.empty''s default type is float64: the same array'
- function: maths.spaces.raster_from_ndc
  changed: out = np.empty(ndc.shape[:-1] + (2,), )
  reason: 'np.empty''s default type is float64: the same array'
- function: maths.spaces.transform_points
  changed: return h[:, :3] / h[:, 3:5]
  reason: 'h has four columns: 3:5 is column 3, as 3:4'
- function: maths.spaces.homogeneous
  changed: points = np.asarray(points, dtype=None).reshape(-1, 3)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.spaces.homogeneous
  changed: points = np.asarray(points, ).reshape(-1, 3)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.spaces.homogeneous
  changed: points = np.asarray(points, dtype=np.float64).reshape(-2, 3)
  reason: 'numpy takes any negative size as the one it works out: the same reshape'
- function: maths.spaces.look_at
  changed: eye = np.asarray(eye, dtype=None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.spaces.look_at
  changed: eye = np.asarray(eye, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.spaces.look_at
  changed: forward = np.asarray(target, dtype=None) - eye
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.spaces.look_at
  changed: forward = np.asarray(target, ) - eye
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.spaces.look_at
  changed: 'if right_len <= PARALLEL_TOLERANCE:'
  reason: differs only where |right| is exactly the tolerance
- function: maths.camera.Camera.ray_bases
  changed: shift = np.zeros(3) if origin is None else np.asarray(origin, dtype=None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.camera.Camera.ray_bases
  changed: shift = np.zeros(3) if origin is None else np.asarray(origin, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.camera.Camera.pixel_rays
  changed: x_n, y_n = self.sample_ndc(rows, offsets, None, index)
  reason: 'rays_ndc converts the samples to the type asked for: the same rays'
- function: maths.camera.Camera.pixel_rays
  changed: return o.reshape(-2, 3), d.reshape(-1, 3)
  reason: 'numpy takes any negative size as the one it works out: the same reshape'
- function: maths.camera.Camera.pixel_rays
  changed: return o.reshape(-1, 3), d.reshape(-2, 3)
  reason: 'numpy takes any negative size as the one it works out: the same reshape'
- function: maths.vanishing.vanishing_point_h
  changed: return picture_block(clip_from_world) @ np.asarray(direction, None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.vanishing.vanishing_point_h
  changed: return picture_block(clip_from_world) @ np.asarray(direction, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.vanishing.at_infinity
  changed: p = np.asarray(point_h, None)
  reason: 'a yes/no against 1e-13 of the size: float32 rounding moves the size by 6e-8 of itself, far from any point
    near the threshold'
- function: maths.vanishing.at_infinity
  changed: p = np.asarray(point_h, )
  reason: 'a yes/no against 1e-13 of the size: float32 rounding moves the size by 6e-8 of itself, far from any point
    near the threshold'
- function: maths.vanishing.point_pixel
  changed: return raster_from_ndc(p[:3] / p[2], width, height)
  reason: 'raster_from_ndc reads columns 0 and 1 only: the third changes nothing'
- function: maths.vanishing.horizon_h
  changed: line = cof @ np.asarray(normal, None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.vanishing.horizon_h
  changed: line = cof @ np.asarray(normal, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.vanishing.line_at_infinity
  changed: ln = np.asarray(line_h, None)
  reason: 'a yes/no against 1e-13 of the size: float32 rounding moves the size by 6e-8 of itself, far from any point
    near the threshold'
- function: maths.vanishing.line_at_infinity
  changed: ln = np.asarray(line_h, )
  reason: 'a yes/no against 1e-13 of the size: float32 rounding moves the size by 6e-8 of itself, far from any point
    near the threshold'
- function: maths.vanishing.line_in_pixels
  changed: ln = np.asarray(line_h, None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.vanishing.line_in_pixels
  changed: ln = np.asarray(line_h, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: maths.vanishing.along_the_view
  changed: return bool(np.linalg.norm(point_h) < VANISHING_INFINITY_RTOL * np.linalg.norm(picture_block(clip_from_world)))
  reason: the along-the-view point is exactly 0, below any positive threshold either way
- function: overlay.volume.volume_points
  changed: o, d = camera.rays_ndc(np.asarray(x_n, None), np.asarray(y_n, np.float64))
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: overlay.volume.volume_points
  changed: o, d = camera.rays_ndc(np.asarray(x_n, ), np.asarray(y_n, np.float64))
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: overlay.volume.volume_points
  changed: o, d = camera.rays_ndc(np.asarray(x_n, np.float64), np.asarray(y_n, None))
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: overlay.volume.volume_points
  changed: o, d = camera.rays_ndc(np.asarray(x_n, np.float64), np.asarray(y_n, ))
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: overlay.volume.virtual_eye_direction
  changed: cop = np.asarray(cop, dtype=None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: overlay.volume.virtual_eye_direction
  changed: cop = np.asarray(cop, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.scene_origin
  changed: verts = [np.asarray(v, dtype=np.float64).reshape(-2, 3) for v, _ in meshes]
  reason: 'numpy takes any negative size as the one it works out: the same reshape'
- function: tracing.base.scene_origin
  changed: 'with np.errstate(over="ignore", invalid=None):'
  reason: 'no invalid operation (inf - inf) is reachable: cleanup removed non-finite vertices, and the sums of finite
    ones only overflow'
- function: tracing.base.scene_origin
  changed: 'with np.errstate(over="ignore", ):'
  reason: 'no invalid operation (inf - inf) is reachable: cleanup removed non-finite vertices, and the sums of finite
    ones only overflow'
- function: tracing.base.triangle_planes
  changed: tri = np.asarray(v, None)[np.asarray(f, np.int64)]
  reason: called only with the rebased float64 vertices (RebasedTracer), and any integer type indexes alike
- function: tracing.base.triangle_planes
  changed: tri = np.asarray(v, )[np.asarray(f, np.int64)]
  reason: called only with the rebased float64 vertices (RebasedTracer), and any integer type indexes alike
- function: tracing.base.triangle_planes
  changed: tri = np.asarray(v, np.float64)[np.asarray(f, None)]
  reason: called only with the rebased float64 vertices (RebasedTracer), and any integer type indexes alike
- function: tracing.base.triangle_planes
  changed: tri = np.asarray(v, np.float64)[np.asarray(f, )]
  reason: called only with the rebased float64 vertices (RebasedTracer), and any integer type indexes alike
- function: tracing.base.triangle_planes
  changed: normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1])
  reason: (v1 - v0) x (v2 - v1) = (v1 - v0) x (v2 - v0) exactly; float rounding moves the normal by ~1e-16, far
    below the 1e-12 the refinement claims
- function: tracing.base.triangle_planes
  changed: planes.append(np.column_stack([normal, np.einsum("IJ,IJ->I", normal, tri[:, 0])]))
  reason: 'einsum''s subscripts are case-sensitive letters: the same contraction'
- function: tracing.base.triangle_planes
  changed: planes.append(np.column_stack([normal, np.einsum("ij,ij->i", normal, tri[:, 1])]))
  reason: n . v1 = n . v0 for the triangle's own normal; rounding only
- function: tracing.base.triangle_planes
  changed: return np.concatenate(planes) if planes else np.zeros((0, 5))
  reason: 'an empty table is never indexed: only its length is read'
- function: tracing.base.refine_pixels
  changed: x_n, y_n = camera.sample_grid(rows, offsets, None)
  reason: 'astype(None) and ascontiguousarray(dtype=None) keep the float64 arrays these are: the same arrays'
- function: tracing.base.refine_pixels
  changed: x_n, y_n = camera.sample_grid(rows, offsets, )
  reason: 'astype(None) and ascontiguousarray(dtype=None) keep the float64 arrays these are: the same arrays'
- function: tracing.base.refine_pixels
  changed: return _refine_rays(camera.ray_bases(tracer.origin, None), x_n, y_n, planes, first_face,
  reason: 'astype(None) and ascontiguousarray(dtype=None) keep the float64 arrays these are: the same arrays'
- function: tracing.base.refine_pixels
  changed: return _refine_rays(camera.ray_bases(tracer.origin, ), x_n, y_n, planes, first_face,
  reason: 'astype(None) and ascontiguousarray(dtype=None) keep the float64 arrays these are: the same arrays'
- function: tracing.base.refine_pixels
  changed: hits.geom_id, hits.prim_id, hits.t, np.asarray(index, None), GRAZING_TOLERANCE)
  reason: integer indices of any type index alike (numba compiles the kernel for the type given)
- function: tracing.base.refine_pixels
  changed: hits.geom_id, hits.prim_id, hits.t, np.asarray(index, ), GRAZING_TOLERANCE)
  reason: integer indices of any type index alike (numba compiles the kernel for the type given)
- function: tracing.base.RebasedTracer.__init__
  changed: self.origin = scene_origin(meshes) if origin is None else np.asarray(origin, dtype=None)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.__init__
  changed: self.origin = scene_origin(meshes) if origin is None else np.asarray(origin, )
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.__init__
  changed: rebased = np.asarray(v, None) - self.origin
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.__init__
  changed: rebased = np.asarray(v, ) - self.origin
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.__init__
  changed: self.local_meshes.append((rebased, np.ascontiguousarray(f, dtype=None)))
  reason: every backend converts the faces itself (uint32 for Embree, an index for the reference)
- function: tracing.base.RebasedTracer.__init__
  changed: self.local_meshes.append((rebased, np.ascontiguousarray(f, )))
  reason: every backend converts the faces itself (uint32 for Embree, an index for the reference)
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = None
  reason: 'the pool changes only the speed: results are the same whatever the thread count (tests/test_packets.py,
    the frame does not depend on the thread count)'
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = ThreadPoolExecutor(self.threads) if (self.pooled and self.threads > 1) and False else None
  reason: 'the pool changes only the speed: results are the same whatever the thread count (tests/test_packets.py,
    the frame does not depend on the thread count)'
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = ThreadPoolExecutor(None) if self.pooled and self.threads > 1 else None
  reason: 'the pool changes only the speed: results are the same whatever the thread count (tests/test_packets.py,
    the frame does not depend on the thread count)'
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = ThreadPoolExecutor(self.threads) if self.pooled and self.threads >= 1 else None
  reason: 'the pool changes only the speed: results are the same whatever the thread count (tests/test_packets.py,
    the frame does not depend on the thread count)'
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = ThreadPoolExecutor(self.threads) if self.pooled and self.threads > 2 else None
  reason: 'the pool changes only the speed: results are the same whatever the thread count (tests/test_packets.py,
    the frame does not depend on the thread count)'
- function: tracing.base.RebasedTracer.intersect
  changed: range(0, max(n, 2), CHUNK_RAYS))
  reason: range(0, 1, CHUNK_RAYS) and range(0, 2, CHUNK_RAYS) are both [0]
- function: tracing.base.RebasedTracer.map
  changed: 'if self._pool is None or len(items) < 1:'
  reason: 'the pool changes only the speed: map returns results in item order'
- function: tracing.base.RebasedTracer.map
  changed: 'if self._pool is None or len(items) <= 2:'
  reason: 'the pool changes only the speed: map returns results in item order'
- function: tracing.base.RebasedTracer.refine
  changed: index = np.asarray(index, None)
  reason: integer indices of any type index alike (numba compiles the kernel for the type given)
- function: tracing.base.RebasedTracer.refine
  changed: index = np.asarray(index, )
  reason: integer indices of any type index alike (numba compiles the kernel for the type given)
- function: tracing.base.RebasedTracer.refine
  changed: return _refine_given(self._planes, faces.astype(np.int64), np.ascontiguousarray(origins, None),
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.refine
  changed: return _refine_given(self._planes, faces.astype(np.int64), np.ascontiguousarray(origins, ),
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.refine
  changed: np.ascontiguousarray(directions, None), hits.t[index], GRAZING_TOLERANCE)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.RebasedTracer.refine
  changed: np.ascontiguousarray(directions, ), hits.t[index], GRAZING_TOLERANCE)
  reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
- function: tracing.base.spawn_origins
  changed: n = np.asarray(normals, dtype=None)
  reason: '2^-16 n is exact, and the float64 sum of two float32 values of these sizes is exact: rounding it once
    to float32 is float32 arithmetic''s result'
- function: tracing.base.spawn_origins
  changed: n = np.asarray(normals, )
  reason: '2^-16 n is exact, and the float64 sum of two float32 values of these sizes is exact: rounding it once
    to float32 is float32 arithmetic''s result'
- function: tracing.base.spawn_origins
  changed: 'p_i = np.where(p <= 0, bits - of_i, bits + of_i).view(np.float32)  # ULP steps, away from the surface'
  reason: p = 0 takes the small-coordinate branch (|p| < 1/32) either way
- function: tracing.base._plane_t
  changed: '> grazing * scale -> >= grazing * scale'
  reason: differs only where |n . d| is exactly the tolerance times |n| |d|
- function: maths.camera.stratified_offsets
  changed: sx = samples / sy
  reason: sy divides samples, so sx is a whole float; k % sx and k // sx of it are the same numbers as of the integer
- function: tracing.base.RebasedTracer.__init__
  changed: 'with np.errstate(over="ignore", invalid=None):'
  reason: 'v - origin has no inf - inf: the vertices are finite and only the origin can be inf (its midpoint overflowed)'
- function: tracing.base.RebasedTracer.__init__
  changed: 'with np.errstate(over="ignore", ):'
  reason: 'v - origin has no inf - inf: the vertices are finite and only the origin can be inf (its midpoint overflowed)'
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = ThreadPoolExecutor(self.threads) if (self.pooled and self.threads > 1) or True else None
  reason: the pool changes only the speed, for one thread or a backend that parallelises itself as well
- function: tracing.base.RebasedTracer.__init__
  changed: self._pool = ThreadPoolExecutor(self.threads) if self.pooled or self.threads > 1 else None
  reason: 'the pool changes only the speed; a pool for the reference backend (which parallelises inside its kernel)
    launches its kernels from two threads at once, which the run''s workqueue threading layer may abort on (it did
    once in three runs: counted as a kill then), and the product''s OpenMP layer does not'
