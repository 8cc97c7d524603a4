"""One local solve (`program.solve_fixed_words`) gives what the implementation before
issue 12 gave, on recorded real problems: same status, solver code, point count and optimum.

The cheaper callbacks (scalar value reads, the kernel's outputs without an `Evaluation`, the
identity derivatives of Drake's solvers taken as such after one check) must not change a
single iterate.  `_reference_solve` is that earlier implementation, verbatim apart from
names; `tests/data/drake_solves.json` holds 16 calls recorded from
`relotamp plan scenario:boss-m8-v1#0 --method relopush-boss` (every SNOPT status the
optimiser meets, words with and without existence rows, 1-5 obstacles).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import DATA
from relotamp_drake_prerelocation import program as P
from relotamp_drake_prerelocation.model import Body, Layout, PrerelocationProgram
from relotamp_dubins.primitive import DubinsPrimitive

RECORDED = DATA / "drake_solves.json"


def _reference_solve(program, words, branch, layout, z0, box, solver, options):
    """solve_fixed_words and drake_functions as of a9a0866 (before issue 12)."""
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
    from pydrake.solvers import MathematicalProgram

    last: list = [None, None, 0]

    def evaluate(v):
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

    prog = MathematicalProgram()
    z = prog.NewContinuousVariables(3, "o_pre")
    prog.AddCost(f, z)
    prog.AddBoundingBoxConstraint(box[0], box[1], z)
    lo, hi = program.bounds(words, layout)
    prog.AddConstraint(g, lo, hi, z)
    start = np.clip(np.asarray(z0, dtype=float), box[0], box[1])
    with P._quiet_stdout(solver == "snopt"), P._quiet_drake_log(solver == "ipopt"):
        result = P.solver_instance(solver).Solve(prog, start, options)
    zs = np.asarray(result.GetSolution(z), dtype=float)
    if not np.isfinite(zs).all():
        zs = start
    return zs, result.get_solution_result().name, P._exit_code(solver, result), last[2]


def _array(values):
    return np.array([np.inf if v is None else v for v in values], dtype=float)


def _recorded() -> list[tuple]:
    """(program, words, branch, layout, z0, box) of every recorded call."""
    out = []
    for p in json.loads(RECORDED.read_text())["problems"]:

        def body(b):
            return Body(np.array(b["points"]), np.array(b["discs"]), np.array(b["radii"]))

        prog = PrerelocationProgram(
            DubinsPrimitive(),
            p["radius"],
            np.array(p["p_s"]),
            np.array(p["p_g"]),
            np.array(p["X_OR_k"]),
            np.array(p["X_OR_b"]),
            tuple(p["room"]),
            body(p["body1"]),
            body(p["body2"]),
            np.array(p["obstacles"], dtype=float).reshape(-1, 2),
            np.array(p["obstacle_radii"], dtype=float),
            min_push=p["min_push"],
            constrained=p["constrained"],
        )
        lo, hi = _array(p["box"][0]), _array(p["box"][1])
        lo[2], hi[2] = -np.inf, np.inf
        layout = Layout(tuple(p["layout"][0]), tuple(p["layout"][1]))
        out.append((prog, tuple(p["words"]), tuple(p["branch"]), layout, np.array(p["z0"]), (lo, hi)))
    return out


def _same(problem, solver, options):
    new = P.solve_fixed_words(*problem, solver, options)
    z, status, code, count = _reference_solve(*problem, solver, options)
    assert (new.status, new.exit_code, new.evaluations) == (status, code, count)
    assert new.success == (status == "kSolutionFound")
    assert new.z == pytest.approx(z, abs=1e-9, rel=0)
    return status


def test_snopt_solves_match_the_reference_on_recorded_problems():
    problems = _recorded()
    options = P.solver_options("snopt", 20, None)
    statuses = {_same(p, "snopt", options) for p in problems}
    assert len(statuses) >= 2  # the set is not all one kind of ending
    # again in another order, and each problem twice running: nothing carries over
    for p in problems[::-3]:
        _same(p, "snopt", options)
        _same(p, "snopt", options)


def test_unconstrained_program_and_other_solvers_match_the_reference():
    problems = _recorded()
    prog, *rest = problems[5]
    _same((prog.unconstrained(), *rest), "snopt", P.solver_options("snopt", 20, None))
    for solver in ("ipopt", "nlopt"):
        options = P.solver_options(solver, 20, None)
        for p in problems[:2]:
            _same(p, solver, options)


@pytest.mark.parametrize("in_solver", [False, True])
def test_drake_functions_chain_the_inputs_derivatives(in_solver):
    """Any seed is chained; `in_solver` takes the identity as such only once it checked it."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    prog, words, branch, layout, z0, _ = _recorded()[2]
    e = prog.evaluate(z0, words, branch, layout)
    f, g, count = P.drake_functions(prog, words, branch, layout, in_solver=in_solver)
    rng = np.random.default_rng(3)
    seeds = [rng.normal(size=(3, 2)), np.eye(3), rng.normal(size=(3, 4))]
    if in_solver:  # a solver's seeds are the identity throughout once they were
        seeds[2] = np.eye(3)
    for seed in seeds:
        zad = InitializeAutoDiff(z0.reshape(-1, 1), seed).reshape(-1)
        fad, gad = f(zad), g(zad)
        assert fad.value() == e.cost and np.array(fad.derivatives()) == pytest.approx(e.grad @ seed, abs=1e-12)
        assert ExtractValue(gad).reshape(-1) == pytest.approx(e.g, abs=0)
        assert ExtractGradient(gad) == pytest.approx(e.J @ seed, abs=1e-12)
    assert count() == 1  # one point, one evaluation
    assert f(z0) == e.cost and g(z0) == pytest.approx(e.g, abs=0)
    assert f(z0 + 1e-3) != e.cost and count() == 2
