"""relotamp-random-restart: an example third-party prerelocation optimiser for relotamp."""

from relotamp_random_restart.optimizer import RandomRestartPrerelocation

__all__ = ["RandomRestartPrerelocation"]
__version__ = "0.1.0"
