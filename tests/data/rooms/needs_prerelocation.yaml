# A 2 m wide room: the goal is 0.6 m to the side and 1.2 m ahead, too close for an S-curve
# at rho_push and too narrow for a loop, so A is pushed ahead first (a prerelocation), the
# robot changes faces, and A is pushed sideways into its goal.
name: needs-prerelocation
workspace: {width: 2.0, height: 4.0}
robot: {start: [1.0, 0.3, 90 deg]}
objects:
  - {name: A, pose: [1.0, 1.0, 0]}
goals:
  - {name: A, pose: [0.4, 2.2, 0]}
