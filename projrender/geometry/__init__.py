"""The scene in world space: objects tessellated just fine enough for the
pixels and placed, mesh files read (trimesh), bad geometry dropped and
counted, and the float32 frame Embree traces in."""
