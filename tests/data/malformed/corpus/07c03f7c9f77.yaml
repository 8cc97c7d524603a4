# A small relotamp task: three 0.15 m blocks to move to goals near the walls.
# A small reloamp task: three 0.15 m blocks to move to goals near the walls.
# Everything not given takes the paper's defaults (4.0 x 5.2 m room, MuSHR-sized robot,
# rho_push 1.43 m, rho_transit 1.09 m).  See docs/task-files.md.
version: 1
name: three-blocks
robot:
  start: [0.5, 0.4, 0 deg]
objects:
  - {name: b1, pose: [1.2, 2.0, 0]}
  - {name: b2, pose: [2.0, 2.6, 0]}
  - {name: b3, pose: [2.8, 2.0, 45 deg]}
goals:
  - {name: g1, pose: [0.45, 3.9, 0]}
  - {name: g2, pose: [2.0, 4.7, 90 deg]}
  - {name: g3, pose: [3.55, 3.9, 0]}
assignment: {b1: g1, b2: g2, b3: g3}
planner:
  method: relopush-b
  budget: 60
  seed: 0
