"""The package version (one place: the manifest and ``fittsbench.__version__`` read it)."""

__version__ = "0.1.0"
