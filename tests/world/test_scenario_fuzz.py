"""Random damage to a good scenario or spec: a one-line input error or a good result.

The other tests name the mistakes someone thought of; this one makes them at random.
A valid document (the ``tiny`` scenario; a small sweep spec) is parsed, one to three
values are replaced by something of another type or range, deleted, or added, and the
reader must either accept it or raise the user's error (:class:`InputError` or
:class:`ParameterError`, one line, naming the file). Anything else (a TypeError, a
KeyError, a numpy error) is a traceback a user would see: a bug. The examples are
derandomized, the same in every run, so that CI is deterministic (to explore further,
set ``derandomize=False`` and pass ``--hypothesis-seed``).
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.spec import spec_from_dict
from swarmsearch.world.loader import scenario_from_dict

TINY = tomllib.loads(resources.files("swarmsearch.world").joinpath("builtin/tiny.toml").read_text())
SPEC = {
    "name": "fuzz",
    "scenario": "tiny",
    "seeds": 2,
    "grid": {"speed_fts": [10, 20], "aircraft": [1, 2], "strategy": ["voronoi", "partition"]},
    "fixed": {"max_time": 120, "network": "serial-900mhz", "loss": 0.1},
}

# Values of every kind a TOML file can hold, in and out of range.
# fmt: off
POOL = [0, -1, 1, 2, 10**12, -(10**12), 0.0, -0.5, 1e308, -1e-308, math.inf, -math.inf,
        math.nan, True, False, "", "x", "laser", "seed", "none", "\x00", [], [0], [0, 0],
        [1, 2, 3], [[0, 0], [1, 0], [1, 1]], ["a", "b"], {}, {"x": 1}, [{}], [math.nan, 0.0]]
# fmt: on
ODD = st.one_of(
    st.sampled_from(POOL),
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(-1e3, 1e3), max_size=4),
)


def _paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value in a parsed TOML document (tables, arrays, leaves)."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def damaged(draw, good: dict, *, most: int = 3, nudges: bool = False) -> dict:
    """``good`` with one to ``most`` values replaced, deleted or added; with ``nudges``
    mostly numbers moved (a wrong but well-typed file: a building off the area, an
    aircraft in a roof, a hill of a slope)."""
    doc = copy.deepcopy(good)
    kinds = ["nudge"] * 6 if nudges else []
    kinds += ["replace", "replace", "replace", "delete", "add"]
    for _ in range(draw(st.integers(1, most))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        how = draw(st.sampled_from(kinds))
        value = copy.deepcopy(draw(ODD))  # the pool's lists are shared: never mutate them
        old = parent[path[-1]]
        if how == "nudge":
            if isinstance(old, int | float) and not isinstance(old, bool):
                scale = draw(st.floats(-3.0, 3.0))
                parent[path[-1]] = old * scale + draw(st.floats(-80.0, 80.0))
        elif how == "replace":
            parent[path[-1]] = value
        elif how == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            key = draw(st.sampled_from(["extra", "Units", "heading", "size", "seed"]))
            parent[key] = value
        else:
            parent.append(value)
    return doc


def _one_line_user_error(exc: Exception, filename: str) -> None:
    assert isinstance(exc, InputError | ParameterError), f"{type(exc).__name__}: {exc}"
    assert "\n" not in str(exc), str(exc)
    if isinstance(exc, InputError):
        assert str(exc).startswith(filename), str(exc)


@settings(
    max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(doc=damaged(TINY))
def test_a_damaged_scenario_is_read_or_refused_in_one_line(doc):
    try:
        scenario_from_dict(doc, filename="tiny.toml")
    except Exception as exc:  # what kind it is, is the point
        _one_line_user_error(exc, "tiny.toml")


@settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(doc=damaged(TINY, most=3, nudges=True))
def test_a_damaged_scenario_that_reads_also_builds_and_flies_or_is_refused(doc):
    # What the reader accepts must build and fly its first seconds, or be refused at
    # the build in one line (a team too large for the ids, say); never crash there.
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec
    from swarmsearch.world.raster import build_world

    try:
        scenario = scenario_from_dict(doc, filename="tiny.toml")
    except (InputError, ParameterError):
        return
    try:
        world = build_world(scenario)
        build_simulation(RunSpec(scenario="tiny", max_time_s=1.0), world=world).run()
    except Exception as exc:
        _one_line_user_error(exc, "")


@settings(
    max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(doc=damaged(SPEC))
def test_a_damaged_spec_is_read_or_refused_in_one_line(doc):
    try:
        spec_from_dict(doc, filename="fuzz.toml")
    except Exception as exc:
        _one_line_user_error(exc, "fuzz.toml")
