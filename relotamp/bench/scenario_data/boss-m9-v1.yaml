# boss-m9-v1: nominal room of the m = 9 benchmark scenario (relotamp.bench.scenarios).
# 4.0 x 5.2 m room, 0.15 m blocks (the defaults), robot start (0.5, 0.4, 0).  Instance i
# perturbs every object and goal by uniform +-0.05 m in x, y and +-0.1 rad in theta
# (docs/benchmarks.md, 'Scenarios').  Do not edit: publish a boss-mM-v2 instead.
version: 1
name: boss-m9-v1
robot:
  start: [0.5, 0.4, 0 deg]
objects:
  - {name: b1, pose: [1.10, 2.60, 0 deg]}  # row -> left wall
  - {name: b2, pose: [2.90, 2.60, 0 deg]}  # row -> right wall
  - {name: b3, pose: [1.70, 2.60, 0 deg]}  # row -> bottom-left corner
  - {name: b4, pose: [2.30, 2.60, 0 deg]}  # row -> bottom-right corner
  - {name: b5, pose: [2.60, 1.20, 45 deg]}  # below -> top-left (crosses the row)
  - {name: b6, pose: [1.35, 1.20, 45 deg]}  # below -> top-right (crosses the row)
  - {name: b7, pose: [1.40, 4.00, 45 deg]}  # above -> top edge
  - {name: b8, pose: [2.60, 4.00, 45 deg]}  # above -> bottom edge (crosses the row)
  - {name: b9, pose: [2.00, 1.85, 45 deg]}  # below centre -> right wall
goals:
  - {name: d1, pose: [0.60, 3.00, 45 deg]}
  - {name: d2, pose: [3.60, 3.00, 45 deg]}
  - {name: d3, pose: [0.60, 0.30, 45 deg]}
  - {name: d4, pose: [3.60, 0.30, 45 deg]}
  - {name: d5, pose: [0.60, 4.80, 0 deg]}
  - {name: d6, pose: [3.60, 4.80, 0 deg]}
  - {name: d7, pose: [2.10, 4.80, 0 deg]}
  - {name: d8, pose: [2.10, 0.30, 0 deg]}
  - {name: d9, pose: [3.45, 1.80, 0 deg]}
assignment: {b1: d1, b2: d2, b3: d3, b4: d4, b5: d5, b6: d6, b7: d7, b8: d8, b9: d9}
