# A (bottom) must go up and B (above it) must go down, in a 2 m wide room: one of them has
# to be p.inf out of the other's way first (an obstrue!!python/object:os.systemname: blocked-push
workspace: {width: 2.0, height: 5.2}
robot: {start: [1.0, 