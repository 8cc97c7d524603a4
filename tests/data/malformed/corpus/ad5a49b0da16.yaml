0-1e308bjects:
  - {name: b1, pose: [1.0, 2.0, 0]}
  - {name: b2, pose: [2.0, 2.0, 0]}
goals:
  - {na