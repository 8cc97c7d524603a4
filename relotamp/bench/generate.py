"""`relotamp scenarios generate`: a generated scenario as task files, a manifest, optional checks.

The files are what `scenarios export` writes (`Scenario.document`), named NAME_000.yaml …
in instance order, so the folder is itself a scenario (instance i is file i; the folder
scenario skips ``manifest.json``).  The manifest says how the files were made (seed,
parameters, generator style) and, per file, its layout, perturbation and validity; with a
check it also says which methods were tried, whether one found a verified plan, and the CPU
time — an instance no method solved is *flagged* rather than dropped.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from relotamp.bench import layouts
from relotamp.bench.layouts import LayoutParams
from relotamp.bench.scenarios import MANIFEST, Scenario
from relotamp.errors import InputError

MANIFEST_FORMAT = "relotamp-generated-scenario/1"
#: the generator's style, recorded in every manifest (changing one changes the rooms)
STYLE_KEYS = (
    "WIDTH",
    "HEIGHT",
    "OBJECT_REGION",
    "ROW_SPACING",
    "ROW_Y",
    "OBJECT_SPACING",
    "GOAL_SPACING",
    "WALL_BAND",
    "INNER_RING",
    "INNER_FRACTION",
    "RING_JITTER",
    "HEADINGS",
    "ROBOT_CLEARANCE",
    "ROBOT_WALL_MARGIN",
)
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


@dataclass(frozen=True)
class Check:
    """Plan every instance with `methods` in turn (stopping at the first verified plan)."""

    methods: tuple[str, ...]
    budget: float
    seed: int = 0


def default_name(params: LayoutParams) -> str:
    return f"layouts-m{params.objects}-s{params.seed}"


def generated_scenario(params: LayoutParams, name: str) -> Scenario:
    """The unregistered scenario `name` drawn with `params` (a registered family is one of these)."""
    if not _NAME.fullmatch(name):
        raise InputError(f"--name {name!r}: use letters, digits, '.', '_' and '-' (it names the files)")
    description = f"generated: {params.layouts} layouts x {params.perturbations} perturbations, seed {params.seed}"
    return Scenario(name, description, params.objects, params.n_instances, "layouts", layouts=params)


def instance_files(scenario: Scenario, directory: Path) -> dict[int, Path]:
    """Instance index -> its file, zero-padded so that sorted order is instance order."""
    width = max(3, len(str(scenario.n_instances - 1)))
    return {i: directory / f"{scenario.name}_{i:0{width}d}.yaml" for i in range(scenario.n_instances)}


def manifest(scenario: Scenario, files: dict[int, Path], valid: dict[int, bool], check: Check | None) -> dict[str, Any]:
    """The manifest before any check result: every instance unchecked (`solved` null)."""
    from relotamp import __version__

    params = scenario.layouts
    assert params is not None
    instances = []
    for i, path in files.items():
        layout, perturbation = params.split(i)
        instances.append(
            {
                "index": i,
                "file": path.name,
                "layout": layout,
                "perturbation": perturbation,
                "valid": valid[i],
                "solved": None,
                "methods": [],
            }
        )
    return {
        "format": MANIFEST_FORMAT,
        "name": scenario.name,
        "relotamp": __version__,
        "seed": params.seed,
        "parameters": {"objects": params.objects, "layouts": params.layouts, "perturbations": params.perturbations},
        "style": {k.lower(): getattr(layouts, k) for k in STYLE_KEYS},
        "checked": check is not None,
        "check": None
        if check is None
        else {"methods": list(check.methods), "budget": check.budget, "seed": check.seed},
        "instances": instances,
    }


def check_instance(job: tuple[int, str, tuple[str, ...], float, int]) -> dict[str, Any]:
    """Plan one written instance with each method until one is verified (a module-level
    function, so `run_pool` can send it to worker processes)."""
    from relotamp.bench.planning import run_one

    index, source, methods, budget, seed = job
    tried = []
    for method in methods:
        record = run_one(source, method, budget, seed)
        tried.append(
            {
                "method": method,
                "method_id": record.get("method_id"),
                "status": record["status"],
                "cpu_time": _rounded(record.get("cpu_time")),
                "planning_time": _rounded(record.get("planning_time")),
                **({"message": record["message"]} if record["status"] != "success" and record.get("message") else {}),
            }
        )
        if record["status"] == "success":
            break
    solved = tried[-1]["status"] == "success"
    return {
        "index": index,
        "solved": solved,
        "solved_by": tried[-1]["method"] if solved else None,
        "cpu_time": tried[-1]["cpu_time"] if solved else None,
        "methods": tried,
    }


def _rounded(value: Any) -> float | None:
    return round(float(value), 3) if isinstance(value, int | float) else None


def record_result(doc: dict[str, Any], result: dict[str, Any]) -> None:
    """Put one check result into the manifest's instance entry."""
    entry = doc["instances"][result["index"]]
    entry.update({k: v for k, v in result.items() if k != "index"})


def write_manifest(path: Path, doc: dict[str, Any]) -> None:
    """Replace the manifest atomically (it is rewritten after every check result)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def manifest_path(directory: Path) -> Path:
    return directory / MANIFEST
