"""The contract between the core and its plugins: the abstract interfaces that plugins
implement (one module per kind), the planning context they are handed (`context`), the world
state and the shared path representation (`relotamp.geometry.segments`).  A plugin may rely
on what is exported here, on `relotamp.geometry`, and on the documented toolkits
`relotamp.sequencing` and `relotamp.prerelocation_toolkit`."""

from relotamp.geometry.segments import PathPiece, integrate_pieces, sample_pieces
from relotamp.interfaces.bench_runner import BenchRunner, RunSpec
from relotamp.interfaces.clearing import ClearingResult, ObstacleClearing
from relotamp.interfaces.context import PlanningContext, PrerelocationScreening, SearchStatistics
from relotamp.interfaces.controller import CarLimits, CarState, Controller, DriveCommand, Tracker
from relotamp.interfaces.executor import ExecutionReport, Executor
from relotamp.interfaces.method import MethodPreset
from relotamp.interfaces.motion_primitive import MotionPrimitive, PathBatch
from relotamp.interfaces.prerelocation import (
    FailureReach,
    KnownFailure,
    PrerelocationOptimizer,
    PrerelocationProblem,
    PrerelocationResult,
    PrerelocationStatus,
)
from relotamp.interfaces.sequencer import SearchOutcome, Sequencer
from relotamp.interfaces.simulator import SimulationReport, Simulator
from relotamp.interfaces.state import WorldState
from relotamp.interfaces.task_loader import TaskLoader
from relotamp.interfaces.transit_planner import TransitPlanner, TransitQuery, TransitResult, TransitStatus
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
    "PrerelocationStatus",
    "TransitStatus",
    "MethodPreset",
    "WorldState",
    "SearchOutcome",
    "SearchStatistics",
    "PrerelocationScreening",
    "PlanningContext",
    "KnownFailure",
    "BenchRunner",
    "CarLimits",
    "CarState",
    "ClearingResult",
    "Controller",
    "DriveCommand",
    "ExecutionReport",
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
