"""The docs' outside sequencer, written on `relotamp.sequencing` alone, plans verified plans
and passes the sequencer conformance kit."""

from __future__ import annotations

import importlib.util
import re

from conftest import ROOT

from relotamp.plan.verifier import verify_plan
from relotamp.testing import check_sequencer, scenes

EXAMPLE = ROOT / "examples" / "toolkit_sequencer.py"


def _example():
    spec = importlib.util.spec_from_file_location("toolkit_sequencer", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.MostConstrainedFirst


def test_the_example_plans_a_verified_plan():
    from relotamp.testing.verify import plan_from_outcome

    task = scenes.blocked_push_room()
    ctx = scenes.context(task, keep_preset_optimizer=True)
    outcome = _example()().run(ctx)
    assert outcome.success, outcome.reason
    assert verify_plan(task, plan_from_outcome(ctx, outcome)).ok


def test_the_example_passes_the_conformance_kit():
    check_sequencer(_example())


def test_the_docs_show_the_example_as_it_is():
    docs = (ROOT / "docs" / "plugins.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", docs, flags=re.S)
    assert EXAMPLE.read_text(encoding="utf-8") in blocks
