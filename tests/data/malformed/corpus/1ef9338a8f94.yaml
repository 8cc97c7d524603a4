goals:
- name: A
  pose: [0.3, 2.4, 0]
- name: B
  pose: [0.3, 3.6, 0]
name: greedy-dead-end
objects:
- name: A
  pose: [1.1, 2.4, 0]
- name: B
  pose: [0.3, 1.2, 0]
robot:
  start: [-.inf, -90 deg]
workspace: {height: 5.2, width: 2.0}
