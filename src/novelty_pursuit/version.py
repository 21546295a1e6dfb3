"""The package version, stored in every run's config.json: ``reproduce`` reuses a finished
run only if the same version wrote it, since numbers change between versions."""

__version__ = "0.5.0"
