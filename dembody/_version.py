"""The package version (its own module so that any floor can read it without importing the front door)."""

__version__ = "0.1.0"
