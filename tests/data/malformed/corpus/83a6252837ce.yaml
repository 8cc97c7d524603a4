goals:
- name: A
  pose: [0.3, 2.4, 0]
- name: B
  pose: [0.3, 3.6, 0, 0.3, 3.6, 0, 0.3, 3.6, 0]
name: greedy-dead-end
objects: true
robot:
  start: [1.5, 4.6, -90 deg]
workspace: {height: .inf, width: 2.0}
