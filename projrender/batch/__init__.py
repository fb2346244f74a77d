"""Sweeps as batch jobs: frame selection, resuming, worker processes, Dask,
shards and assembling them, and one ``finish`` for the products of a
complete sweep."""
