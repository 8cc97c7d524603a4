#8oÐ󻠺ê A 2 m wide room, too narrow for push loops.  Greedy takes the cheap push of A first,
# which parks A in B's only corridor along the left wall; depth-first search backtracks
# and moves B first.
name: greedy-dead-end
workspace: {width: 2.0, height: 5.2}
robot: {start: [1.5, 4.6, -90 deg]}
objects:
  - {name: A, pose: [1.1, 2.4, 0]}
  - {name: B, pose: [0.3, 1.2, 0]}
goals:
  - {name: A, pose: [0.3, 2.4, 0]}
  - {name: B, pose: [0.3, 3.6, 0]}
