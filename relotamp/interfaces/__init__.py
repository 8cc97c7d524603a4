"""The abstract interfaces that plugins implement; each module holds one kind's contract."""

from relotamp.interfaces.bench_runner import BenchRunner, RunSpec
from relotamp.interfaces.clearing import ClearingResult, ObstacleClearing
from relotamp.interfaces.controller import CarLimits, CarState, Controller, DriveCommand, Tracker
from relotamp.interfaces.executor import Executor
from relotamp.interfaces.motion_primitive import MotionPrimitive, PathBatch
from relotamp.interfaces.prerelocation import (
    FailureReach,
    PrerelocationOptimizer,
    PrerelocationProblem,
    PrerelocationResult,
)
from relotamp.interfaces.segments import PathPiece, integrate_pieces, sample_pieces
from relotamp.interfaces.sequencer import Sequencer
from relotamp.interfaces.simulator import SimulationReport, Simulator
from relotamp.interfaces.task_loader import TaskLoader
from relotamp.interfaces.transit_planner import TransitPlanner, TransitQuery, TransitResult
from relotamp.interfaces.viewer import Viewer

#: kind name (as in hookspecs.KIND_HOOKS) -> the interface its components implement
KIND_INTERFACES = {
    "motion_primitive": MotionPrimitive,
    "transit_planner": TransitPlanner,
    "optimizer": PrerelocationOptimizer,
    "clearing": ObstacleClearing,
    "sequencer": Sequencer,
    "simulator": Simulator,
    "executor": Executor,
    "controller": Controller,
    "viewer": Viewer,
    "task_loader": TaskLoader,
    "bench_runner": BenchRunner,
}

__all__ = [
    "BenchRunner",
    "CarLimits",
    "CarState",
    "ClearingResult",
    "Controller",
    "DriveCommand",
    "Executor",
    "KIND_INTERFACES",
    "MotionPrimitive",
    "ObstacleClearing",
    "PathBatch",
    "PathPiece",
    "PrerelocationOptimizer",
    "FailureReach",
    "PrerelocationProblem",
    "PrerelocationResult",
    "RunSpec",
    "Sequencer",
    "SimulationReport",
    "Simulator",
    "TaskLoader",
    "Tracker",
    "TransitPlanner",
    "TransitQuery",
    "TransitResult",
    "Viewer",
    "integrate_pieces",
    "sample_pieces",
]
