"""relotamp's built-in Dubins motion primitive (batched numpy), registered as "dubins"."""

from relotamp_dubins.primitive import WORD_NAMES, DubinsPrimitive

__all__ = ["DubinsPrimitive", "WORD_NAMES"]
