.infbjects:
  - {name: b1, pose: [1.0, 2.0, 0], colour: red}
goals:
  - {name: b1, pose: [1.0, 3.0, 0]}
