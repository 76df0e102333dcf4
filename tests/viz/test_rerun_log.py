"""The Rerun recording of a mission, read back with Rerun's own reader (issue 12)."""

from __future__ import annotations

import collections

import numpy as np
import pytest

rr = pytest.importorskip("rerun", reason="the view extra (rerun-sdk) is not installed")

from swarmsearch.sim.build import build_simulation  # noqa: E402
from swarmsearch.sim.runspec import RunSpec  # noqa: E402
from swarmsearch.viz.rerun_log import RerunRecorder  # noqa: E402

SPEC = RunSpec(scenario="tiny", aircraft=2, max_time_s=300.0)


def _without_wall(d: dict) -> dict:
    d = dict(d)
    d.pop("wall_time_s")
    return d


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A recorded tiny mission: (result, the .rrd's chunks, the plain run's result)."""
    path = tmp_path_factory.mktemp("rrd") / "mission.rrd"
    sim = build_simulation(SPEC)
    sim.observers.append(RerunRecorder(path))
    result = sim.run()
    plain = build_simulation(SPEC).run()
    reader = rr.chunk.RrdReader(str(path))
    stores = reader.recordings()
    assert len(stores) == 1 and stores[0].application_id == "swarmsearch"
    chunks = reader.store(store=stores[0]).stream().to_chunks()
    return result, chunks, plain, reader


def _rows(chunks) -> collections.Counter:
    rows: collections.Counter = collections.Counter()
    for c in chunks:
        rows[c.entity_path] += c.num_rows
    return rows


def _times(chunks, entity: str) -> np.ndarray:
    out = []
    for c in chunks:
        if c.entity_path == entity and not c.is_static:
            rb = c.to_record_batch()
            out.append(rb.column(rb.schema.names.index("sim_time")).cast("int64").to_numpy())
    return np.sort(np.concatenate(out)) * 1e-9  # durations are stored in ns


def test_recording_does_not_change_the_result(recorded):
    result, _, plain, _ = recorded
    assert result.outcome.value == "CORRAL"
    assert _without_wall(result.to_dict()) == _without_wall(plain.to_dict())


def test_the_recording_holds_each_aircraft_its_maps_and_the_team(recorded):
    result, chunks, _, reader = recorded
    rows = _rows(chunks)
    for i in range(2):
        n_states = sum(1 for r in result.recorder.rows if r[1] == i)
        assert rows[f"/world/aircraft/{i}"] == n_states  # one pose per trajectory row
        assert rows[f"/world/trails/{i}"] >= n_states // 2
        assert rows[f"/world/scans/{i}"] > 0
        assert rows[f"/maps/{i}/height"] > 0
        assert rows[f"/maps/{i}/distance"] > 0  # the Voronoi surface while mapping
        assert rows[f"/maps/{i}/candidates"] > 0
        # One StateChange per transition: MAP ... CORRAL.
        agent = result.agents[i]
        assert rows[f"/modes/{i}"] == len(agent.transitions)
    assert rows["/truth/surface"] == 1
    assert rows["/world/buildings"] > 0
    assert rows["/world/fugitive"] >= 1
    plots = ("separation/horizontal", "separation/3d", "separation/pairs/0-1", "coverage/team",
             "radio/sent_bytes/0", "radio/cells_per_terrain_update/1")  # fmt: skip
    for plot in plots:
        assert rows[f"/plots/{plot}"] > 0, plot
    # One point per terrain update sent, as the aircraft's counters have them.
    sent = len(result.agents[1].counters.terrain_log)
    assert rows["/plots/radio/cells_per_terrain_update/1"] == sent > 0
    assert len(reader.blueprints()) == 1  # the layout travels with the recording


def test_the_time_range_is_the_mission(recorded):
    result, chunks, _, _ = recorded
    t = _times(chunks, "/world/aircraft/0")
    assert t[0] == pytest.approx(0.0)
    assert t[-1] == pytest.approx(result.sim_time_s, abs=1e-6)
    assert np.all(np.diff(t) > 0)
    modes = _times(chunks, "/modes/1")
    assert modes[0] == pytest.approx(0.0) and modes[-1] <= result.sim_time_s + 1e-9


def test_a_pose_matches_the_trajectory(recorded):
    result, chunks, _, _ = recorded
    c = next(c for c in chunks if c.entity_path == "/world/aircraft/1")
    rb = c.to_record_batch()
    xyz = np.array(rb.column(rb.schema.names.index("Transform3D:translation"))[0][0].as_py())
    t = rb.column(rb.schema.names.index("sim_time")).cast("int64").to_numpy()[0] * 1e-9
    row = next(r for r in result.recorder.rows if r[1] == 1 and abs(r[0] - t) < 1e-9)
    np.testing.assert_allclose(xyz, row[2:5], atol=1e-9)


def test_bad_decimation_is_refused(tmp_path):
    with pytest.raises(ValueError, match="scan_every"):
        RerunRecorder(tmp_path / "x.rrd", scan_every=0)


def _entity_rows(path) -> collections.Counter:
    reader = rr.chunk.RrdReader(str(path))
    assert len(reader.recordings()) == 1  # one mission, one recording
    return _rows(reader.store().stream().to_chunks())


def test_run_record_writes_the_recording_beside_the_results(tmp_path):
    from swarmsearch.cli.main import main

    out = tmp_path / "run"
    argv = ["run", "--scenario", "tiny", "--aircraft", "2", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(out), "--record"]) == 0
    rows = _entity_rows(out / "mission.rrd")
    assert rows["/world/aircraft/1"] > 0 and rows["/maps/1/height"] > 0
    assert main([*argv, "--out", str(tmp_path / "bad"), "--record", "x.txt"]) == 2


def test_without_the_view_extra_record_says_what_to_install(tmp_path, monkeypatch, capsys):
    import sys

    from swarmsearch.cli.main import main

    monkeypatch.setitem(sys.modules, "rerun", None)  # `import rerun` now fails
    argv = ["run", "--scenario", "tiny", "--no-figures", "--quiet", "--out", str(tmp_path)]
    assert main([*argv, "--record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'swarmsearch[view]'" in err[0]
    assert not (tmp_path / "result.json").exists()  # refused before anything flew


def test_without_the_view_extra_mcap_says_what_to_install(tmp_path, monkeypatch, capsys):
    import sys

    from swarmsearch.cli.main import main

    monkeypatch.setitem(sys.modules, "foxglove", None)  # `import foxglove` now fails
    argv = ["run", "--scenario", "tiny", "--no-figures", "--quiet", "--out", str(tmp_path)]
    assert main([*argv, "--mcap", str(tmp_path / "m.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'swarmsearch[view]'" in err[0]
    assert not (tmp_path / "result.json").exists()
