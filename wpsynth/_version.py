"""The package version (one definition; files record it)."""

__version__ = "0.1.0"
