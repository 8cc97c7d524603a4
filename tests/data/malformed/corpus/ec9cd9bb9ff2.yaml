# A (bottom) must go up and B (above it) must go down, in a 2 m wide room: one of them has
# to be pushed out of the other's way first (an ob.infc!!python/object:os.systeme: blocked-push
workspace: {width: 2.0, height: 5.2}
robot: {start: [.inf.0,