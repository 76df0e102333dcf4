"""Faults injected for real into a flight of three: the team still finishes.

The kill and restart flights are three aircraft over the tiny town (seed 1: about 30 s
of mapping, CORRAL at 70-100 s simulated, 20-30 s of wall time here; the mckenna
flights of docs/flight.md's fault table took 1.5 min each); the partition flight is four
aircraft over it. Every process is reaped by ``fly``.
"""

from __future__ import annotations

import json
from pathlib import Path

from swarmsearch.cli.main import main

ARGV = ["--scenario", "tiny", "--aircraft", "3", "--seed", "1", "--no-figures", "--quiet",
        "--timeout", "60"]  # fmt: skip


def _fly(out: Path, *faults: str) -> dict:
    assert main(["fly", *ARGV, *faults, "--out", str(out)]) == 0
    return json.loads((out / "result.json").read_text())


def test_killed_mid_map_the_others_finish_and_the_lost_aircraft_is_reported(tmp_path):
    doc = _fly(tmp_path, "--kill", "1@10")
    assert doc["outcome"] == "CORRAL"
    flight = doc["flight"]
    assert flight["faults"] == [{"fault": "kill", "aircraft": 1, "t_s": 10.0, "mode": "MAP"}]
    lost = flight["aircraft"][1]
    assert not lost["process_alive_at_end"] and not lost["airborne_at_end"]
    # The autopilot's failsafe: 1 s without a setpoint -> hold, 5 s later land, then down.
    assert [e["phase"] for e in lost["failsafe"]] == ["hold", "land", "landed"]
    assert abs(lost["failsafe"][0]["t_s"] - 10.96) < 1e-6
    assert doc["comms"]["per_aircraft"][1]["lost"] is True
    assert doc["per_aircraft"][1]["scans"] is None  # its memory died with it
    assert doc["per_aircraft"][1]["final_mode"] == "MAP"
    assert [p["exit"] for p in doc["processes"] if p["role"] == "agent"] == [0, -9, 0]
    # The survivors mapped everything between them and searched; the team's mapping
    # time is theirs, not the lost aircraft's (which never ended MAP).
    assert doc["mapping_time_s"] is not None
    assert all(doc["per_aircraft"][i]["coverage"] > 0.95 for i in (0, 2))
    assert doc["fugitive"]["found_by"] in (0, 2)


def test_a_restarted_aircraft_maps_and_searches_again_and_a_kill_mid_search(tmp_path):
    doc = _fly(tmp_path, "--kill", "1@10", "--restart", "1@13", "--kill", "2@38")
    assert doc["outcome"] == "CORRAL"
    kinds = [(f["fault"], f["aircraft"]) for f in doc["flight"]["faults"]]
    assert kinds == [("kill", 1), ("restart", 1), ("kill", 2)]
    assert doc["flight"]["faults"][2]["mode"] == "SEARCH"  # aircraft 2 died searching
    restarted = doc["flight"]["aircraft"][1]
    assert restarted["restarted_at_s"] == 13.0 and restarted["process_alive_at_end"]
    # Held while its brain was gone, flew again when the new one came (link regained).
    assert [e["phase"] for e in restarted["failsafe"]] == ["hold", "nominal"]
    modes = [t["to"] for t in doc["transitions"][1]]
    reasons = [t["reason"] for t in doc["transitions"][1]]
    assert "restarted with empty memory" in reasons
    after = modes[reasons.index("restarted with empty memory") :]
    assert after[0] == "MAP" and "SEARCH" in after  # it mapped, then searched
    assert doc["per_aircraft"][1]["searched"]  # and searched something itself
    assert doc["per_aircraft"][2]["scans"] is None
    pids = [p for p in doc["processes"] if p["role"] == "agent"]
    assert [(p["id"], p["exit"]) for p in pids] == [(0, 0), (1, -9), (2, -9), (1, 0)]


def test_four_aircraft_through_a_partition_reach_corral_and_their_maps_merge(tmp_path):
    # The tiny town: four aircraft map it in about 25 s; the radio is cut for 9 s of it.
    argv = ["--scenario", "tiny", "--aircraft", "4", "--seed", "3", "--no-figures", "--quiet"]
    out = tmp_path / "four"
    assert main(["fly", *argv, "--partition", "0,1|2,3@3-12", "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["outcome"] == "CORRAL"
    flight = doc["flight"]
    assert flight["partitions"] == [{"groups": [[0, 1], [2, 3]], "t0_s": 3.0, "t1_s": 12.0}]
    # When the partition healed, each half heard the other after 9 s of silence (more
    # than the 5 s contact timeout) and sent it its whole map again.
    assert all(a["terrain_resyncs"] >= 1 for a in flight["aircraft"])
    assert all(p["exit"] == 0 for p in doc["processes"])
    # Separation through the cut (issue 11, item 7: at least half the commanded one in a
    # partition; measured 22.86 m, the start spacing).
    sep = doc["separation"]
    assert sep["min_3d_m"] >= 0.5 * sep["commanded_m"]


def test_the_lowest_id_killed_the_others_map_on_at_the_mapping_altitude(tmp_path):
    """Aircraft 0 dies: the two others are the heard majority and keep mapping (with the
    first, id-only layer rule both climbed out of the laser's range: TIMEOUT in MAP)."""
    argv = ["--scenario", "tiny", "--aircraft", "3", "--seed", "1", "--max-time", "300"]
    out = tmp_path / "kill0"
    assert main(["fly", *argv, "--kill", "0@8", "--no-figures", "--quiet", "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["outcome"] == "CORRAL"
    assert doc["flight"]["faults"] == [{"fault": "kill", "aircraft": 0, "t_s": 8.0, "mode": "MAP"}]
    assert doc["separation"]["min_3d_m"] >= doc["separation"]["commanded_m"] - 1.0
