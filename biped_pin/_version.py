"""The package version (one place for the package, the CLI and the build)."""

__version__ = "0.2.0.dev0"
