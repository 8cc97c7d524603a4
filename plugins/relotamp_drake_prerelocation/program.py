"""One local solve of the prerelocation program with pydrake (imported here, lazily).

The cost is a Python function of z = o_pre that Drake calls with AutoDiffXd inputs: it
takes their values and derivatives, evaluates the fixed-word Dubins length and its analytic
gradient (`model.PrerelocationProgram.evaluate`) and returns an AutoDiffXd whose derivatives are that
gradient chained with the inputs' derivatives (no finite differences).  The constraints
are one Python function of the same kind (the word pair's arcs >= 0 and existence, the
pushes' room and clearance rows).  Cost and constraints share one evaluation per point.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

# SNOPT (Fortran) buffers its factorisation reports on unit 6 and flushes them at exit,
# past the redirection below; unbuffered, they go where fd 1 points during the solve.
# Read when libgfortran loads, i.e. only if pydrake was not imported before this module.
os.environ.setdefault("GFORTRAN_UNBUFFERED_PRECONNECTED", "y")

from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import IpoptSolver, MathematicalProgram, NloptSolver, SnoptSolver, SolverOptions

from relotamp_drake_prerelocation.model import Evaluation, Layout, PrerelocationProgram

SOLVERS = {"snopt": SnoptSolver, "ipopt": IpoptSolver, "nlopt": NloptSolver}

#: defaults tuned for a 3-variable program in metres; `solver_options` override them.
#: SNOPT's "Verify level" -1: the gradients are analytic (and tested against central
#: differences), so SNOPT's own finite-difference check at the start of every solve would
#: only cost evaluations; it does not change the iterates
DEFAULT_OPTIONS: dict[str, dict[str, Any]] = {
    "snopt": {"Major optimality tolerance": 1e-4, "Major feasibility tolerance": 1e-5, "Verify level": -1},
    "ipopt": {"print_level": 0, "tol": 1e-6, "acceptable_tol": 1e-4},
    "nlopt": {NloptSolver.AlgorithmName(): "LD_SLSQP", NloptSolver.XRelativeToleranceName(): 1e-7},
}
#: the option that caps iterations, per solver (NLopt counts evaluations)
ITERATION_OPTION = {"snopt": "Major iterations limit", "ipopt": "max_iter", "nlopt": NloptSolver.MaxEvalName()}
#: NLopt evaluations per requested iteration
NLOPT_EVALUATIONS_PER_ITERATION = 4

_solver_instances: dict[str, Any] = {}


def _libc_fflush() -> None:
    global _libc
    if _libc is None:
        try:
            _libc = ctypes.CDLL(None)
        except OSError:  # pragma: no cover - no C library to talk to
            _libc = False
    if _libc:
        _libc.fflush(None)


_libc = None


@contextlib.contextmanager
def _quiet_stdout(active: bool):
    """SNOPT's factorisation reports ("XXX Singular basis ...") go to the process's stdout
    whatever its print options say; send file descriptor 1 to /dev/null during a solve."""
    if not active:
        yield
        return
    sys.stdout.flush()
    _libc_fflush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        yield
    finally:
        _libc_fflush()  # SNOPT writes through C stdio: empty its buffer while fd 1 is /dev/null
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


@contextlib.contextmanager
def _quiet_drake_log(active: bool):
    """IPOPT's iteration-limit warning goes through Drake's log; an iteration cap is part
    of the design here, so hide the warning during the solve."""
    if not active:
        yield
        return
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def solver_instance(name: str):
    solver = _solver_instances.get(name)
    if solver is None:
        solver = _solver_instances[name] = SOLVERS[name]()
        if not solver.available() or not solver.enabled():
            raise RuntimeError(f"the Drake solver {name!r} is not available in this build of pydrake")
    return solver


def solver_options(name: str, max_iterations: int, user: dict[str, Any] | None) -> SolverOptions:
    solver = solver_instance(name)
    opts = SolverOptions()
    limit = max_iterations * (NLOPT_EVALUATIONS_PER_ITERATION if name == "nlopt" else 1)
    merged = {**DEFAULT_OPTIONS[name], ITERATION_OPTION[name]: int(limit), **(user or {})}
    for key, value in merged.items():
        if isinstance(value, bool):
            value = int(value)
        opts.SetOption(solver.solver_id(), key, value)
    return opts


def check_options(name: str, options: SolverOptions) -> None:
    """Solve a one-variable program with `options`; raises RuntimeError if the solver
    rejects one of them."""
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(1, "x")
    prog.AddQuadraticCost([[2.0]], [0.0], x)
    prog.AddBoundingBoxConstraint(-1.0, 1.0, x)
    with _quiet_stdout(name == "snopt"), _quiet_drake_log(name == "ipopt"):
        solver_instance(name).Solve(prog, np.array([0.5]), options)


@dataclass(frozen=True)
class LocalSolve:
    """The outcome of one fixed-word solve."""

    z: np.ndarray
    success: bool
    status: str  # Drake's SolutionResult, e.g. "kSolutionFound"
    exit_code: int | None  # the solver's own code (SNOPT info, IPOPT / NLopt status)
    evaluations: int  # distinct points evaluated
    wall_time: float


def _exit_code(name: str, result) -> int | None:
    try:
        details = result.get_solver_details()
    except Exception:  # pragma: no cover - solver without details
        return None
    if name == "snopt":
        return int(details.info)
    return int(details.status)


def drake_functions(program: PrerelocationProgram, words: tuple[int, int], branch, layout: Layout):
    """The cost f(z) and the constraints g(z) exactly as given to Drake, for one word pair,
    branch and layout: called with AutoDiffXd arrays they return AutoDiffXd values whose
    derivatives are the analytic gradients chained with the inputs' derivatives; with floats,
    floats.  Both share one evaluation per point; the third function counts the points."""
    last: list = [None, None, 0]  # the z of the last evaluation, its result, the count

    def evaluate(v: np.ndarray) -> Evaluation:
        key = v.tobytes()
        if last[0] != key:
            last[0], last[1] = key, program.evaluate(v, words, branch, layout)
            last[2] += 1
        return last[1]

    def f(z):
        if z.dtype == object:
            e = evaluate(ExtractValue(z).reshape(-1))
            return AutoDiffXd(e.cost, e.grad @ ExtractGradient(z))
        return evaluate(np.asarray(z, dtype=float)).cost

    def g(z):
        if z.dtype == object:
            e = evaluate(ExtractValue(z).reshape(-1))
            return InitializeAutoDiff(e.g.reshape(-1, 1), e.J @ ExtractGradient(z)).reshape(-1)
        return evaluate(np.asarray(z, dtype=float)).g

    return f, g, lambda: last[2]


def solve_fixed_words(
    program: PrerelocationProgram,
    words: tuple[int, int],
    branch: tuple[float, float, float, float],
    layout: Layout,
    z0: np.ndarray,
    box: tuple[np.ndarray, np.ndarray],
    solver: str,
    options: SolverOptions,
) -> LocalSolve:
    """Minimise the fixed-word cost from z0 subject to the box on (x, y, θ) and every
    constraint row of `program` (arcs >= 0 on `branch`, existence, room, clearance)."""
    t0 = time.perf_counter()
    f, g, count = drake_functions(program, words, branch, layout)
    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(3, "o_pre")
    prog.AddCost(f, z)
    prog.AddBoundingBoxConstraint(box[0], box[1], z)
    lo, hi = program.bounds(words, layout)
    prog.AddConstraint(g, lo, hi, z, description="arcs >= 0, words exist, pushes in the room and clear")
    start = np.clip(np.asarray(z0, dtype=float), box[0], box[1])
    with _quiet_stdout(solver == "snopt"), _quiet_drake_log(solver == "ipopt"):
        result = solver_instance(solver).Solve(prog, start, options)
    zs = np.asarray(result.GetSolution(z), dtype=float)
    if not np.isfinite(zs).all():
        zs = start
    return LocalSolve(
        z=zs,
        success=bool(result.is_success()),
        status=result.get_solution_result().name,
        exit_code=_exit_code(solver, result),
        evaluations=count(),
        wall_time=time.perf_counter() - t0,
    )
