"""The published ReloPush and ReloPush-BOSS instances convert and validate."""

from __future__ import annotations

import pytest
from cli_helpers import run_cli

from relotamp.errors import TaskFileError
from relotamp.task.loader import load_task

GOOD = ["data_3o_2.txt", "data_4o.txt", "data_5o.txt", "data_6o2.txt", "data_8o.txt"]


def _files(ref):
    return [ref / "relopush_testdata" / n for n in GOOD] + [ref / "boss_instances" / "ReloPush-BOSS_8_objects.txt"]


def test_every_published_instance_loads_directly(shared_reference):
    for path in _files(shared_reference):
        for i in range(100):
            task = load_task(f"{path}#{i}")
            assert len(task.objects) == len(task.goals) >= 3


def test_import_all_then_validate_all(shared_reference, tmp_path):
    for path in _files(shared_reference):
        out = tmp_path / path.stem
        result = run_cli("import-relopush", path, "--all", "-o", out)
        assert result.exit_code == 0, result.output
        files = sorted(out.glob("*.yaml"))
        assert len(files) == 100
        result = run_cli("validate", "--quiet", *files)
        assert result.exit_code == 0, result.output
        assert "100 valid, 0 invalid" in result.output


def test_converted_file_equals_direct_load(shared_reference, tmp_path):
    path = shared_reference / "boss_instances" / "ReloPush-BOSS_8_objects.txt"
    assert run_cli("import-relopush", path, "--index", "7", "-o", tmp_path).exit_code == 0
    converted = load_task(tmp_path / f"{path.stem}_007.yaml")
    direct = load_task(f"{path}#7")
    assert converted.model_dump() == direct.model_dump()


def test_data_2o1r_is_rejected_for_its_corner_goal(shared_reference):
    path = shared_reference / "relopush_testdata" / "data_2o1r.txt"
    with pytest.raises(TaskFileError) as info:
        load_task(f"{path}#0")
    assert "goal 'd1'" in str(info.value) and "outside the 4.0 x 5.2 m workspace" in str(info.value)


def test_import_refuses_to_overwrite(shared_reference, tmp_path):
    path = shared_reference / "relopush_testdata" / "data_4o.txt"
    assert run_cli("import-relopush", path, "--index", "0", "-o", tmp_path).exit_code == 0
    target = tmp_path / "data_4o_000.yaml"
    target.write_text("# my edits\n")
    result = run_cli("import-relopush", path, "--index", "0", "-o", tmp_path)
    assert result.exit_code == 2 and "--force" in result.output
    assert target.read_text() == "# my edits\n"
    assert run_cli("import-relopush", path, "--index", "0", "-o", tmp_path, "--force").exit_code == 0


def test_index_out_of_range_and_bad_selector(shared_reference):
    path = shared_reference / "relopush_testdata" / "data_4o.txt"
    result = run_cli("validate", f"{path}#100")
    assert result.exit_code == 2 and "entry 100 does not exist" in result.output
    result = run_cli("validate", f"{path}#x")
    assert result.exit_code == 2 and "0-based entry index" in result.output
    result = run_cli("validate", path)
    assert result.exit_code == 2 and "select one with" in result.output
