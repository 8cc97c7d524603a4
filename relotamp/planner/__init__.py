"""The planner core: world state, planning context, PT-graph, and the plan assembly."""
