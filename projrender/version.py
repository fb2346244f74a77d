"""The package version: one place, imported by whatever records it (manifests,
the config digest, ``--version``). Nothing imports the package root."""

__version__ = "0.1.0"
