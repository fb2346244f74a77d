"""Pure maths, numpy only: the conventions (spaces), the projection family
P(O) and depth under it, cameras and their rays, the clip-space warp, and
every numerical tolerance. Nothing here knows a config, a file or a pixel
buffer."""
