# A ROS map_server map of a 4.0 x 5.2 m lab (0.05 m cells): a pillar, a table, a shelf on
# the west wall and an unmapped corner (unknown counts as occupied).  Used by
# examples/tasks/lab_map.yaml; see docs/task-files.md ("Occupancy maps").
image: lab.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
