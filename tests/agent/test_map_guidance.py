"""MAP flies the pass guidance and the coverage stand-off when asked, and maps all the same."""

from __future__ import annotations

from swarmsearch.agent.modes import Mode
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def _spec(**overrides):
    spec = RunSpec(scenario="tiny", aircraft=1, seed=3, fugitive="none", max_time_s=200.0)
    return spec.with_overrides(overrides)


def test_the_pass_guidance_flies_through_stand_offs_and_maps_the_area():
    sim = build_simulation(_spec(**{"guidance.mapping": "pass", "guidance.viewpoint": "coverage"}))
    handler = sim.agents[0].handlers[Mode.MAP]
    assert handler.passing is not None
    phases = set()
    while not sim.done() and sim.agents[0].mode is Mode.MAP:
        sim.step()
        phases.add(handler.passing.phase)
    assert {"approach", "through"} <= phases
    assert sim.agents[0].mode is not Mode.MAP, "mapping did not finish"
    assert sim.agents[0].observed_area().mean() > 0.9


def test_the_default_is_the_papers_stop_and_nearest_stand_off():
    sim = build_simulation(_spec())
    g = sim.agents[0].config.guidance
    assert (g.mapping, g.viewpoint) == ("stop", "nearest")
    assert sim.agents[0].handlers[Mode.MAP].passing is None
