"""``search.outline``: how each detection's outline is drawn (docs/buildings.md)."""

from __future__ import annotations

import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def fly(**overrides) -> dict:
    spec = RunSpec(scenario="tiny", seed=3, max_time_s=900, until="mapped")
    return build_simulation(spec.with_overrides(overrides)).run().to_dict()


def test_the_outline_setting_changes_only_the_outlines():
    regular, cells = fly(), fly(**{"search.outline": "cells"})
    a, b = regular["buildings"]["detected"], cells["buildings"]["detected"]
    assert len(a) == len(b) >= 1
    assert [d["center_m"] for d in a] == [d["center_m"] for d in b]
    assert any(x["outline"] != y["outline"] for x, y in zip(a, b, strict=True))
    with pytest.raises(ParameterError, match=r"SearchParams\.outline: expected one of 'cells'"):
        build_simulation(RunSpec(scenario="tiny").with_overrides({"search.outline": "fancy"}))
