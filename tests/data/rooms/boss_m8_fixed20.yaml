# scenario:boss-m8-v1#0 (the paper's m = 8 room, instance 0) with 20 fixed 0.12 m posts drawn
# clear of its objects, goals and robot start (numpy default_rng(20)): the room the
# fixed-obstacle cost of collision checking is measured in (docs/benchmarks.md,
# `relotamp bench-graph`; compare with scenario:boss-m8-v1#0).
version: 1
name: boss-m8-v1#0 with 20 fixed obstacles
objects:
- name: b1
  pose: [1.0649958772587855, 2.6380284931979907, -0.005679566176883505]
- name: b2
  pose: [2.8786746328047887, 2.5792934391856366, 0.08523084586388802]
- name: b3
  pose: [1.706506464311617, 2.5521838714138756, 0.026726522316935702]
- name: b4
  pose: [2.27253556821167, 2.5574952314429638, 0.010557112554406639]
- name: b5
  pose: [2.5586983798339498, 1.2307033633400732, 0.8017688480059213]
- name: b6
  pose: [1.3144788116030308, 1.185591716997323, 0.7906857832250517]
- name: b7
  pose: [1.4251424287499646, 3.9641010401855747, 0.7868994639741044]
- name: b8
  pose: [2.568000143681457, 3.9521613622115344, 0.8463734277327077]
goals:
- name: d1
  pose: [0.6303310089360937, 2.952404971240815, 0.849213528561515]
- name: d2
  pose: [3.563481090104089, 2.979148583154309, 0.8117601773597954]
- name: d3
  pose: [0.637712257853509, 0.3480878614106993, 0.6983138092197149]
- name: d4
  pose: [3.61771577818997, 0.34157393076322706, 0.7487511080006337]
- name: d5
  pose: [0.6399264921926896, 4.820390219691842, 0.03416905953411764]
- name: d6
  pose: [3.6466015564255385, 4.806585778137873, -0.05017357647852292]
- name: d7
  pose: [2.079793495373732, 4.788501120200259, -0.03528839999805854]
- name: d8
  pose: [2.1037094971334906, 0.2928677383799721, 0.09678066623895712]
assignment:
  b1: d1
  b2: d2
  b3: d3
  b4: d4
  b5: d5
  b6: d6
  b7: d7
  b8: d8
obstacles:
- name: post1
  pose: [1.664, 0.501, 0]
  shape: 0.12
- name: post2
  pose: [0.345, 4.107, 0]
  shape: 0.12
- name: post3
  pose: [3.159, 0.174, 0]
  shape: 0.12
- name: post4
  pose: [1.881, 3.177, 0]
  shape: 0.12
- name: post5
  pose: [2.189, 0.807, 0]
  shape: 0.12
- name: post6
  pose: [2.749, 3.154, 0]
  shape: 0.12
- name: post7
  pose: [1.879, 1.606, 0]
  shape: 0.12
- name: post8
  pose: [0.686, 2.005, 0]
  shape: 0.12
- name: post9
  pose: [1.109, 3.169, 0]
  shape: 0.12
- name: post10
  pose: [3.013, 1.009, 0]
  shape: 0.12
- name: post11
  pose: [3.791, 1.571, 0]
  shape: 0.12
- name: post12
  pose: [0.298, 1.348, 0]
  shape: 0.12
- name: post13
  pose: [1.468, 1.911, 0]
  shape: 0.12
- name: post14
  pose: [2.117, 2.073, 0]
  shape: 0.12
- name: post15
  pose: [3.013, 2.0, 0]
  shape: 0.12
- name: post16
  pose: [2.149, 4.194, 0]
  shape: 0.12
- name: post17
  pose: [3.358, 3.92, 0]
  shape: 0.12
- name: post18
  pose: [1.222, 4.686, 0]
  shape: 0.12
- name: post19
  pose: [0.841, 4.324, 0]
  shape: 0.12
- name: post20
  pose: [3.753, 0.946, 0]
  shape: 0.12
