"""A simulated MuSHR car behind a rosbridge-protocol websocket (`relotamp mushr-sim`).

`world` integrates the car (kinematic bicycle) and the blocks; `sim` serves it on a
`relotamp.rosbridge.server.RosbridgeServer`, applies the mux timeout, publishes poses and
injects faults; `runner` runs a simulator in a background thread (tests, scripts).
"""
