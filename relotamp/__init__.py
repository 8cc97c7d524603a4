"""relotamp: rearrangement planning by a car-like pushing robot (ReloPush-BOSS).

The Python API (docs/python-api.md) is at the top, imported on first use so that
`import relotamp` and the command line stay fast:

    import relotamp
    task = relotamp.load_task("examples/tasks/three_blocks.yaml")
    result = relotamp.solve(task, budget=5)
    result.verify()
    result.draw("three_blocks.png")
"""

from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__ = version("relotamp")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

#: name -> the module that defines it
_API = {
    "load_task": "relotamp.api",
    "load_plan": "relotamp.api",
    "solve": "relotamp.api",
    "verify": "relotamp.api",
    "Task": "relotamp.api",
    "PlanResult": "relotamp.api",
    "MeshcatPage": "relotamp.api",
    "RelotampError": "relotamp.errors",
    "InputError": "relotamp.errors",
    "TaskFileError": "relotamp.errors",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        import importlib

        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'relotamp' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
