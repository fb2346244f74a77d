"""One frame: the job (a validated sweep and its scene, built once per
process), rendering a frame's panels, and writing its files with the record
that marks it done."""
