"""The numba warm-up: compile time measured apart, a stamp that skips it next time."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from swarmsearch.sim import warmup


def test_compile_seconds_counts_a_fresh_compilation_once():
    @numba.njit(cache=False)
    def inner(x):
        return x + 1.0

    @numba.njit(cache=False)
    def outer(x):
        return inner(x) * 2.0

    with warmup.compile_seconds() as compiled:
        assert outer(np.float64(1.0)) == 4.0
    first = compiled[0]
    assert first > 0.0
    with warmup.compile_seconds() as again:
        outer(np.float64(2.0))  # already compiled for float64: nothing counted
    assert again[0] == 0.0


@pytest.fixture
def flown(tmp_path, monkeypatch):
    """The warm-up missions flown (their specs), none really: a fresh cache folder and
    a stand-in for the builder."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(warmup, "_warm_in_this_process", False)

    class Flown(list):  # the specs built, and how many were built at each grid flush
        flushed: list[int]

    specs = Flown()
    specs.flushed = []

    class Grid:  # the evidence grid: the warm-up folds its queued scans in
        def flush(self):
            specs.flushed.append(len(specs))

    class Sim:
        def __init__(self, spec):
            specs.append(spec)
            self.agents = [type("A", (), {"evidence_grid": Grid()})()]

        def run(self):
            pass

    monkeypatch.setattr("swarmsearch.sim.build.build_simulation", Sim)
    return specs


def test_a_matching_stamp_skips_the_mission(tmp_path, monkeypatch, flown):
    assert warmup.warm_up() >= 0.0 and len(flown) == 1
    assert (tmp_path / warmup._STAMP_NAME).read_text().strip() == warmup._package_key()
    monkeypatch.setattr(warmup, "_warm_in_this_process", False)
    assert warmup.warm_up() == 0.0 and len(flown) == 1  # the stamp matched
    (tmp_path / warmup._STAMP_NAME).write_text("stale\n")
    monkeypatch.setattr(warmup, "_warm_in_this_process", False)
    warmup.warm_up()
    assert len(flown) == 2
    # the warm-up mission carries both sensors, so every kernel family is compiled
    assert flown[0].sensors == ("laser+camera",) and flown[0].scenario == "tiny"
    # and the scans each mission only queued are inserted, so that kernel is compiled too
    assert flown.flushed == [1, 2]


def test_a_run_that_names_its_sensors_warms_up_their_family_only(tmp_path, monkeypatch, flown):
    warmup.warm_up(sensors=["laser", "laser"])
    assert [s.sensors for s in flown] == [("laser",)]
    assert warmup.warm_up(sensors=["laser"]) == 0.0 and len(flown) == 1  # this process
    monkeypatch.setattr(warmup, "_warm_in_this_process", False)
    warmup.warm_up(sensors=["laser"])
    assert len(flown) == 1  # the laser family's stamp matched
    assert not (tmp_path / warmup._STAMP_NAME).exists()  # not every family is warm
    warmup.warm_up(sensors=["camera"])
    assert flown[-1].sensors == ("camera",)
    monkeypatch.setattr(warmup, "_warm_in_this_process", False)
    warmup.warm_up()  # every family: both families' stamps match
    warmup.warm_up(sensors=["laser+camera"])
    assert len(flown) == 2
    (tmp_path / "swarmsearch-warm-up-camera.stamp").write_text("stale\n")
    monkeypatch.setattr(warmup, "_warm_in_this_process", False)
    warmup.warm_up(sensors=["camera", "laser"])
    assert len(flown) == 3 and flown[-1].sensors == ("laser+camera",)
    assert (tmp_path / warmup._STAMP_NAME).read_text().strip() == warmup._package_key()
