"""Trajectory sampling (`sample_plan`) and the CSV export (`relotamp export --trajectory`)."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
import typer
from test_verifier import (
    HALF_PI,
    basic_task,
    correct_plan,
    eight_object_plan,
    end_of,
    make_plan,
    segment,
    transit,
)
from typer.testing import CliRunner

from relotamp.cli.plan_file_commands import export
from relotamp.geometry import wrap_angle
from relotamp.plan.io import save_plan
from relotamp.plan.trajectory import CSV_HEADER, sample_plan, trajectory_csv


def read_csv(text: str) -> tuple[list[str], dict[str, np.ndarray], list[str]]:
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    cols = {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header[:5])}
    return header, cols, [r[5] for r in body]


def test_spacing_monotone_s_and_endpoints():
    task, plan = eight_object_plan()
    smp = sample_plan(plan)
    ds = np.diff(smp.s)
    assert (ds >= 0).all()  # s never decreases
    assert ds.max() <= 0.01 + 1e-12
    chord = np.hypot(*np.diff(smp.pose[:, :2], axis=0).T)
    assert (chord <= ds + 1e-9).all()  # travel between rows is at most 1 cm
    assert smp.length == pytest.approx(plan.metrics.path_length)
    # every segment's first and last pose is a row
    for action in plan.actions:
        for seg in action.segments:
            for pose in (np.array(seg.start.as_tuple()), end_of(seg)):
                d = np.hypot(smp.x - pose[0], smp.y - pose[1])
                dth = np.abs(wrap_angle(smp.theta - pose[2]))
                assert ((d < 1e-9) & (dth < 1e-9)).any()
    assert np.all(np.abs(smp.theta) <= math.pi)


def test_first_row_is_the_start_and_last_row_the_end():
    task, plan = correct_plan()
    smp = sample_plan(plan)
    assert smp.pose[0] == pytest.approx(task.robot.start.as_tuple())
    assert smp.s[0] == 0.0 and smp.gear[0] == 1 and smp.pushing[0] == ""
    assert smp.pose[-1] == pytest.approx(end_of(plan.actions[-1].segments[-1]))
    assert smp.s[-1] == pytest.approx(1.75)


def test_pushing_column_and_joins():
    task, plan = correct_plan()
    smp = sample_plan(plan)
    transit_rows = smp.action == 0
    push_rows = smp.action == 1
    assert set(smp.pushing[transit_rows]) == {""} and set(smp.pushing[push_rows]) == {"A"}
    # the contact pose appears twice: end of the transit (not pushing), start of the push
    contact = np.flatnonzero(np.hypot(smp.x - 2.0, smp.y - 1.55) < 1e-9)
    assert list(smp.pushing[contact]) == ["", "A"] and smp.s[contact[0]] == smp.s[contact[1]]
    # a continuous transit -> transit join appears once
    t1 = segment((2.0, 0.8, HALF_PI), [(0.0, 1, 0.3)])
    t2 = segment(end_of(t1), [(0.0, 1, 0.45)])
    joined = sample_plan(make_plan(task, [transit(t1), transit(t2)]))
    assert np.sum(np.hypot(joined.x - 2.0, joined.y - 1.1) < 1e-9) == 1
    assert len(joined) == 76  # 0.75 m at 1 cm, plus the start row
    # unmerged samples keep each segment's start (for the verifier)
    raw = sample_plan(make_plan(task, [transit(t1), transit(t2)]), merge_joins=False)
    assert len(raw) == 77
    assert raw.pose[raw.action_slice(1)][0] == pytest.approx(end_of(t1))


def test_cusp_appears_once_per_gear():
    task = basic_task()
    seg = segment((2.0, 0.8, HALF_PI), [(0.0, 1, 0.2), (0.5, -1, 0.3)])
    smp = sample_plan(make_plan(task, [transit(seg)]))
    cusp = np.flatnonzero(np.hypot(smp.x - 2.0, smp.y - 1.0) < 1e-9)
    assert list(smp.gear[cusp]) == [1, -1]
    assert smp.gear[0] == 1 and smp.gear[-1] == -1
    # reversing on an arc: dtheta = curvature * gear * ds
    assert smp.theta[-1] == pytest.approx(HALF_PI - 0.5 * 0.3)


def test_arc_samples_lie_on_the_circle():
    task = basic_task()
    k = 1 / 1.09
    seg = segment((2.0, 0.8, HALF_PI), [(k, 1, 0.5)])
    smp = sample_plan(make_plan(task, [transit(seg)]), spacing=0.003)
    centre = np.array([2.0 - 1.09, 0.8])
    assert np.hypot(smp.x - centre[0], smp.y - centre[1]) == pytest.approx(np.full(len(smp), 1.09))
    assert np.diff(smp.s).max() <= 0.003 + 1e-12
    assert smp.theta == pytest.approx(HALF_PI + k * smp.s)


def test_empty_plan_is_the_start_pose():
    task = basic_task()
    smp = sample_plan(make_plan(task, []))
    assert len(smp) == 1 and smp.pose[0] == pytest.approx(task.robot.start.as_tuple())


def test_bad_spacing():
    _, plan = correct_plan()
    with pytest.raises(ValueError, match="spacing"):
        sample_plan(plan, spacing=0.0)


def test_csv_text():
    task, plan = correct_plan()
    text = trajectory_csv(plan)
    assert text.splitlines()[0] == "s,x,y,theta,gear,pushing,t,v,steering"
    header, cols, pushing = read_csv(text)
    assert tuple(header[:6]) == CSV_HEADER  # the timed columns come after the original six
    assert (cols["s"][0], cols["x"][0], cols["y"][0], cols["theta"][0]) == pytest.approx((0.0, 2.0, 0.8, HALF_PI))
    assert set(cols["gear"]) == {1.0}
    assert pushing[0] == "" and pushing[-1] == "A"
    assert np.diff(cols["s"]).max() <= 0.01 + 1e-9


def app() -> typer.Typer:
    a = typer.Typer(add_completion=False, pretty_exceptions_enable=False)
    a.command("export")(export)

    @a.command("noop")
    def _noop() -> None:  # a second command keeps `export` a subcommand
        pass

    return a


def test_export_command_writes_and_refuses_to_overwrite(tmp_path):
    _, plan = correct_plan()
    plan_path, csv_path = tmp_path / "plan.json", tmp_path / "out.csv"
    save_plan(plan, plan_path)
    runner = CliRunner()
    result = runner.invoke(app(), ["export", str(plan_path), "--trajectory", str(csv_path)])
    assert result.exit_code == 0, result.output
    assert csv_path.read_text() == trajectory_csv(plan)
    assert "wrote" in result.stdout

    csv_path.write_text("keep me")
    again = runner.invoke(app(), ["export", str(plan_path), "--trajectory", str(csv_path)])
    assert again.exit_code == 2 and "--force" in again.stderr
    assert csv_path.read_text() == "keep me"
    forced = runner.invoke(app(), ["export", str(plan_path), "--trajectory", str(csv_path), "--force"])
    assert forced.exit_code == 0 and csv_path.read_text().startswith("s,x,y,theta,gear,pushing,t,v,steering\n")

    nothing = runner.invoke(app(), ["export", str(plan_path)])
    assert nothing.exit_code == 2 and "--trajectory" in nothing.stderr
    missing = runner.invoke(app(), ["export", str(tmp_path / "none.json"), "-t", str(tmp_path / "x.csv")])
    assert missing.exit_code == 2 and "no such file" in missing.stderr


def test_export_reuses_sampling_of_long_plans():
    task, plan = eight_object_plan()
    header, cols, pushing = read_csv(trajectory_csv(plan))
    assert len(cols["s"]) == len(sample_plan(plan))
    assert set(pushing) == {""} | {f"b{i}" for i in range(8)}
    assert set(cols["gear"]) == {1.0, -1.0}
