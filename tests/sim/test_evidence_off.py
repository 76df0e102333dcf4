"""``agent.evidence_beam_stride = 0``: no laser beam goes into the evidence grid, and
no rule of a mission reads it, so the mission is the same without it."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def fly(stride: int | None, *, nav: str = "truth", mapping: dict | None = None):
    overrides = {} if stride is None else {"agent.evidence_beam_stride": stride}
    overrides.update(mapping or {})
    spec = RunSpec(scenario="tiny", aircraft=2, seed=2, max_time_s=900, nav=nav)
    sim = build_simulation(spec.with_overrides(overrides))
    doc = sim.run().to_dict()
    doc.pop("wall_time_s")
    doc.pop("run_spec")  # holds the overrides themselves
    params = doc.pop("parameters")
    return sim, doc, params


@pytest.mark.parametrize("nav, mapping", [("truth", None), ("gps", {"mapping.nav_aware": True})])
def test_the_mission_is_the_same_without_the_grid_and_the_grid_stays_empty(nav, mapping):
    with_grid, doc_with, params_with = fly(None, nav=nav, mapping=mapping)
    without, doc_without, params_without = fly(0, nav=nav, mapping=mapping)
    assert doc_without == doc_with
    assert params_with["agent"]["evidence_beam_stride"] == 4
    assert params_without["agent"]["evidence_beam_stride"] == 0
    for a, b in zip(with_grid.agents, without.agents, strict=True):
        assert np.count_nonzero(a.evidence_grid.logodds) > 1000  # it did map in 3D
        assert not np.any(b.evidence_grid.logodds)  # the prior everywhere
        assert b.counters.scans_inserted == a.counters.scans_inserted > 0


def test_a_negative_stride_is_refused_on_one_line():
    spec = RunSpec(scenario="tiny").with_overrides({"agent.evidence_beam_stride": -1})
    with pytest.raises(ParameterError, match=r"evidence_beam_stride.*-1"):
        build_simulation(spec)
