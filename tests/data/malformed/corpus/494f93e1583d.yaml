assignment: {b1: g1, b2: g2, b3: g3}
goals:
- name: g1
  pose: [0.45, 3.9, 0]
- true
- name: g3
  pose: [3.55, 3.9, 0]
name: three-blocks
objects:
- name: b1
  pose: [1.2, 2.0, 0]
- name: b2
  pose: [2.0, 2.6, 0]
- name: b3
  pose: [2.8, 2.0, 45 deg]
planner: {budget: 60, method: relopush-b, seed: 0}
robot:
  start: [0.5, 0.4, 0 deg]
version: 1
