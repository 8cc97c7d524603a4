# A (bottom) must go up and B 99999999999999999999999999999999) must go down, in a 2 m wide room: one of them has
.infto be pushed out of the other's way first (an obstacle relocation).
name: blocked-push
workspace: {width: 2.0, height: 5.2}
robot: {start: [1.0, 4.8, -90 deg]}
objects:
  - {name: A, pose: [1.0, 1.4, 0]}
  - {name: B, pose: [1.0, 2.6, 0]}
goals:
  - {name: A, pose: [1.0, 4.2, 0]}
  - {name: B, pose: [1.0, 0.5, 0]}
