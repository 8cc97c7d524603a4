"""The plugin boundary: the core imports no plugin, plugins import only the documented public
modules of the core, and the interfaces stand on their own."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: plugins, and the outside code the docs show (the example plugin, the toolkit sequencer)
PLUGIN_DIRS = [ROOT / "plugins", ROOT / "examples"]
#: core modules a plugin must not import: the planner's internals and the command line
PRIVATE_TO_THE_CORE = ("relotamp.planner", "relotamp.cli")


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import in a file, TYPE_CHECKING blocks included."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
    return out


def python_files(*dirs: Path) -> list[Path]:
    return sorted(p for d in dirs for p in d.rglob("*.py") if ".venv" not in p.parts)


def violations(files: list[Path], forbidden) -> list[str]:
    return [
        f"{path.relative_to(ROOT)}:{line}: imports {module}"
        for path in files
        for line, module in imported_modules(path)
        if forbidden(module)
    ]


def test_the_core_imports_no_plugin():
    found = violations(python_files(ROOT / "relotamp"), lambda m: m.split(".")[0].startswith("relotamp_"))
    assert not found, "\n".join(found)


def test_plugins_import_only_public_core_modules():
    def private(module: str) -> bool:
        parts = module.split(".")
        if parts[0] != "relotamp":
            return False
        if any(module == p or module.startswith(p + ".") for p in PRIVATE_TO_THE_CORE):
            return True
        return any(part.startswith("_") for part in parts[1:])

    found = violations(python_files(*PLUGIN_DIRS), private)
    assert not found, "plugins must use relotamp.interfaces and the public toolkits:\n" + "\n".join(found)


def test_the_interfaces_do_not_depend_on_the_planner():
    found = violations(python_files(ROOT / "relotamp" / "interfaces"), lambda m: m.startswith("relotamp.planner"))
    assert not found, "\n".join(found)


def test_importing_the_interfaces_loads_no_planner_or_plugin():
    code = (
        "import sys, relotamp.interfaces as i; "
        "bad = sorted(m for m in sys.modules if m.startswith(('relotamp.planner', 'relotamp_'))); "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.parametrize("module", ["relotamp.sequencing", "relotamp.prerelocation_toolkit"])
def test_the_toolkits_export_what_they_document(module):
    mod = __import__(module, fromlist=["__all__"])
    for name in mod.__all__:
        assert getattr(mod, name) is not None
        assert name in mod.__doc__, f"{module}.{name} is exported but not documented in the module docstring"


def test_no_long_function_without_a_reason():
    """A function body over 80 lines needs its reason in the docstring ("on purpose")."""
    long = []
    for path in python_files(ROOT / "relotamp", ROOT / "plugins"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            doc = ast.get_docstring(node) or ""
            body = node.body[1:] if doc and len(node.body) > 1 else node.body
            lines = node.end_lineno - body[0].lineno + 1
            if lines > 80 and "on purpose" not in doc:
                long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {lines} lines")
    assert not long, "split these, or say in the docstring why they are one function:\n" + "\n".join(long)


def test_the_architecture_page_lists_every_built_in_plugin():
    """docs/architecture.md: the entry-point block and the plugin table as pyproject.toml has them."""
    import re
    import tomllib

    entry_points = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["entry-points"]
    docs = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    block = re.search(r"```toml\n\[project.entry-points.relotamp\]\n(.*?)```", docs, flags=re.S).group(1)
    shown = dict(re.findall(r'^([\w-]+) = "([\w.]+)"$', block, flags=re.M))
    assert shown == entry_points["relotamp"]
    for name, module in entry_points["relotamp"].items():
        assert f"| `{name}` | `{module.split('.')[0]}` |" in docs, f"{name} is missing from the plugin table"
