"""One local solve of the prerelocation program with pydrake (imported here, lazily).

The cost is a Python function of z = o_pre that Drake calls with AutoDiffXd inputs: it
takes their values and derivatives, evaluates the fixed-word Dubins length and its analytic
gradient (`model.PrerelocationProgram.evaluate`) and returns an AutoDiffXd whose derivatives are that
gradient chained with the inputs' derivatives (no finite differences).  The constraints
are one Python function of the same kind (the word pair's arcs >= 0 and existence, the
pushes' room and clearance rows).  Cost and constraints share one evaluation per point.

What one solve costs (issue 12, docs/benchmarks.md "One local solve"): 3.5-4.7 ms CPU for
30-40 points.  Fixed per solve, ~0.3 ms: SNOPT's set-up inside Drake (~0.13 ms with a C++
cost, ~0.26 ms with Python ones), building the `MathematicalProgram` (~0.02 ms), silencing
stdout (~0.01 ms).  Reusing one program per constraint-row count, with the callbacks
reading a holder and the bounds set through the bindings, would save ~0.015 ms per solve
(0.4 %), so programs are built afresh: nothing of one solve can reach the next.  The rest
is per point: SNOPT and Drake's C++ side (a little over half) and the Python callbacks (the
compiled evaluation ~13 us, reading the AutoDiffXd input and building the output).
`_Callbacks` keeps the latter small; that, not the fixed part, is what got cheaper.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import struct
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

from relotamp_drake_prerelocation.model import Layout, PrerelocationProgram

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


class _Callbacks:
    """The cost f and the constraints g of one fixed-word program as Drake calls them, and
    the last point they evaluated (both share one evaluation per point).

    `in_solver`: the functions are called by a Drake solver only, which gives every
    evaluator `math::InitializeAutoDiff(x)` of its binding's variables (SNOPT, IPOPT and
    NLopt alike), i.e. derivatives that are the identity.  Then the first AutoDiffXd call of
    each function checks that they are, and its later calls skip reading them and the
    chain rule, a product with the identity (equal up to the sign of a zero).  Without
    `in_solver` every call chains."""

    __slots__ = ("program", "words", "branch", "layout", "key", "rows", "count", "in_solver", "identity")

    def __init__(self, program: PrerelocationProgram, words, branch, layout: Layout, in_solver: bool = False):
        self.program, self.words, self.branch, self.layout = program, words, branch, layout
        self.key, self.rows, self.count = None, None, 0
        self.in_solver = in_solver
        self.identity = [False, False]  # f's and g's derivatives checked to be the identity

    def point(self, z) -> tuple:
        """(cost, grad, g, J) at z, a float array or an AutoDiffXd array (its values)."""
        if z.dtype == object and z.ndim == 1 and len(z) == 3:
            # three scalar reads are cheaper than ExtractValue; the key is the bytes of
            # the float array, as below (so exactly the same points count as distinct)
            values = (z[0].value(), z[1].value(), z[2].value())
            key = _PACK3(*values)
            if self.key == key:
                return self.rows
            v = np.array(values)
        else:
            v = np.asarray(ExtractValue(z) if z.dtype == object else z, dtype=float).reshape(-1)
            key = v.tobytes()
            if self.key == key:
                return self.rows
        # the kernel's outputs without building a `model.Evaluation` (~8 us per point)
        cost, grad, _, _, _, _, g, J, _ = self.program.kernel_evaluate(v, self.words, self.branch, self.layout)
        self.key, self.rows = key, (float(cost), grad, g, J)
        self.count += 1
        return self.rows

    def seed(self, z, which: int):
        """The derivatives of z (ExtractGradient), or None where they are the identity."""
        if self.identity[which]:
            return None
        G = ExtractGradient(z)
        if G.shape == (3, 3) and (G == _EYE3).all():
            self.identity[which] = self.in_solver
            return None
        return G

    def f(self, z):
        cost, grad, _, _ = self.point(z)
        if z.dtype == object:
            G = self.seed(z, 0)
            return AutoDiffXd(cost, grad if G is None else grad @ G)
        return cost

    def g(self, z):
        _, _, g, J = self.point(z)
        if z.dtype == object:
            G = self.seed(z, 1)
            return InitializeAutoDiff(g.reshape(-1, 1), J if G is None else J @ G).reshape(-1)
        return g


_PACK3 = struct.Struct("=3d").pack
_EYE3 = np.eye(3)


def drake_functions(program: PrerelocationProgram, words: tuple[int, int], branch, layout: Layout, in_solver=False):
    """The cost f(z) and the constraints g(z) exactly as given to Drake, for one word pair,
    branch and layout: called with AutoDiffXd arrays they return AutoDiffXd values whose
    derivatives are the analytic gradients chained with the inputs' derivatives (with
    `in_solver`, as a Drake solver calls them: see `_Callbacks`); with floats, floats.  Both
    share one evaluation per point; the third function counts the points."""
    held = _Callbacks(program, words, branch, layout, in_solver)
    return held.f, held.g, lambda: held.count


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
    f, g, count = drake_functions(program, words, branch, layout, in_solver=True)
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
