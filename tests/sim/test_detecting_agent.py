"""The result reports the aircraft that ran the detection, not one that received it."""

from __future__ import annotations

from types import SimpleNamespace

from swarmsearch.sim.result import RunResult


def _agent(i, *, buildings=True, own=False, at=10.0):
    return SimpleNamespace(id=i, buildings=[] if buildings else None, detected_self=own,
                           detected_at=at)  # fmt: skip


def _pick(agents):
    r = object.__new__(RunResult)
    object.__setattr__(r, "agents", agents)
    return r.detecting_agent()


def test_the_aircraft_that_detected_is_reported_when_a_lower_id_received_its_list():
    # Aircraft 1 waited out the list timeout and detected; aircraft 0 finished mapping
    # later and took 1's list (the pair-geojson golden mission, seed 6).
    got = _pick([_agent(0, own=False, at=112.0), _agent(1, own=True, at=108.0)])
    assert got.id == 1


def test_the_first_to_detect_wins_then_the_lowest_id():
    assert _pick([_agent(0, own=True, at=20.0), _agent(1, own=True, at=15.0)]).id == 1
    assert _pick([_agent(0, own=True, at=15.0), _agent(1, own=True, at=15.0)]).id == 0


def test_without_an_own_detection_the_first_list_holder_is_reported():
    assert _pick([_agent(0, buildings=False), _agent(1, own=False), _agent(2)]).id == 1
    assert _pick([_agent(0, buildings=False)]) is None
