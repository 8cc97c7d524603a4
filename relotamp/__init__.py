"""relotamp: rearrangement planning by a car-like pushing robot (ReloPush-BOSS)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("relotamp")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
