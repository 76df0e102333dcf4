"""The separation study's tables (the flights themselves are the study's, not a test's)."""

from __future__ import annotations

import json

import pytest

from swarmsearch.experiments.separation_study import (
    LINKS,
    StudyRun,
    compare,
    fly_one,
    load_runs,
    main,
    table,
)


def run(link: str, seed: int, h: float, d3: float, outcome: str = "CORRAL") -> StudyRun:
    return StudyRun(link, seed, outcome, h, d3, 1.0, 0.5, 100.0, 200.0 + seed)


def test_table_lists_every_run_and_the_worst_per_link():
    runs = [run("loss50-lat2", 0, 22.5, 22.5), run("loss50-lat2", 1, 21.0, 21.0),
            run("cut", 0, 2.0, 22.0, "TIMEOUT")]  # fmt: skip
    text = table(runs)
    assert text.count("| loss50-lat2 |") == 2 and "| cut | 0 | TIMEOUT | 2.00 | 22.00 |" in text
    assert "loss50-lat2: 2 runs, 2 CORRAL; closest horizontal 21.00 m" in text
    assert "target >= 21.86 m" in text and "target >= 11.43 m" in text


def test_compare_reads_out_files(tmp_path):
    before, after = tmp_path / "b.json", tmp_path / "a.json"
    before.write_text(json.dumps([run("cut", 0, 0.5, 0.5).__dict__]))
    after.write_text(json.dumps([run("cut", 0, 3.0, 22.8).__dict__]))
    assert load_runs(after)[0].min_3d_m == 22.8
    row = compare(load_runs(before), load_runs(after)).splitlines()[-1]
    assert row.startswith("| cut | 11.43 | 0.50 / 3.00 | 0.50 / 22.80 |")
    assert main(["--compare", str(before), str(after)]) == 0


def test_unknown_link_is_refused(capsys):
    with pytest.raises(SystemExit):
        main(["--links", "carrier-pigeon"])
    assert "links must be among" in capsys.readouterr().err
    assert set(LINKS) == {"loss50-lat2", "loss90-lat2", "cut"}


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("separation.clearance=fast", "SeparationParams.clearance: expected one of"),
        ("nope.x=1", "unknown block 'nope'"),
        ("clearance", "expected NAME=VALUE"),
    ],
)
def test_a_bad_setting_is_refused_in_one_line_before_anything_flies(capsys, item, message):
    with pytest.raises(SystemExit) as exc:
        main(["--links", "cut", "--seeds", "1", "--set", item])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_fly_one_takes_the_settings():
    # The overrides reach the run: a bad value is refused there, a good one flies.
    from swarmsearch.errors import ParameterError

    with pytest.raises(ParameterError, match="clearance"):
        fly_one("cut", 0, 1.0, {"separation.clearance": "fast"})
    r = fly_one("cut", 0, 2.0, {"separation.clearance": "closing"})
    assert r.link == "cut" and r.min_h_m >= 21.86
