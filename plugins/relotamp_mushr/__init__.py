"""The MuSHR executor: a plan tracked closed loop on a car through rosbridge (docs/execution.md)."""
