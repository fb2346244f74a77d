# Mutants no test can tell from the original, grouped by the reason why.
# function: the mutated function, as benchmarks/results/mutation.json names it (without projrender.);
# changed: the mutated line(s), as the survivor lists them.
- reason: at infinity |w| is exactly 0, and 0 < a positive threshold as 0 <= it; finite centres are far above it
  mutants:
  - function: maths.projection._projection_null_vector
    changed: return null, bool(abs(null[3]) < COP_AT_INFINITY_TOLERANCE * scale)
- reason: 'promoted to float64 by a float64 operand before any arithmetic (numpy''s and numba''s rules), or converted
    again by the callee: float32, integer and float64 inputs give the same bits'
  mutants:
  - function: maths.projection.center_of_projection_h
    changed: m = np.asarray(clip_from_x, dtype=None)
  - function: maths.projection.center_of_projection_h
    changed: m = np.asarray(clip_from_x, )
  - function: maths.projection.center_of_projection_h
    changed: side = -float(np.asarray(back, dtype=None) @ null[:3])
  - function: maths.projection.center_of_projection_h
    changed: side = -float(np.asarray(back, ) @ null[:3])
  - function: maths.projection.unproject
    changed: ndc = np.asarray(ndc, dtype=None).reshape(-1, 3)
  - function: maths.projection.unproject
    changed: ndc = np.asarray(ndc, ).reshape(-1, 3)
  - function: maths.spaces.homogeneous
    changed: points = np.asarray(points, dtype=None).reshape(-1, 3)
  - function: maths.spaces.homogeneous
    changed: points = np.asarray(points, ).reshape(-1, 3)
  - function: maths.spaces.look_at
    changed: eye = np.asarray(eye, dtype=None)
  - function: maths.spaces.look_at
    changed: eye = np.asarray(eye, )
  - function: maths.spaces.look_at
    changed: forward = np.asarray(target, dtype=None) - eye
  - function: maths.spaces.look_at
    changed: forward = np.asarray(target, ) - eye
  - function: maths.camera.Camera.ray_bases
    changed: shift = np.zeros(3) if origin is None else np.asarray(origin, dtype=None)
  - function: maths.camera.Camera.ray_bases
    changed: shift = np.zeros(3) if origin is None else np.asarray(origin, )
  - function: maths.vanishing.vanishing_point_h
    changed: return picture_block(clip_from_world) @ np.asarray(direction, None)
  - function: maths.vanishing.vanishing_point_h
    changed: return picture_block(clip_from_world) @ np.asarray(direction, )
  - function: maths.vanishing.horizon_h
    changed: line = cof @ np.asarray(normal, None)
  - function: maths.vanishing.horizon_h
    changed: line = cof @ np.asarray(normal, )
  - function: maths.vanishing.line_in_pixels
    changed: ln = np.asarray(line_h, None)
  - function: maths.vanishing.line_in_pixels
    changed: ln = np.asarray(line_h, )
  - function: overlay.volume.volume_points
    changed: o, d = camera.rays_ndc(np.asarray(x_n, None), np.asarray(y_n, np.float64))
  - function: overlay.volume.volume_points
    changed: o, d = camera.rays_ndc(np.asarray(x_n, ), np.asarray(y_n, np.float64))
  - function: overlay.volume.volume_points
    changed: o, d = camera.rays_ndc(np.asarray(x_n, np.float64), np.asarray(y_n, None))
  - function: overlay.volume.volume_points
    changed: o, d = camera.rays_ndc(np.asarray(x_n, np.float64), np.asarray(y_n, ))
  - function: overlay.volume.virtual_eye_direction
    changed: cop = np.asarray(cop, dtype=None)
  - function: overlay.volume.virtual_eye_direction
    changed: cop = np.asarray(cop, )
  - function: tracing.base.RebasedTracer.__init__
    changed: self.origin = scene_origin(meshes) if origin is None else np.asarray(origin, dtype=None)
  - function: tracing.base.RebasedTracer.__init__
    changed: self.origin = scene_origin(meshes) if origin is None else np.asarray(origin, )
  - function: tracing.base.RebasedTracer.__init__
    changed: rebased = np.asarray(v, None) - self.origin
  - function: tracing.base.RebasedTracer.__init__
    changed: rebased = np.asarray(v, ) - self.origin
  - function: tracing.base.RebasedTracer.refine
    changed: return _refine_given(self._planes, faces.astype(np.int64), np.ascontiguousarray(origins, None),
  - function: tracing.base.RebasedTracer.refine
    changed: return _refine_given(self._planes, faces.astype(np.int64), np.ascontiguousarray(origins, ),
  - function: tracing.base.RebasedTracer.refine
    changed: np.ascontiguousarray(directions, None), hits.t[index], GRAZING_TOLERANCE)
  - function: tracing.base.RebasedTracer.refine
    changed: np.ascontiguousarray(directions, ), hits.t[index], GRAZING_TOLERANCE)
- reason: 'side is exactly 0 (the depth row does not see depth) or of the order of the matrix''s norm: any positive
    threshold, < or <=, tells them apart'
  mutants:
  - function: maths.projection.center_of_projection_h
    changed: 'if abs(side) < COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[2]) * np.linalg.norm(null):'
  - function: maths.projection.center_of_projection_h
    changed: 'if abs(side) <= COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[2]) / np.linalg.norm(null):'
  - function: maths.projection.center_of_projection_h
    changed: 'if abs(side) <= COP_AT_INFINITY_TOLERANCE / np.linalg.norm(m[2]) * np.linalg.norm(null):'
  - function: maths.projection.center_of_projection_h
    changed: 'if abs(side) <= COP_AT_INFINITY_TOLERANCE * np.linalg.norm(m[3]) * np.linalg.norm(null):'
- reason: 'the value is never exactly 0 here: a zero side was replaced by the back axis''s, and a zero w took the
    branch at infinity'
  mutants:
  - function: maths.projection.center_of_projection_h
    changed: sign = -1.0 if side >= 0.0 else 1.0
  - function: maths.projection.center_of_projection_h
    changed: sign = 1.0 if null[3] >= 0.0 else -1.0
- reason: 'numpy takes any negative size as the one it works out: the same reshape'
  mutants:
  - function: maths.projection.unproject
    changed: ndc = np.asarray(ndc, dtype=np.float64).reshape(-2, 3)
  - function: maths.spaces.homogeneous
    changed: points = np.asarray(points, dtype=np.float64).reshape(-2, 3)
  - function: maths.camera.Camera.pixel_rays
    changed: return o.reshape(-2, 3), d.reshape(-1, 3)
  - function: maths.camera.Camera.pixel_rays
    changed: return o.reshape(-1, 3), d.reshape(-2, 3)
  - function: tracing.base.scene_origin
    changed: verts = [np.asarray(v, dtype=np.float64).reshape(-2, 3) for v, _ in meshes]
- reason: 'h has four columns: 3:5 is column 3, as 3:4'
  mutants:
  - function: maths.projection.unproject
    changed: return h[:, :3] / h[:, 3:5]
  - function: maths.spaces.transform_points
    changed: return h[:, :3] / h[:, 3:5]
- reason: differs only where |vr . vu| is exactly the tolerance
  mutants:
  - function: maths.projection.screen_frustum
    changed: 'if abs(vr @ vu) >= RECTANGLE_TOLERANCE:'
- reason: 'np.empty''s default type is float64: the same array'
  mutants:
  - function: maths.spaces.raster_from_ndc
    changed: out = np.empty(ndc.shape[:-1] + (2,), dtype=None)
  - function: maths.spaces.raster_from_ndc
    changed: out = np.empty(ndc.shape[:-1] + (2,), )
- reason: differs only where |right| is exactly the tolerance
  mutants:
  - function: maths.spaces.look_at
    changed: 'if right_len <= PARALLEL_TOLERANCE:'
- reason: 'rays_ndc converts the samples to the type asked for: the same rays'
  mutants:
  - function: maths.camera.Camera.pixel_rays
    changed: x_n, y_n = self.sample_ndc(rows, offsets, None, index)
- reason: 'a yes/no against 1e-13 of the size: float32 rounding moves the size by 6e-8 of itself, far from any point
    near the threshold'
  mutants:
  - function: maths.vanishing.at_infinity
    changed: p = np.asarray(point_h, None)
  - function: maths.vanishing.at_infinity
    changed: p = np.asarray(point_h, )
  - function: maths.vanishing.line_at_infinity
    changed: ln = np.asarray(line_h, None)
  - function: maths.vanishing.line_at_infinity
    changed: ln = np.asarray(line_h, )
- reason: 'raster_from_ndc reads columns 0 and 1 only: the third changes nothing'
  mutants:
  - function: maths.vanishing.point_pixel
    changed: return raster_from_ndc(p[:3] / p[2], width, height)
- reason: the along-the-view point is exactly 0, below any positive threshold either way
  mutants:
  - function: maths.vanishing.along_the_view
    changed: return bool(np.linalg.norm(point_h) < VANISHING_INFINITY_RTOL * np.linalg.norm(picture_block(clip_from_world)))
- reason: 'no invalid operation (inf - inf) is reachable: cleanup removed non-finite vertices, and the sums of finite
    ones only overflow'
  mutants:
  - function: tracing.base.scene_origin
    changed: 'with np.errstate(over="ignore", invalid=None):'
  - function: tracing.base.scene_origin
    changed: 'with np.errstate(over="ignore", ):'
- reason: called only with the rebased float64 vertices (RebasedTracer), and any integer type indexes alike
  mutants:
  - function: tracing.base.triangle_planes
    changed: tri = np.asarray(v, None)[np.asarray(f, np.int64)]
  - function: tracing.base.triangle_planes
    changed: tri = np.asarray(v, )[np.asarray(f, np.int64)]
  - function: tracing.base.triangle_planes
    changed: tri = np.asarray(v, np.float64)[np.asarray(f, None)]
  - function: tracing.base.triangle_planes
    changed: tri = np.asarray(v, np.float64)[np.asarray(f, )]
- reason: (v1 - v0) x (v2 - v1) = (v1 - v0) x (v2 - v0) exactly; float rounding moves the normal by ~1e-16, far
    below the 1e-12 the refinement claims
  mutants:
  - function: tracing.base.triangle_planes
    changed: normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1])
- reason: 'einsum''s subscripts are case-sensitive letters: the same contraction'
  mutants:
  - function: tracing.base.triangle_planes
    changed: planes.append(np.column_stack([normal, np.einsum("IJ,IJ->I", normal, tri[:, 0])]))
- reason: n . v1 = n . v0 for the triangle's own normal; rounding only
  mutants:
  - function: tracing.base.triangle_planes
    changed: planes.append(np.column_stack([normal, np.einsum("ij,ij->i", normal, tri[:, 1])]))
- reason: 'an empty table is never indexed: only its length is read'
  mutants:
  - function: tracing.base.triangle_planes
    changed: return np.concatenate(planes) if planes else np.zeros((0, 5))
- reason: 'astype(None) and ascontiguousarray(dtype=None) keep the float64 arrays these are: the same arrays'
  mutants:
  - function: tracing.base.refine_pixels
    changed: x_n, y_n = camera.sample_grid(rows, offsets, None)
  - function: tracing.base.refine_pixels
    changed: x_n, y_n = camera.sample_grid(rows, offsets, )
  - function: tracing.base.refine_pixels
    changed: return _refine_rays(camera.ray_bases(tracer.origin, None), x_n, y_n, planes, first_face,
  - function: tracing.base.refine_pixels
    changed: return _refine_rays(camera.ray_bases(tracer.origin, ), x_n, y_n, planes, first_face,
- reason: integer indices of any type index alike (numba compiles the kernel for the type given)
  mutants:
  - function: tracing.base.refine_pixels
    changed: hits.geom_id, hits.prim_id, hits.t, np.asarray(index, None), GRAZING_TOLERANCE)
  - function: tracing.base.refine_pixels
    changed: hits.geom_id, hits.prim_id, hits.t, np.asarray(index, ), GRAZING_TOLERANCE)
  - function: tracing.base.RebasedTracer.refine
    changed: index = np.asarray(index, None)
  - function: tracing.base.RebasedTracer.refine
    changed: index = np.asarray(index, )
- reason: every backend converts the faces itself (uint32 for Embree, an index for the reference)
  mutants:
  - function: tracing.base.RebasedTracer.__init__
    changed: self.local_meshes.append((rebased, np.ascontiguousarray(f, dtype=None)))
  - function: tracing.base.RebasedTracer.__init__
    changed: self.local_meshes.append((rebased, np.ascontiguousarray(f, )))
- reason: 'the pool changes only the speed: results are the same whatever the thread count (tests/test_packets.py,
    the frame does not depend on the thread count)'
  mutants:
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = None
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = ThreadPoolExecutor(self.threads) if (self.pooled and self.threads > 1) and False else
      None
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = ThreadPoolExecutor(None) if self.pooled and self.threads > 1 else None
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = ThreadPoolExecutor(self.threads) if self.pooled and self.threads >= 1 else None
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = ThreadPoolExecutor(self.threads) if self.pooled and self.threads > 2 else None
- reason: range(0, 1, CHUNK_RAYS) and range(0, 2, CHUNK_RAYS) are both [0]
  mutants:
  - function: tracing.base.RebasedTracer.intersect
    changed: range(0, max(n, 2), CHUNK_RAYS))
- reason: 'the pool changes only the speed: map returns results in item order'
  mutants:
  - function: tracing.base.RebasedTracer.map
    changed: 'if self._pool is None or len(items) < 1:'
  - function: tracing.base.RebasedTracer.map
    changed: 'if self._pool is None or len(items) <= 2:'
- reason: '2^-16 n is exact, and the float64 sum of two float32 values of these sizes is exact: rounding it once
    to float32 is float32 arithmetic''s result'
  mutants:
  - function: tracing.base.spawn_origins
    changed: n = np.asarray(normals, dtype=None)
  - function: tracing.base.spawn_origins
    changed: n = np.asarray(normals, )
- reason: p = 0 takes the small-coordinate branch (|p| < 1/32) either way
  mutants:
  - function: tracing.base.spawn_origins
    changed: 'p_i = np.where(p <= 0, bits - of_i, bits + of_i).view(np.float32)  # ULP steps, away from the surface'
- reason: differs only where |n . d| is exactly the tolerance times |n| |d|
  mutants:
  - function: tracing.base._plane_t
    changed: '> grazing * scale -> >= grazing * scale'
- reason: sy divides samples, so sx is a whole float; k % sx and k // sx of it are the same numbers as of the integer
  mutants:
  - function: maths.camera.stratified_offsets
    changed: sx = samples / sy
- reason: 'v - origin has no inf - inf: the vertices are finite and only the origin can be inf (its midpoint overflowed)'
  mutants:
  - function: tracing.base.RebasedTracer.__init__
    changed: 'with np.errstate(over="ignore", invalid=None):'
  - function: tracing.base.RebasedTracer.__init__
    changed: 'with np.errstate(over="ignore", ):'
- reason: the pool changes only the speed, for one thread or a backend that parallelises itself as well
  mutants:
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = ThreadPoolExecutor(self.threads) if (self.pooled and self.threads > 1) or True else None
- reason: 'the pool changes only the speed; a pool for the reference backend (which parallelises inside its kernel)
    launches its kernels from two threads at once, which the run''s workqueue threading layer may abort on (it did
    once in three runs: counted as a kill then), and the product''s OpenMP layer does not'
  mutants:
  - function: tracing.base.RebasedTracer.__init__
    changed: self._pool = ThreadPoolExecutor(self.threads) if self.pooled or self.threads > 1 else None
