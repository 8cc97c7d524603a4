goals:
- name: A
  pose: [0.4, 2.2, 0]
name: .inf
objects:
- name: A
  pose: [1.0, 1.0, 0]
robot:
  start: [1.0, 0.3, 90 deg]
workspace: {height: 4.0, width: 2.0}
