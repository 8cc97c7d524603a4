"""The plan verifier's rule families, one module each (`relotamp.plan.verifier` runs them):

* `plan_level` — task-hash, the plan's robot start, objects inside the room at the start,
  reported metrics;
* `pieces` — numbers that cannot be sampled (malformed), continuity between segments,
  curvature limits and no reverse while pushing;
* `pushes` — what an action names (action), object_before/after (object-moved), the push
  starting at the bumper (contact), and the tracking of the carried object;
* `sweeps` — the footprint and the carried object against the other objects (collision)
  and the walls (workspace), sample by sample;
* `goals` — every object at its goal at the end.
"""
