"""report.md: every section, the failed runs, and figures embedded or explained."""

import json
from pathlib import Path

from swarmsearch.experiments.report import write_report
from swarmsearch.experiments.report.markdown import Figures

from .sweeps import COLUMNS, make_rows, write_csv

SECTIONS = (
    "## Claims", "## Strategy claims", "## A fugitive who moves: found against his speed",
    "## Mapping time against speed", "## Quadratic fit and the optimum speed",
    "## Two aircraft against one", "## Mission time and time to find the fugitive",
    "## Building detection", "## Separation", "## Communication", "## Lower bound and efficiency",
    "## Scale-independent measure", "## Baselines", "## Failed runs",
)  # fmt: skip


def test_every_section_is_written_and_the_figures_embedded(report):
    _, path, _ = report
    md = path.read_text()
    for section in SECTIONS:
        assert section in md, section
    assert "Only one scenario (mckenna)" in md
    assert "![" in md and "(mapping_time.png)" in md


def test_the_sections_come_in_the_report_order(report):
    _, path, _ = report
    heads = [line for line in path.read_text().splitlines() if line.startswith("## ")]
    assert heads == [*SECTIONS, "## Columns"]


def test_failed_runs_are_listed_and_left_out(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(1,), seeds=2)
    bad = dict(rows[0], key="deadbeef", seed=9, mapping_time_s="", mission_time_s="oops",
               error="RuntimeError: the solver diverged\nTraceback ...")  # fmt: skip
    folder = write_csv(tmp_path, [*rows, bad])
    path = write_report(folder, n_boot=100)
    md = path.read_text()
    failed = md.split("## Failed runs")[1]
    assert "deadbeef" in failed and "RuntimeError: the solver diverged" in failed
    assert "Traceback" not in failed
    summary = json.loads((path.parent / "summary.json").read_text())
    assert summary["runs"] == len(rows) + 1 and summary["failed"] == 1
    assert 9 not in summary["seeds"]


def test_a_figure_is_embedded_not_drawn_or_not_measured():
    figures = Figures({"fit": Path("/out/fit.png")}, drawable=["fit", "optimum"])
    assert figures.embed("fit", "The fit") == ["![The fit](fit.png)", ""]
    assert figures.embed("optimum", "The optimum") == ["*The optimum: not drawn.*", ""]
    assert figures.embed("baselines", "Baselines") == [
        "*Baselines: not measured in this sweep.*",
        "",
    ]


def test_a_sweep_stopped_once_mapped_says_so_instead_of_mission_times(tmp_path):
    rows = [
        dict(r, outcome="MAPPED", stop_reason="mapped", mission_time_s=r["mapping_time_s"])
        for r in make_rows(strategies=("voronoi",), seeds=2)
    ]
    path = write_report(write_csv(tmp_path, rows), n_boot=100)
    md = path.read_text()
    section = md.split("## Mission time and time to find the fugitive")[1].split("## ")[0]
    assert 'stopped once mapped (`until = "mapped"`)' in section
    assert "mission_time.png" not in md and not (path.parent / "mission_time.png").exists()
    assert "(a) mapping time roughly quadratic" in md.split("## Claims")[1]


def test_the_detection_table_gives_the_mean_and_the_worst_run(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(2,), speeds=(20,), seeds=3)
    for r, (rec, oi, split, merge) in zip(
        rows, [(1.0, 0.9, 0, 0), (0.8, 0.7, 1, 2), (0.9, 0.8, 0, 1)], strict=True
    ):
        r.update(recall=rec, outline_mean_iou=oi, split_errors=split, merge_errors=merge)
    cols = [*COLUMNS, "outline_mean_iou", "split_errors", "merge_errors"]
    md = write_report(write_csv(tmp_path, rows, cols), n_boot=50).read_text()
    table = md.split("## Building detection")[1].split("## ")[0]
    row = next(line for line in table.splitlines() if line.startswith("| voronoi"))
    # recall mean 0.90, worst 0.80; outline IoU 0.80 (0.70); the most errors in a run.
    assert "| 3/3 | 0.90 (0.80) | 1.00 (1.00) | 0.80 (0.80) | 0.80 (0.70) | 0.3 (1.0) |" in row
    assert row.endswith("| 1.0 (2.0) |")


def test_without_a_detection_the_table_says_not_measured(tmp_path):
    rows = [dict(r, recall="", precision="", mean_iou="") for r in make_rows(seeds=2)]
    md = write_report(write_csv(tmp_path, rows), n_boot=50).read_text()
    section = md.split("## Building detection")[1].split("## ")[0]
    assert "Not measured in this sweep: no run reports a detection." in section
