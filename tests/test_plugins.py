"""Plugin registry: entry-point discovery, broken plugins, strict mode, duplicates, switches."""

from __future__ import annotations

import sys
import textwrap
import warnings

import pytest
from cli_helpers import run_cli

from relotamp.errors import DuplicateComponentError, PluginError, UnknownComponentError
from relotamp.plugin_manager import PluginLoadWarning, load_plugins, reset_default_plugins


def install_distribution(root, dist: str, modules: dict[str, str], entry_points: dict[str, str]):
    """Make a throw-away installed distribution on sys.path: modules + a dist-info with
    `relotamp` entry points (what pip would write)."""
    for name, code in modules.items():
        (root / f"{name}.py").write_text(textwrap.dedent(code))
    info = root / f"{dist}-1.2.3.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.2.3\n")
    lines = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[relotamp]\n{lines}\n")


@pytest.fixture
def site(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv("RELOTAMP_STRICT_PLUGINS", raising=False)
    monkeypatch.delenv("RELOTAMP_PLUGINS", raising=False)
    monkeypatch.delenv("RELOTAMP_DISABLE_PLUGIN_AUTOLOAD", raising=False)
    reset_default_plugins()
    yield tmp_path
    for mod in [m for m in sys.modules if m.startswith("throwaway_")]:
        del sys.modules[mod]
    reset_default_plugins()


GOOD = """
from relotamp.hookspecs import hookimpl

class MyPrimitive:
    pass

@hookimpl
def relotamp_register_motion_primitives(registry):
    registry.add("my-primitive", MyPrimitive, description="a test primitive")
"""


def test_builtin_dubins_is_listed_with_its_distribution():
    loaded = load_plugins()
    entry = loaded.registry.get("motion_primitive", "dubins")
    assert entry.distribution == "relotamp" and entry.plugin == "dubins"
    result = run_cli("plugins")
    assert result.exit_code == 0
    assert "motion_primitive" in result.output and "dubins" in result.output


def test_third_party_distribution_is_discovered(site):
    install_distribution(site, "throwaway-plugin", {"throwaway_good": GOOD}, {"mine": "throwaway_good"})
    loaded = load_plugins()
    entry = loaded.registry.get("motion_primitive", "my-primitive")
    assert (entry.distribution, entry.version, entry.plugin) == ("throwaway-plugin", "1.2.3", "mine")
    result = run_cli("plugins", "--kind", "motion_primitive")
    assert "my-primitive" in result.output and "throwaway-plugin" in result.output


def test_broken_plugin_warns_and_the_rest_still_loads(site):
    install_distribution(
        site, "throwaway-broken", {"throwaway_broken": "raise RuntimeError('boom')\n"}, {"broken": "throwaway_broken"}
    )
    with pytest.warns(PluginLoadWarning, match=r"plugin 'broken' \(throwaway-broken 1.2.3.*RuntimeError: boom"):
        loaded = load_plugins()
    assert "dubins" in loaded.registry.names("motion_primitive")
    result = run_cli("plugins")
    assert result.exit_code == 0 and "boom" in result.output


def test_strict_mode_turns_a_broken_plugin_into_an_error(site, monkeypatch):
    install_distribution(
        site, "throwaway-broken", {"throwaway_broken": "import not_a_module_xyz\n"}, {"broken": "throwaway_broken"}
    )
    monkeypatch.setenv("RELOTAMP_STRICT_PLUGINS", "1")
    with pytest.raises(PluginError, match="not_a_module_xyz.*strict mode"):
        load_plugins()
    result = run_cli("plugins")
    assert result.exit_code == 1 and "strict mode" in result.output and "Traceback" not in result.output


def test_duplicate_name_names_both_providers(site):
    install_distribution(
        site, "throwaway-dup", {"throwaway_dup": GOOD.replace("my-primitive", "dubins")}, {"dup": "throwaway_dup"}
    )
    with pytest.raises(DuplicateComponentError) as info:
        load_plugins()
    text = str(info.value)
    assert (
        "motion_primitive 'dubins'" in text and "'dubins' (relotamp" in text and "'dup' (throwaway-dup 1.2.3)" in text
    )


def test_misspelt_hook_is_reported(site):
    code = GOOD.replace("relotamp_register_motion_primitives", "relotamp_register_motion_primitive")
    install_distribution(site, "throwaway-typo", {"throwaway_typo": code}, {"typo": "throwaway_typo"})
    with pytest.raises(PluginError, match="unknown hook.*relotamp_register_motion_primitive"):
        load_plugins()


def test_disable_and_restrict_autoloading(site, monkeypatch):
    install_distribution(site, "throwaway-plugin", {"throwaway_good": GOOD}, {"mine": "throwaway_good"})
    monkeypatch.setenv("RELOTAMP_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert len(load_plugins().registry) == 0
    monkeypatch.delenv("RELOTAMP_DISABLE_PLUGIN_AUTOLOAD")
    monkeypatch.setenv("RELOTAMP_PLUGINS", "mine")
    loaded = load_plugins()
    assert loaded.registry.names("motion_primitive") == ["my-primitive"]
    monkeypatch.setenv("RELOTAMP_PLUGINS", "mine,nonexistent")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_plugins()
    assert any("'nonexistent', which is not installed" in str(w.message) for w in caught)


def test_plugins_passed_in_code_without_autoload(site):
    import importlib

    install_distribution(site, "throwaway-plugin", {"throwaway_good": GOOD}, {})
    module = importlib.import_module("throwaway_good")
    loaded = load_plugins(extra=[("inline", module)], autoload=False)
    assert loaded.registry.names("motion_primitive") == ["my-primitive"]


def test_unknown_name_lists_available():
    registry = load_plugins().registry
    with pytest.raises(UnknownComponentError, match="no motion primitive named 'dubns'; available: dubins"):
        registry.get("motion_primitive", "dubns")
