"""Turning a run's measurements into the `SimulationReport` of the Simulator interface."""

from __future__ import annotations

from dataclasses import asdict

from relotamp.interfaces.simulator import SimulationReport
from relotamp.physics.plant import PhysicsParams
from relotamp_drake_sim.run import RunParams, RunResult


def summary(result: RunResult, params: RunParams) -> str:
    """One line: how many objects ended within tolerance, and what went wrong."""
    n = len(result.within_tolerance)
    ok = sum(result.within_tolerance.values())
    parts = [f"{ok}/{n} objects within {params.position_tol:g} m / {params.heading_tol:g} rad"]
    if result.slips:
        parts.append(f"{len(result.slips)} slip(s): " + ", ".join(sorted({s.object for s in result.slips})))
    if result.contacts:
        parts.append(f"{len(result.contacts)} unforeseen contact(s)")
    if result.tipped:
        parts.append("tipped over: " + ", ".join(result.tipped))
    if not result.finished:
        parts.append(f"the car did not finish the plan in {result.sim_time:.0f} s")
    return "; ".join(parts)


def make_report(result: RunResult, params: RunParams, physics: PhysicsParams, controller: str) -> SimulationReport:
    """The report: per-object errors and verdicts, slips, contacts, tracking and speed."""
    return SimulationReport(
        success=all(result.within_tolerance.values()),
        final_poses=dict(result.final_poses),
        position_errors=dict(result.position_errors),
        heading_errors=dict(result.heading_errors),
        message=summary(result, params),
        extra={
            "simulator": "drake-sim",
            "controller": controller,
            "time_step": physics.time_step,
            "contact_model": physics.contact_model,
            "contact_approximation": physics.contact_approximation,
            "floor_friction": physics.floor_friction,
            "control_period": params.control_period,
            "lock_far": params.lock_far,
            "steps": result.n_steps,
            "car_final_pose": list(result.car_final_pose),
            "pushes": [asdict(p) for p in result.pushes],
        },
        within_tolerance=dict(result.within_tolerance),
        position_tol=params.position_tol,
        heading_tol=params.heading_tol,
        max_slip=dict(result.max_slip),
        slips=tuple(result.slips),
        contacts=tuple(result.contacts),
        tipped=tuple(result.tipped),
        max_cross_track_error=result.max_cross_track,
        tracking_finished=result.finished,
        sim_time=result.sim_time,
        plan_duration=result.plan_duration,
        wall_time=result.wall_time,
        cpu_time=result.cpu_time,
    )
