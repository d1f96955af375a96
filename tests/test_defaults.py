"""Every command-line default that has a counterpart in exo_verify/defaults.py equals it.

The parsers are the real ones (``exo_verify.cli.main.build_parser``), walked with argparse, so an
option whose default is typed again somewhere instead of read from ``defaults.py`` fails here.
"""

import pytest

from exo_verify import defaults
from exo_verify.cli.main import SUBCOMMANDS, build_parser

#: option dest -> name in defaults.py
COUNTERPARTS = {
    "proof_boxes": "PROOF_MAX_BOXES",
    "proof_time": "PROOF_TIME_LIMIT",
    "duration": "DURATION",
    "band": "SETTLING_BAND",
    "sample_period": "SAMPLE_PERIOD",
}

#: options whose parser default is None because the library resolves it (per scenario or controller);
#: the library default they resolve to is checked instead
RESOLVED_LATER = {("simulate", "duration"), ("simulate", "band"), ("codegen", "sample_period")}


def _options():
    for name in SUBCOMMANDS:
        for action in build_parser(name)._actions:
            if action.dest not in COUNTERPARTS:
                continue
            yield pytest.param(name, action, id=f"{name}:{action.option_strings[0]}")


@pytest.mark.parametrize("name,action", list(_options()))
def test_option_default_is_the_defaults_value(name, action):
    expected = getattr(defaults, COUNTERPARTS[action.dest])
    if (name, action.dest) in RESOLVED_LATER:
        assert action.default is None
    else:
        assert action.default == expected


def test_the_walk_finds_every_counterpart():
    found = {action.dest for name in SUBCOMMANDS for action in build_parser(name)._actions}
    assert set(COUNTERPARTS) <= found


def test_library_defaults_behind_resolved_options():
    from exo_verify.simulate import metrics, scenarios
    from exo_verify.simulate.controller_c import ControllerCOptions
    from exo_verify.simulate.loop import LoopOptions

    assert scenarios.DEFAULT_DURATION == defaults.DURATION
    assert metrics.DEFAULT_BAND == defaults.SETTLING_BAND
    assert ControllerCOptions().h == defaults.SAMPLE_PERIOD
    assert LoopOptions().h == defaults.SAMPLE_PERIOD


def test_every_name_in_defaults_is_read():
    """No name in defaults.py that nothing else in the package reads."""
    from pathlib import Path

    root = Path(defaults.__file__).parent
    sources = "\n".join(p.read_text(encoding="utf-8") for p in root.rglob("*.py") if p.name != "defaults.py")
    names = [n for n in vars(defaults) if n.isupper()]
    unused = [n for n in names if n not in sources]
    assert not unused
