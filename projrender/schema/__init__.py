"""The YAML config: every key, its default and its rule, validated with
pydantic (errors name the key); the hardened YAML loader; the analytic
shapes (each its keys, its mesh and its bounds); the sweep expanded into one
validated config per frame. Imports neither trimesh nor Embree nor numba."""
