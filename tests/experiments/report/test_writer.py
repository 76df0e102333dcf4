"""write_report: the files it writes, reproducibly, the same as before the package split."""

import csv
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import swarmsearch
from swarmsearch.experiments.bounds import lower_bound
from swarmsearch.experiments.report import FIGURES, write_report
from swarmsearch.experiments.report.writer import drawable_figures
from swarmsearch.paper import FT_M
from swarmsearch.world import load_scenario

from .sweeps import analyse, make_rows, write_csv

GOLDEN = Path(__file__).parent / "data" / "golden"


def test_every_run_gets_its_lower_bound_and_efficiency(report):
    folder, _, summary = report
    with open(folder / "report" / "bounds.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary["runs"] == 72
    b = lower_bound(load_scenario("mckenna"), speed_mps=5 * FT_M, n_aircraft=2, sensor="laser")
    row = next(r for r in rows if r["aircraft"] == "2" and float(r["speed_fts"]) == 5)
    assert float(row["bound_s"]) == pytest.approx(b.bound_s, rel=1e-5)
    eff = float(row["efficiency"])
    assert eff == pytest.approx(b.bound_s / float(row["mapping_time_s"]), rel=1e-4)
    sf = float(row["scale_free_time"])
    assert sf == pytest.approx(float(row["mapping_time_s"]) / b.sweep_s, rel=1e-4)
    assert summary["efficiency"]["above_1"] == 0


def test_the_report_is_reproducible(report, tmp_path):
    folder, path, summary = report
    again = write_report(folder, out_dir=tmp_path / "again")
    assert json.loads((again.parent / "summary.json").read_text()) == summary
    assert again.read_text() == path.read_text()


def test_the_files_are_those_of_the_single_module_report(tmp_path):
    # data/golden holds a sweep with two strategies, a failed run, an unfinished run, an
    # imperfect detection, a close pass and a scenario that cannot be loaded, and the
    # report.md, summary.json and bounds.csv that report.py wrote for it before it became
    # a package (main 034324b, n_boot=100), but for three additions of 2026-12-24: the
    # rule of claim (d) leaves out runs that found him while mapping, the "Building
    # detection" table, and claim (s8)'s combination names the search path. The
    # folder's name is in the title.
    folder = tmp_path / "golden"
    folder.mkdir()
    shutil.copy(GOLDEN / "results.csv", folder)
    # Byte for byte but for the last bits of a float: numpy's sums round differently
    # from release to release and machine to machine (summary.json's bootstrap
    # intervals moved by ~1e-15 relative with numpy 2.4.6); report.md rounds them.
    path = write_report(folder, n_boot=100)
    assert (path.parent / "report.md").read_text() == (GOLDEN / "report.md").read_text()
    _assert_same_up_to_rounding(
        json.loads((path.parent / "summary.json").read_text()),
        json.loads((GOLDEN / "summary.json").read_text()),
    )
    with open(path.parent / "bounds.csv") as f, open(GOLDEN / "bounds.csv") as g:
        got, want = list(csv.reader(f)), list(csv.reader(g))
    assert got[0] == want[0] and len(got) == len(want)
    for a, b in zip(got[1:], want[1:], strict=True):
        _assert_same_up_to_rounding([_number(x) for x in a], [_number(x) for x in b])


def _number(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def _assert_same_up_to_rounding(got, want, where: str = "") -> None:
    """Equal documents, floats equal to 1e-9 relative (the libraries' rounding)."""
    assert type(got) is type(want), where
    if isinstance(want, dict):
        assert got.keys() == want.keys(), where
        for k in want:
            _assert_same_up_to_rounding(got[k], want[k], f"{where}/{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), where
        for i, (a, b) in enumerate(zip(got, want, strict=True)):
            _assert_same_up_to_rounding(a, b, f"{where}[{i}]")
    elif isinstance(want, float) and not math.isnan(want):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), where
    else:
        assert got == want or (got != got and want != want), where


def test_one_aircraft_count_and_one_strategy_are_not_measured(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(1,))
    folder = write_csv(tmp_path, rows)
    path = write_report(folder, n_boot=200)
    summary = json.loads((path.parent / "summary.json").read_text())
    got = {c["name"][:3]: c["verdict"] for c in summary["claims"]}
    assert got["(c)"] == got["(e)"] == "not measured in this sweep"
    assert got["(a)"] == "shown"
    assert not (path.parent / "separation.png").exists()
    assert not (path.parent / "baselines.png").exists()
    md = path.read_text()
    assert "Only one strategy (voronoi)" in md
    assert "separation.png" not in md and "Closest approach" in md


def test_the_drawable_figures_follow_the_data(tmp_path):
    full = analyse(write_csv(tmp_path / "full", make_rows(seeds=2)), n_boot=50)
    # every figure but the moving fugitive's: nobody in this sweep moves
    assert drawable_figures(full) == [f for f in FIGURES if f != "fugitive_speed"]
    one = make_rows(strategies=("voronoi",), aircraft=(1,), seeds=2, speeds=(10, 20))
    got = drawable_figures(analyse(write_csv(tmp_path / "one", one), n_boot=50))
    assert got == ["mapping_time", "mission_time", "comms", "bounds", "scale_free"]


def test_without_figures_the_text_is_the_same_but_for_the_captions(report, tmp_path):
    folder, path, _ = report
    bare = write_report(folder, out_dir=tmp_path / "bare", figures=False)
    assert not list(bare.parent.glob("*.png"))
    drawn, plain = path.read_text().splitlines(), bare.read_text().splitlines()
    assert len(drawn) == len(plain)
    changed = [(a, b) for a, b in zip(drawn, plain, strict=True) if a != b]
    assert len(changed) == len(FIGURES) - 1  # all but fugitive_speed (nobody moves)
    for a, b in changed:
        assert a.startswith("![") and b.startswith("*") and b.endswith(": not drawn.*")
    assert (bare.parent / "summary.json").read_text() == (path.parent / "summary.json").read_text()


def test_without_figures_no_plotting_is_imported(tmp_path):
    # (world/ still imports matplotlib.path for its polygons; the plotting is what stays out)
    folder = write_csv(tmp_path, make_rows(strategies=("voronoi",), aircraft=(1,), seeds=2))
    code = (
        "import sys; from swarmsearch.experiments.report import write_report; "
        f"write_report({str(folder)!r}, n_boot=20, figures=False); "
        "print(sorted(m for m in ('swarmsearch.viz', 'matplotlib.figure', 'matplotlib.pyplot') "
        "if m in sys.modules))"
    )
    env = os.environ | {"PYTHONPATH": str(Path(swarmsearch.__file__).parents[1])}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "[]"
    assert (folder / "report" / "report.md").is_file()
    assert not (folder / "report" / "mapping_time.png").exists()
