"""The package version, in a leaf module so that any layer can read it without importing
the front door (whose lazy attributes reach every layer)."""

__version__ = "0.2.0"
