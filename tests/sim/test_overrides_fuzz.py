"""Random ``--set`` values for random parameters: refused in one line, or flown.

Every key ``swarmsearch parameters`` lists gets values of every type and range (and its
own default moved by a random factor, to land near what it takes); the override check
must refuse a value in one line (:class:`InputError` or :class:`ParameterError`) or
accept it, and what it accepts must build a mission and fly its first seconds (or be
refused there, in one line). Any other exception is a traceback a user would see. The
examples are derandomized, the same in every run, so that CI is deterministic.
"""

from __future__ import annotations

import copy
import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.spec_params import check_overrides
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.parameter_docs import parameter_docs
from swarmsearch.sim.runspec import RunSpec

DOCS = parameter_docs()

# fmt: off
POOL = [0, -1, 1, 2, 3, 10**9, 0.0, 1e-9, 0.5, -0.5, 1e12, math.inf, math.nan, True, False,
        "", "x", "laser", "outline", "cover", "pass", "mapping", [], [0.0], [1.0, 2.0],
        [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 0.0]]
# fmt: on


@st.composite
def settings_(draw) -> dict:
    out = {}
    for _ in range(draw(st.integers(1, 3))):
        d = draw(st.sampled_from(DOCS))
        default = d.default
        if (
            isinstance(default, int | float)
            and not isinstance(default, bool)
            and draw(st.booleans())
        ):
            value = type(default)(default * draw(st.sampled_from([0, 0.1, 0.5, 2, 10, -1])))
        else:
            value = copy.deepcopy(draw(st.sampled_from(POOL)))
        out[d.key] = value
    return out


def _user_error(exc: Exception) -> None:
    assert isinstance(exc, InputError | ParameterError), f"{type(exc).__name__}: {exc}"
    assert "\n" not in str(exc), str(exc)


@settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(overrides=settings_())
def test_random_overrides_are_refused_in_one_line_or_fly(overrides):
    try:
        check_overrides(overrides)
    except Exception as exc:  # what kind it is, is the point
        _user_error(exc)
        return
    spec = RunSpec(scenario="tiny", max_time_s=2.0, aircraft=2, overrides=overrides)
    try:
        build_simulation(spec).run()
    except Exception as exc:
        _user_error(exc)
