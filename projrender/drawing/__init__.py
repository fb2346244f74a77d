"""Drawing into panels, arrays in and pixels out: the overlay rasteriser
(numba), text with OpenImageIO's bundled fonts, the label layout solver and
its contrast rule, whole-image kernels, the panel grid and figure sheets,
and the record of every mark for vector output. Knows no config."""
