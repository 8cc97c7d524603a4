"""The plugin's own tests: relotamp's conformance kit, the options, the registration."""

from functools import partial

import pytest
from relotamp_random_restart import RandomRestartPrerelocation

from relotamp.testing import check_registered, parametrize_optimizer_checks


# one test per check and configuration, e.g. test_conformance[random-restart-deterministic]
@parametrize_optimizer_checks(
    {
        "random-restart": RandomRestartPrerelocation,
        "no-refinement": partial(RandomRestartPrerelocation, n_refine=0, seed=3),
    }
)
def test_conformance(check):
    check()


@pytest.mark.parametrize(
    "options, message",
    [
        ({"n_restarts": 0}, "n_restarts must be an integer >= 1"),
        ({"radius": -1.0}, "radius must be a positive number"),
        ({"min_step": 0.5, "initial_step": 0.1}, "min_step .* must not exceed initial_step"),
        ({"max_turn": 4.0}, r"max_turn must be in \[0, pi\]"),
    ],
)
def test_options_are_checked(options, message):
    with pytest.raises(ValueError, match=message):
        RandomRestartPrerelocation(**options)


def test_registered_through_its_entry_point():
    """Needs the package installed (`pip install -e .`): relotamp finds it by itself."""
    from relotamp.plugin_manager import load_plugins

    entry = load_plugins().registry.get("optimizer", "random-restart")
    assert (entry.plugin, entry.distribution) == ("random-restart", "relotamp-random-restart")
    check_registered("optimizer", "random-restart", n_restarts=30, seed=1)
