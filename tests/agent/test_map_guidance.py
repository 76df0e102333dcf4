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


class _Spy:
    """A strategy wrapper that records when MAP asked it for a plan."""

    def __init__(self, inner, due=None):
        self.inner = inner
        self.times: list[float] = []
        self._due = due

    def due(self, t):
        return self.inner.due(t) if self._due is None else self._due(t)

    @property
    def current_attempts(self):
        return self.inner.current_attempts

    def abandon_set_aside(self, unviewable):
        return self.inner.abandon_set_aside(unviewable)

    def plan(self, t, *args, **kwargs):
        self.times.append(t)
        return self.inner.plan(t, *args, **kwargs)


def _fly_map(sim, until_s):
    while not sim.done() and sim.agents[0].mode is Mode.MAP and sim.t < until_s:
        sim.step()


def test_map_plans_no_more_often_than_the_strategys_interval():
    sim = build_simulation(_spec(**{"aimpoint.replan_interval_s": 2.5}))
    agent = sim.agents[0]
    spy = _Spy(agent.mapping)
    agent.use_mapping_planner(spy)
    _fly_map(sim, 40.0)
    gaps = [b - a for a, b in zip(spy.times, spy.times[1:], strict=False)]
    assert len(gaps) >= 5
    # The FSM plans every second; MAP asks the strategy only every 2.5 s (to a step).
    assert min(gaps) >= 2.5 - 1e-6
    assert max(gaps) < 3.0 + 1e-6


def test_map_asks_a_strategy_only_when_its_due_says_so():
    sim = build_simulation(_spec())
    agent = sim.agents[0]
    spy = _Spy(agent.mapping, due=lambda t: t >= 10.0)
    agent.use_mapping_planner(spy)
    _fly_map(sim, 15.0)
    assert spy.times, "never planned"
    assert min(spy.times) >= 10.0
    # Once due, MAP planned and flies to the strategy's aimpoint.
    assert agent.handlers[Mode.MAP].aimpoint is not None
