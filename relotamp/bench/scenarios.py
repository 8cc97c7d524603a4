"""Named, versioned benchmark scenarios, and any folder or multi-task file as a scenario.

A scenario is a reproducible list of task instances.  Registered names (`list_scenarios`):

* ``boss-mM-v1`` (M = 9 … 13): a nominal room in ``scenario_data/boss-mM-v1.yaml``, and
  instance i is that room with every object and goal perturbed by
  :func:`perturbation` — uniform ±0.05 m in x and y and ±0.1 rad in θ — drawn from
  ``numpy.random.default_rng([scenario_seed(name), i])``.  An instance that breaks the task
  checks (overlap, outside the room) is re-drawn from ``default_rng([seed, i, k])``,
  k = 1, 2, … until it passes.
* ``boss-m8-v1``: the paper's 100 instances, line i of the bundled
  ``reference/boss_instances/ReloPush-BOSS_8_objects.txt`` (not re-generated).
* ``relopush-2o`` … ``relopush-8o``: the ReloPush benchmark files (bundled copies).
* ``layouts-mM`` (M = 10, 12, 13): rooms nobody designed, drawn by `relotamp.bench.layouts`
  from the seed ``scenario_seed(name)``: 20 base layouts x 5 perturbations, instance i is
  layout i // 5, perturbation i % 5.  Generated when an instance is asked for, never planned.

Anything else given to :func:`resolve_scenario` is a path: a ReloPush-format file (entry i is
line i), a folder of task files (instance i is the i-th file in sorted order, ``manifest.json``
excepted) or one task file.
Resolving is cheap (no planning, no pydrake); instances are built on demand by `task(i)`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any, Literal

import numpy as np

from relotamp.bench.layouts import LayoutParams
from relotamp.errors import InputError, TaskFileError
from relotamp.task.model import Task

DATA_DIR = Path(__file__).resolve().parent / "scenario_data"
REFERENCE_DIR = DATA_DIR / "reference"
#: source prefix understood by the `scenario` task loader: ``scenario:NAME#i``
SCHEME = "scenario"
#: half-widths of the uniform perturbation of every object and goal: x, y (m), θ (rad)
PERTURBATION = np.array([0.05, 0.05, 0.1])
#: re-draws allowed before an instance is declared impossible (never reached by the rooms)
MAX_REDRAWS = 1000
TASK_SUFFIXES = (".yaml", ".yml", ".json")
#: what `relotamp scenarios generate` writes beside the task files; a folder scenario skips it
MANIFEST = "manifest.json"

Kind = Literal["perturbed", "layouts", "lines", "folder", "file"]


def scenario_seed(name: str) -> int:
    """The fixed seed of a generated scenario: the first 4 bytes of sha256(name), big-endian.

    Stable across processes and Python versions (unlike `hash()`).
    """
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:4], "big")


@dataclass(frozen=True)
class Scenario:
    """A reproducible list of task instances; `task(i)` rebuilds instance i from (scenario, i)."""

    name: str
    description: str
    n_objects: int
    n_instances: int
    kind: Kind = field(default="file", repr=False)
    path: Path = field(default=Path(), repr=False)
    registered: bool = field(default=False, repr=False)
    nominal_path: Path | None = field(default=None, repr=False)
    layouts: LayoutParams | None = field(default=None, repr=False)
    #: a generated family in a room with fixed obstacles: its `relotamp.bench.fixed_rooms`
    #: template (None: the layouts' empty 4.0 x 5.2 m room)
    template: str | None = field(default=None, repr=False)

    def _check_index(self, index: int) -> None:
        if isinstance(index, bool) or not isinstance(index, int | np.integer) or not 0 <= index < self.n_instances:
            raise InputError(
                f"{self.name}: instance {index} does not exist; it has {self.n_instances} (0 to {self.n_instances - 1})"
            )

    def task(self, index: int) -> Task:
        """Instance `index` as a checked `Task` (raises `TaskFileError` if the data is invalid)."""
        self._check_index(index)
        index = int(index)
        if self.kind == "perturbed":
            return perturbed_task(self.name, nominal_task(self.path), index)
        if self.kind == "layouts" and self.template is not None:
            from relotamp.bench.fixed_rooms import generated_room_task

            return generated_room_task(self.name, self.template, self._layouts, index)
        if self.kind == "layouts":
            from relotamp.bench.layouts import generated_task

            return generated_task(self.name, self._layouts, index)
        from relotamp.task.loader import load_task

        if self.kind == "lines":
            task = load_task(f"{self.path}#{index}")
        elif self.kind == "folder":
            task = load_task(_folder_files(self.path)[index])
        else:
            task = load_task(self.path)
        return task.model_copy(update={"name": f"{self.name}#{index}"}) if self.registered else task

    @property
    def _layouts(self) -> LayoutParams:
        assert self.layouts is not None, "a 'layouts' scenario carries its LayoutParams"
        return self.layouts

    def layout_of(self, index: int) -> tuple[int, int] | None:
        """(layout, perturbation) of instance `index` of a generated family, else None."""
        self._check_index(index)
        return self._layouts.split(index) if self.kind == "layouts" else None

    def nominal(self, layout: int = 0) -> Task:
        """The unperturbed room (what `relotamp scenarios draw` shows; base layout `layout` of a
        generated family); instance 0 when there is none."""
        if self.kind == "layouts":
            from relotamp.bench.layouts import base_layout

            params = self._layouts
            if not 0 <= layout < params.layouts:
                raise InputError(f"{self.name}: layout {layout} does not exist; it has {params.layouts}")
            if self.template is not None:
                from relotamp.bench.fixed_rooms import base_room

                base = base_room(self.template, params.seed, params.objects, layout)
                return base.model_copy(update={"name": f"{self.name} layout {layout}"})
            return base_layout(params.seed, params.objects, layout).model_copy(
                update={"name": f"{self.name} layout {layout}"}
            )
        return nominal_task(self.nominal_path) if self.nominal_path is not None else self.task(0)

    def document(self, index: int) -> dict[str, Any]:
        """Instance `index` as a task-file document (what `export` writes)."""
        task = self.task(index)
        doc = {"version": task.version, **task.model_dump(mode="json", exclude_defaults=True)}
        poses = [(item, "pose") for item in doc["objects"] + doc["goals"]]
        if "start" in doc.get("robot", {}):
            poses.append((doc["robot"], "start"))
        for item, key in poses:  # the short [x, y, theta] form
            item[key] = [item[key].get(k, 0.0) for k in ("x", "y", "theta")]
        return doc

    def source(self, index: int) -> str:
        """A string `relotamp plan` accepts for this instance."""
        self._check_index(index)
        if self.registered:
            return f"{SCHEME}:{self.name}#{int(index)}"
        if self.kind == "lines":
            return f"{self.path}#{int(index)}"
        if self.kind == "folder":
            return str(_folder_files(self.path)[index])
        if self.kind == "layouts":
            raise InputError(f"{self.name}: an unregistered generated scenario; write it with `scenarios generate`")
        return str(self.path)


# --- the registry -------------------------------------------------------------------------


@dataclass(frozen=True)
class _Entry:
    name: str
    description: str
    kind: Kind
    file: str  # relative to DATA_DIR ("" for generated families)
    nominal: str | None = None  # nominal room, relative to DATA_DIR
    objects: int = 0  # m of a generated family
    template: str | None = None  # the fixed-obstacle room of a generated family


#: base layouts and perturbations of each registered generated family
LAYOUTS, PERTURBATIONS = 20, 5
_BOSS_ROOM = "4.0 x 5.2 m, 0.15 m blocks, robot at (0.5, 0.4, 0)"
_REGISTRY: tuple[_Entry, ...] = (
    _Entry(
        "boss-m8-v1",
        f"the ReloPush-BOSS paper's m = 8 room ({_BOSS_ROOM}); its published 100 instances",
        "lines",
        "reference/boss_instances/ReloPush-BOSS_8_objects.txt",
        "boss-m8-v1.yaml",
    ),
    *(
        _Entry(
            f"boss-m{m}-v1",
            f"dense nonmonotone m = {m} room ({_BOSS_ROOM}); seeded ±0.05 m / ±0.1 rad perturbations",
            "perturbed",
            f"boss-m{m}-v1.yaml",
            f"boss-m{m}-v1.yaml",
        )
        for m in range(9, 14)
    ),
    _Entry(
        "relopush-2o",
        "ReloPush benchmark, 2 objects (data_2o1r; every instance is invalid: goal d1 on the corner)",
        "lines",
        "reference/relopush_testdata/data_2o1r.txt",
    ),
    _Entry(
        "relopush-3o", "ReloPush benchmark, 3 objects (data_3o_2)", "lines", "reference/relopush_testdata/data_3o_2.txt"
    ),
    _Entry(
        "relopush-4o", "ReloPush benchmark, 4 objects (data_4o)", "lines", "reference/relopush_testdata/data_4o.txt"
    ),
    _Entry(
        "relopush-5o", "ReloPush benchmark, 5 objects (data_5o)", "lines", "reference/relopush_testdata/data_5o.txt"
    ),
    _Entry(
        "relopush-6o", "ReloPush benchmark, 6 objects (data_6o2)", "lines", "reference/relopush_testdata/data_6o2.txt"
    ),
    _Entry(
        "relopush-8o", "ReloPush benchmark, 8 objects (data_8o)", "lines", "reference/relopush_testdata/data_8o.txt"
    ),
    *(
        _Entry(
            f"layouts-m{m}",
            f"generated rooms, m = {m} ({LAYOUTS} layouts x {PERTURBATIONS} perturbations, "
            "goals along the walls and an inner ring, robot start anywhere free)",
            "layouts",
            "",
            objects=m,
        )
        for m in (10, 12, 13)
    ),
    _Entry(
        "aisle-m8-v1",
        f"generated rooms with fixed obstacles, m = 8: a 5.2 x 6.0 m room with a 1.4 m aisle between two "
        f"0.4 x 1.6 m shelves ({LAYOUTS} layouts x {PERTURBATIONS} perturbations, goals along the walls)",
        "layouts",
        "",
        objects=8,
        template="aisle",
    ),
    _Entry(
        "pillar-l-m8-v1",
        f"generated rooms with fixed obstacles, m = 8: an L-shaped room (5.0 x 5.4 m, the 1.8 x 2.4 m "
        f"north-east corner walled off) with a 0.4 m pillar ({LAYOUTS} layouts x {PERTURBATIONS} perturbations)",
        "layouts",
        "",
        objects=8,
        template="pillar-l",
    ),
)
#: instances of a generated scenario
N_GENERATED = 100


def scenario_names() -> list[str]:
    return [e.name for e in _REGISTRY]


@cache
def _registered(name: str) -> Scenario:
    entry = next(e for e in _REGISTRY if e.name == name)
    if entry.kind == "layouts":
        params = LayoutParams(entry.objects, LAYOUTS, PERTURBATIONS, scenario_seed(name))
        return Scenario(
            name,
            entry.description,
            params.objects,
            params.n_instances,
            "layouts",
            registered=True,
            layouts=params,
            template=entry.template,
        )
    path = DATA_DIR / entry.file
    if entry.kind == "perturbed":
        n_objects, n_instances = len(nominal_task(path).objects), N_GENERATED
    else:
        n_objects, n_instances = _lines_shape(path)
    nominal = DATA_DIR / entry.nominal if entry.nominal else None
    return Scenario(entry.name, entry.description, n_objects, n_instances, entry.kind, path, True, nominal)


def list_scenarios() -> list[Scenario]:
    """The registered (named, versioned) scenarios, in registry order."""
    return [_registered(n) for n in scenario_names()]


def resolve_scenario(spec: str) -> Scenario:
    """A registered name, a ReloPush-format file, a folder of task files, or one task file."""
    spec = str(spec)
    if spec.startswith(f"{SCHEME}:"):
        spec = spec[len(SCHEME) + 1 :]
    if spec in scenario_names():
        return _registered(spec)
    path = Path(spec)
    if path.is_dir():
        files = _folder_files(path)
        if not files:
            raise InputError(f"{spec}: folder holds no task files ({', '.join(TASK_SUFFIXES)})")
        first = _load_quiet(files[0])
        return Scenario(
            spec, f"folder of {len(files)} task files", len(first.objects) if first else 0, len(files), "folder", path
        )
    if path.is_file():
        if path.suffix.lower() in TASK_SUFFIXES:
            first = _load_quiet(path)
            return Scenario(spec, "one task file", len(first.objects) if first else 0, 1, "file", path)
        n_objects, n_instances = _lines_shape(path)
        return Scenario(spec, f"multi-task file ({n_instances} entries)", n_objects, n_instances, "lines", path)
    raise InputError(
        f"unknown scenario {spec!r}: not a registered name ({', '.join(scenario_names())}) "
        "and no such file or folder (give a folder of task files, a ReloPush .txt file or a task file)"
    )


def _load_quiet(path: Path) -> Task | None:
    """The task in `path`, or None when it is invalid (a scenario may hold invalid tasks)."""
    from relotamp.task.loader import load_task

    try:
        return load_task(path)
    except TaskFileError:
        return None


# --- folders and multi-task files ---------------------------------------------------------


def _folder_files(path: Path) -> list[Path]:
    return sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in TASK_SUFFIXES and p.name != MANIFEST)


def _lines_shape(path: Path) -> tuple[int, int]:
    """(objects in entry 0, number of entries) of a multi-task file, through its task loader."""
    from relotamp.task.loader import find_task_loader

    loader = find_task_loader(path)
    count = loader.count(path)
    n_objects = len(loader.load(path, 0)[0].get("objects", ())) if count else 0
    return n_objects, count


def sources_for(spec: str, instances: range) -> list[str]:
    """`relotamp plan` sources of the instances of `spec` that exist (out-of-range ones dropped)."""
    scenario = resolve_scenario(spec)
    return [scenario.source(i) for i in instances if 0 <= i < scenario.n_instances]


# --- generated instances ------------------------------------------------------------------


@cache
def nominal_task(path: Path) -> Task:
    """The nominal room of a generated scenario (a checked task file)."""
    from relotamp.task.loader import load_task

    return load_task(path)


def perturbation(seed: int, index: int, attempt: int, n_objects: int) -> np.ndarray:
    """(2 m, 3) offsets (dx, dy, dθ): rows 0..m-1 the objects, rows m..2m-1 the goals, in task order.

    Attempt 0 draws from ``default_rng([seed, index])``, re-draw k from ``default_rng([seed, index, k])``.
    """
    return _offsets([seed, index], attempt, n_objects)


def _offsets(key: list[int], attempt: int, n_objects: int) -> np.ndarray:
    rng = np.random.default_rng(key if attempt == 0 else [*key, attempt])
    return rng.uniform(-1.0, 1.0, size=(2 * n_objects, 3)) * PERTURBATION


def perturbed_task(name: str, nominal: Task, index: int) -> Task:
    """Instance `index` of the generated scenario `name` around `nominal`."""
    return perturb_task(nominal, [scenario_seed(name), index], f"{name}#{index}")


def perturb_task(nominal: Task, key: list[int], name: str) -> Task:
    """`nominal` with every object and goal perturbed from ``default_rng(key)``, re-drawn from
    ``default_rng([*key, k])``, k = 1, 2, … until the task checks pass; named `name`."""
    from relotamp.task.checks import task_issues

    m = len(nominal.objects)
    base = nominal.model_dump(mode="python")
    base["name"] = name
    for attempt in range(MAX_REDRAWS):
        offsets = _offsets(key, attempt, m)
        doc = {**base, "objects": [dict(o) for o in base["objects"]], "goals": [dict(g) for g in base["goals"]]}
        for row, item in zip(offsets, doc["objects"] + doc["goals"], strict=True):
            p = item["pose"]
            item["pose"] = {
                "x": float(p["x"] + row[0]),
                "y": float(p["y"] + row[1]),
                "theta": float(p["theta"] + row[2]),
            }
        task = Task.model_validate(doc)
        if not task_issues(task):
            return task
    raise InputError(f"{name}: no valid perturbation in {MAX_REDRAWS} draws; the nominal room is too tight")
