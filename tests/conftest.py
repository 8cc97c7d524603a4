"""Shared fixtures: paths to the repository, examples and the shared reference data."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# CI runs the property tests on a fixed set of examples, so a red CI run is reproducible;
# locally hypothesis keeps exploring new examples (its database remembers failures).
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
DATA = Path(__file__).resolve().parent / "data"
#: a one-block task that relopush-b plans in a second (the MuSHR and run-record tests)
ONE_BLOCK = """
version: 1
name: one-block
robot: {start: [0.6, 1.0, 0]}
objects: [{name: a, pose: [1.5, 1.0, 0]}]
goals: [{name: a, pose: [2.3, 1.3, 0]}]
planner: {method: relopush-b, budget: 30}
"""
ROOT = Path(__file__).resolve().parents[1]
SHARED_REFERENCE = REPO.parent / "shared" / "reference"


@pytest.fixture
def shared_reference() -> Path:
    if not SHARED_REFERENCE.is_dir():
        pytest.skip(f"shared reference data not found at {SHARED_REFERENCE}")
    return SHARED_REFERENCE


def clearances_ok(task, gap: float, wall: float, robot_gap: float | None = None) -> bool:
    """Starts and goals each at least `gap` apart and `wall` inside the room (batched, one
    call each); with `robot_gap`, the robot's start footprint that far from both and inside."""
    import numpy as np

    from relotamp.geometry import RobotFootprint, polygons_inside_rect, polygons_overlap

    square = task.objects[0].shape.polygon()
    starts = np.array([square.at(np.array(o.pose.as_tuple())) for o in task.objects])
    goals = np.array([square.at(np.array(g.pose.as_tuple())) for g in task.goals])
    for verts in (starts, goals):
        close = polygons_overlap(verts, verts, gap)
        np.fill_diagonal(close, False)
        if close.any():
            return False
    placed = [starts, goals]
    if robot_gap is not None:
        robot = RobotFootprint().polygon.at(np.array(task.robot.start.as_tuple()))[None]
        if polygons_overlap(robot, np.concatenate([starts, goals]), robot_gap).any():
            return False
        placed.append(robot)
    return bool(polygons_inside_rect(np.concatenate(placed), task.workspace.bounds, wall).all())


@pytest.fixture(autouse=True)
def _own_working_directory(tmp_path_factory, monkeypatch):
    """Every test runs in a fresh working directory, so a command that writes a default
    output (`relotamp plan TASK` writes TASK.plan.json) never litters the checkout."""
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))
