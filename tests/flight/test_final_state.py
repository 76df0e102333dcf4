"""Every agent's whole state crosses the flight's unpickler at the end of a mission.

``swarmsearch fly`` collects each agent's final state as a pickle, read with an
allowlist (:mod:`swarmsearch.flight.safe_pickle`: this package's classes, numpy, a few
builtins; never a function). A bound method kept as an attribute pickles as
``getattr(obj, name)`` and was refused there: every ``fly --search-while-mapping``
died at its last step (2026-12-25). Each option that adds parts to the agent is flown
here in process to the end and its agents sent through the same pickle.
"""

from __future__ import annotations

import pytest

from swarmsearch.flight import safe_pickle
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

BEST = {"search.loop": "cover", "guidance.give_way_m": 45.72, "search.approach": "mapping"}

CASES = {
    "defaults": {},
    "early-allocated-cover": dict(
        strategy="partition", search="allocated", search_while_mapping=True, overrides=BEST
    ),
    "moving-fugitive": dict(fugitive_moves=True, fugitive_speed_mps=1.5),
    "gps-nav-aware": dict(nav="gps", overrides={"mapping.nav_aware": True}),
    "sweep-outline-closing": dict(
        strategy="sweep",
        overrides={"search.loop": "outline", "separation.clearance": "closing"},
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_agent_crosses_the_flight_unpickler_whole(case):
    kw = dict(CASES[case])
    overrides = kw.pop("overrides", {})
    spec = RunSpec(scenario="tiny", aircraft=2, seed=1, max_time_s=240.0, **kw)
    sim = build_simulation(spec.with_overrides(overrides) if overrides else spec)
    sim.run()
    for agent in sim.agents:
        back = safe_pickle.loads(safe_pickle.dumps(agent))
        assert back.id == agent.id and back.mode is agent.mode
        assert back.transitions == agent.transitions
    if case == "early-allocated-cover":
        # The option's parts were there to be pickled.
        assert all(a.early is not None for a in sim.agents)
