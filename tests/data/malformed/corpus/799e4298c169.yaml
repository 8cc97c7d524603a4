# A 2 m wide room, too narrow for push loops.  Greedy takes the cheap push of A first,
# which parks A in B's only corridor along the le