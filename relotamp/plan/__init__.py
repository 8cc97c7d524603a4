"""Plans: the model (plan files), trajectory sampling and export, and the independent verifier."""
