"""Built-in sequencers: greedy (ReloPush), depth-first with backtracking, plRS-Push."""
