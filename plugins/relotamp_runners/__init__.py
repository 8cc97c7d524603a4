"""Built-in benchmark runners: `local` (a pool of fresh processes) and `ray` (a Ray cluster)."""
