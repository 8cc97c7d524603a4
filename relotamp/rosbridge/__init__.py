"""rosbridge v2 over a websocket, without ROS: message shapes, a client, a routing server.

The client (`client.RosbridgeClient`) is what the MuSHR executor speaks to a real car's
rosbridge; the server (`server.RosbridgeServer`) routes between clients as rosbridge does,
and is what `relotamp mushr-sim` serves.  Both are asyncio on the `websockets` package
(docs/execution.md says why not roslibpy).
"""
