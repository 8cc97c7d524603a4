# Three blocks in a mapped lab: the room and its fixed obstacles (a pillar, a table, a
# shelf, an unmapped corner) come from a ROS map_server map, relative to this file.
# See docs/task-files.md ("Occupancy maps") and `relotamp import-map ../maps/lab.yaml`.
version: 1
name: lab-map
workspace:
  map: ../maps/lab.yaml
robot:
  start: [0.6, 0.5, 0 deg]
objects:
  - {name: b1, pose: [1.2, 1.6, 0]}
  - {name: b2, pose: [2.6, 1.5, 0]}
  - {name: b3, pose: [1.2, 4.0, 0]}
goals:
  - {name: b1, pose: [2.0, 4.7, 0]}
  - {name: b2, pose: [3.5, 2.6, 0]}
  - {name: b3, pose: [0.6, 4.7, 0]}
planner:
  method: relopush-boss
  budget: 60
