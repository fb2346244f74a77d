"""Where users meet projrender: the Python API, the ``projrender`` command,
golden-image comparison and the pytest plugin."""
