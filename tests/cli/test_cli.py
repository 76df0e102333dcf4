"""Smoke tests of the command line and its figures (MPLBACKEND=Agg)."""

import json
import subprocess
import sys

import pytest

from swarmsearch.cli.main import main


def test_scenarios_lists_the_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "mckenna" in out and "tiny" in out


def test_run_writes_every_output(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "run",
            "--scenario",
            "tiny",
            "--speed-fts",
            "20",
            "--seed",
            "1",
            "--max-time",
            "400",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    for name in ("result.json", "trajectory.csv", "path.png", "voronoi.png", "coverage.png"):
        f = out / name
        assert f.exists() and f.stat().st_size > 0, name
    assert (out / "path.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "result.json").read_text())
    assert doc["seed"] == 1 and doc["speed_fts"] == pytest.approx(20.0)
    captured = capsys.readouterr()
    assert "outcome" in captured.out and str(out) in captured.out
    # stderr is no terminal here (as in a CI log): progress comes as plain lines, and
    # the last one says where the run stopped.
    lines = [ln for ln in captured.err.splitlines() if "of 400 sim s" in ln]
    assert lines and lines[-1].startswith("tiny (1 ac): ")
    assert "\r" not in captured.err


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["run", "--scenario", "no-such-town"], "no-such-town"),
        (["run", "--scenario", "tiny", "--max-time", "5", "--speed", "0"], "positive"),
        (["run", "--aircraft", "0"], "at least 1"),
        (["run", "--speed", "3", "--speed-fts", "10"], "not allowed with"),
        (["run", "--speed-fts", "1e9"], "above the airframe's limit"),
        (["run", "--strategy", "spiral"], "--strategy: expected one of voronoi"),
        (["run", "--set", "search.standof_m=7"], "standof_m"),
        (["run", "--set", "evidence_grid.xy_resolution_m=2"], "the height map's resolution"),
        (["run", "--until", "soon"], "--until: expected one of mission, mapped, got 'soon'"),
        (["fly", "--until", "mapped"], "--until: fly flies whole missions"),
        # A field the run sets from its mission: every aircraft would have been id 1.
        (["run", "--set", "agent.aircraft_id=1"], "agent.aircraft_id: set by the run"),
        (["run", "--set", "agent.area_max=[10, 10]"], "set by the run, not by a parameter"),
        (["run", "--set", "agent.speed_mps=3"], "--speed or --speed-fts"),
    ],
)
def test_user_mistakes_get_one_line_and_no_traceback(argv, fragment, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsearch", *argv, "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    # the message is one line (argparse puts its usage above it)
    assert fragment in proc.stderr.strip().splitlines()[-1]


def test_a_fugitive_in_a_town_without_buildings_is_one_line(tmp_path, capsys):
    scenario = tmp_path / "field.toml"
    scenario.write_text("[area]\nmin = [0, 0]\nmax = [40, 40]\n")
    argv = ["run", "--scenario", str(scenario), "--fugitive", "0", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ['swarmsearch: error: --fugitive: expected "seed" or "none" (the scenario '
                   "has no buildings), got 0"]  # fmt: skip
    assert not (tmp_path / "o").exists()


def test_a_town_without_buildings_is_mapped_and_summed_up(tmp_path, capsys):
    # Nothing to detect and nobody to find: the summary's scores are undefined, not a
    # traceback after result.json (it was, and the figures were never drawn).
    scenario = tmp_path / "field.toml"
    scenario.write_text("[area]\nmin = [0, 0]\nmax = [40, 40]\n")
    out = tmp_path / "o"
    assert main(["run", "--scenario", str(scenario), "--max-time", "120", "--out", str(out)]) == 0
    summary = capsys.readouterr().out
    assert "0 detected, 0 in the truth (recall -, precision -, mean IoU -)" in summary
    assert "LOITER" in summary and (out / "buildings.png").exists()


def test_a_bug_in_the_code_keeps_its_traceback(monkeypatch, tmp_path):
    # Only InputError/ParameterError are the user's mistakes; a ValueError from deep in
    # the code is a bug and must surface as one, not as "error: ..." on one line.
    import swarmsearch.sim.build as build

    def broken(spec, **kw):
        raise ValueError("an internal invariant broke")

    monkeypatch.setattr(build, "build_simulation", broken)
    with pytest.raises(ValueError, match="internal invariant"):
        main(["run", "--scenario", "tiny", "--quiet", "--out", str(tmp_path / "o")])


def test_bad_scenario_file_is_reported_with_its_name(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('name = "x"\nunits = "furlong"\n[area]\nmin = [0, 0]\nmax = [10, 10]\n')
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmsearch",
            "run",
            "--scenario",
            str(bad),
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "broken.toml" in proc.stderr and "units" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_run_with_a_team_over_a_lossy_serial_link(tmp_path, capsys):
    out = tmp_path / "team"
    code = main(
        [
            "run",
            "--scenario",
            "tiny",
            "--aircraft",
            "2",
            "--network",
            "serial-900mhz",
            "--loss",
            "0.1",
            "--latency",
            "0.2",
            "--max-time",
            "600",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    for name in ("separation.png", "comms.png", "buildings.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    doc = json.loads((out / "result.json").read_text())
    assert doc["aircraft"] == 2 and doc["comms"]["network"]["loss_rate"] == 0.1
    assert doc["comms"]["network"]["latency_s"] == 0.2
    assert doc["separation"]["min_m"] is not None
    assert "separation" in capsys.readouterr().out


def test_bad_network_preset_is_one_line(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmsearch",
            "run",
            "--network",
            "wifi",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "--network: expected one of" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_vision_demo_is_a_subcommand(tmp_path):
    out = tmp_path / "vision"
    assert main(["vision-demo", "--small", "--seed", "1", "--out", str(out), "--quiet"]) == 0
    doc = json.loads((out / "vision.json").read_text())
    assert doc["features_converged"] > 0 and (out / "vision_map.png").exists()


def test_sensors_flag_sets_each_aircraft(tmp_path):
    out = tmp_path / "mixed"
    assert (
        main(
            [
                "run",
                "--scenario",
                "tiny",
                "--aircraft",
                "2",
                "--sensors",
                "camera,laser",
                "--max-time",
                "20",
                "--no-figures",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    doc = json.loads((out / "result.json").read_text())
    assert doc["sensors"] == ["camera", "laser"]
    assert doc["per_aircraft"][0]["vision"]["frames"] > 0


def test_unknown_sensor_is_one_line(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "swarmsearch",
            "run",
            "--sensors",
            "sonar",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "--sensors" in proc.stderr and "sonar" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_nav_flag_sets_the_navigation_error(tmp_path, capsys):
    out = tmp_path / "gps"
    argv = ["run", "--scenario", "tiny", "--nav", "gps", "--max-time", "10", "--no-figures"]
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["navigation"]["preset"] == "gps"
    assert doc["navigation"]["per_aircraft"][0]["rms_horizontal_m"] > 0
    assert "gps: RMS error" in capsys.readouterr().out


def test_bad_nav_preset_is_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsearch", "run", "--nav", "rtk", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "--nav" in proc.stderr and "'rtk'" in proc.stderr
    assert "truth, dgps, gps" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_fugitive_flag_hides_him_or_nobody(tmp_path):
    out = tmp_path / "none"
    argv = ["run", "--scenario", "tiny", "--fugitive", "none", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["outcome"] == "LOITER" and doc["fugitive"]["building"] is None
    out = tmp_path / "two"
    argv = ["run", "--scenario", "tiny", "--fugitive", "2", "--no-figures", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["outcome"] == "CORRAL" and doc["fugitive"]["building"] == 2


@pytest.mark.parametrize("where", ["9", "attic", "-1"])
def test_bad_fugitive_is_one_line(tmp_path, where):
    argv = ["run", "--scenario", "tiny", f"--fugitive={where}", "--out", str(tmp_path / "o")]
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsearch", *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "--fugitive" in proc.stderr and where in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------------------
# --sign and --key: MAVLink 2 signing of the radio
# ---------------------------------------------------------------------------------------
_SHORT = ["run", "--scenario", "tiny", "--aircraft", "2", "--max-time", "60", "--no-figures"]


def _fly(tmp_path, name, *extra):
    import hashlib

    out = tmp_path / name
    assert main([*_SHORT, "--out", str(out), *extra]) == 0
    doc = json.loads((out / "result.json").read_text())
    digest = hashlib.sha256((out / "trajectory.csv").read_bytes()).hexdigest()
    return out, doc, digest


def test_a_signed_run_decides_exactly_as_the_unsigned_one_on_the_ideal_network(tmp_path, capsys):
    import stat

    from swarmsearch.comms.signing import SigningKey

    _, plain, plain_traj = _fly(tmp_path, "plain", "--network", "ideal")
    capsys.readouterr()
    out, signed, signed_traj = _fly(tmp_path, "signed", "--network", "ideal", "--sign")
    text = capsys.readouterr().out
    key_file = out / "team.key"
    assert stat.S_IMODE(key_file.stat().st_mode) == 0o600
    secret = SigningKey.load(key_file).secret.hex()
    assert secret not in text and secret not in (out / "result.json").read_text()
    assert "team.key" in text and "refused 0 unsigned, 0 badly signed, 0 replayed" in text
    assert signed["run_spec"]["sign"] is True and signed["run_spec"]["key_file"] is None
    for k in ("modes", "transitions", "per_aircraft", "outcome", "mission_time_s", "fugitive"):
        assert signed[k] == plain[k], k
    assert signed_traj == plain_traj
    for p, q in zip(plain["comms"]["per_aircraft"], signed["comms"]["per_aircraft"], strict=True):
        assert q["messages_received"] == p["messages_received"] > 0
        assert q["bytes"] > p["bytes"]  # 13 bytes more per frame
        for k in ("refused_unsigned", "refused_bad_signature", "refused_replay"):
            assert p[k] == 0 and q[k] == 0


def test_a_signed_run_over_the_serial_link_refuses_nothing_as_a_replay(tmp_path):
    # The radio queues state and control before terrain: one stream per class keeps
    # each stream's timestamps in order on the air.
    _, doc, _ = _fly(tmp_path, "serial", "--network", "serial-900mhz", "--loss", "0.2", "--sign")
    for p in doc["comms"]["per_aircraft"]:
        assert p["messages_received"] > 0
        assert (p["refused_unsigned"], p["refused_bad_signature"], p["refused_replay"]) == (0, 0, 0)


def test_a_key_file_signs_the_run_and_is_not_copied(tmp_path, capsys):
    from swarmsearch.comms.signing import SigningKey

    key_file = SigningKey.generate().write(tmp_path / "mine.key")
    out, doc, traj = _fly(tmp_path, "keyed", "--network", "ideal", "--key", str(key_file))
    assert not (out / "team.key").exists()
    assert doc["run_spec"]["sign"] is True and doc["run_spec"]["key_file"] == str(key_file)
    assert key_file.read_text().strip() not in capsys.readouterr().out
    _, again, traj2 = _fly(tmp_path, "keyed2", "--network", "ideal", "--key", str(key_file))
    doc.pop("wall_time_s"), again.pop("wall_time_s")
    assert doc == again and traj == traj2  # deterministic


@pytest.mark.parametrize("content", [b"short", None])
def test_a_bad_key_file_is_one_line_and_exit_2(tmp_path, capsys, content):
    key_file = tmp_path / "bad.key"
    if content is not None:
        key_file.write_bytes(content)
    code = main([*_SHORT, "--out", str(tmp_path / "o"), "--key", str(key_file)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "bad.key" in err
    assert "Traceback" not in err and not (tmp_path / "o").exists()
