"""projrender: headless batch renderer of figures and animations about camera projection.

The modules follow DESIGN.md section 8, each importing only those above it:
spaces, projection -> camera -> scene -> trace -> shade -> config, sweep ->
io -> pipeline -> cli.
"""

__version__ = "0.1.0"
