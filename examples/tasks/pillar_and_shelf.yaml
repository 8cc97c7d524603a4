# An L-shaped room with fixed obstacles: a pillar between two blocks and their goals, and
# a shelf along the east wall of the lower arm.  Fixed obstacles never move and nothing may
# touch them; the boundary is a simple polygon (the default is the 4.0 x 5.2 m rectangle).
# See docs/task-files.md ("workspace.boundary", "obstacles").
version: 1
name: pillar-and-shelf
workspace:
  boundary: [[0, 0], [4.0, 0], [4.0, 2.6], [2.4, 2.6], [2.4, 5.2], [0, 5.2]]
obstacles:
  - {name: pillar, pose: [1.2, 2.4, 0], shape: 0.4}
  - name: shelf
    pose: [3.8, 1.3, 0]
    shape: {vertices: [[0.15, -0.6], [0.15, 0.6], [-0.15, 0.6], [-0.15, -0.6]]}
robot:
  start: [2.0, 0.4, 90 deg]
objects:
  - {name: b1, pose: [1.2, 1.2, 0]}
  - {name: b2, pose: [2.8, 1.4, 0]}
goals:
  - {name: b1, pose: [1.2, 4.4, 0]}
  - {name: b2, pose: [0.6, 3.6, 0]}
planner:
  method: relopush-boss
  budget: 60
