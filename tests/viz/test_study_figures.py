"""The sweep report's nine figures: each drawn when the data hold it, as a PNG."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from matplotlib.figure import Figure

import swarmsearch
from swarmsearch.experiments.report import FIGURES, write_report
from swarmsearch.viz.study_figures import FIGURE_MAKERS, write_study_figures

from ..experiments.report.sweeps import PNG, analyse, make_rows, write_csv


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A default synthetic sweep (two strategies, one and two aircraft) and its report."""
    folder = write_csv(tmp_path_factory.mktemp("sweep"), make_rows())
    return folder, write_report(folder)


def test_every_promised_figure_is_written(sweep):
    folder, path = sweep
    assert path == folder / "report" / "report.md"
    for name in (
        "mapping_time", "fit", "optimum", "mission_time", "separation", "comms",
        "bounds", "scale_free", "baselines",
    ):  # fmt: skip
        png = folder / "report" / f"{name}.png"
        assert png.read_bytes()[:8] == PNG, name


def test_the_makers_are_the_report_figures_in_order():
    assert tuple(FIGURE_MAKERS) == FIGURES


def test_only_the_figures_asked_for_are_drawn(tmp_path):
    an = analyse(write_csv(tmp_path / "sweep", make_rows(seeds=2)), n_boot=50)
    written = write_study_figures(an, tmp_path / "out", ["comms", "fit"])
    assert list(written) == ["fit", "comms"]  # the report's order, not the caller's
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["comms.png", "fit.png"]
    with pytest.raises(KeyError, match="no such report figure: maps"):
        write_study_figures(an, tmp_path / "out", ["maps"])


def test_each_figure_has_its_panels_and_labels(tmp_path):
    an = analyse(write_csv(tmp_path, make_rows(seeds=2)), n_boot=50)
    figs = {name: make(an) for name, make in FIGURE_MAKERS.items()}
    assert all(isinstance(f, Figure) for f in figs.values())
    visible = {name: [ax for ax in f.axes if ax.get_visible()] for name, f in figs.items()}
    assert len(visible["mapping_time"]) == 2  # one panel per condition (two strategies)
    assert len(visible["fit"]) == 4  # one per series with a quadratic
    assert len(visible["baselines"]) == 2  # one per team size
    assert visible["mapping_time"][0].get_xlabel() == "commanded speed, ft/s"
    labels = [t.get_text() for t in visible["optimum"][0].get_yticklabels()]
    assert labels == [an.fits[k]["series"] for k in an.fits]


def test_drawing_the_figures_leaves_the_backend_alone(tmp_path):
    # The figures use matplotlib's object-oriented API and render PNG with Agg whatever
    # the backend: a program that chose another backend keeps it.
    folder = write_csv(tmp_path, make_rows(strategies=("voronoi",), seeds=2))
    code = (
        "import matplotlib; matplotlib.use('pdf'); "
        "from swarmsearch.experiments.report import write_report; "
        f"write_report({str(folder)!r}, n_boot=20); "
        "print(matplotlib.get_backend())"
    )
    env = os.environ | {"PYTHONPATH": str(Path(swarmsearch.__file__).parents[1])}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "pdf"
    assert (folder / "report" / "separation.png").read_bytes()[:8] == PNG


def test_a_legend_of_too_many_series_becomes_a_note():
    from swarmsearch.viz.study_figures import MAX_LEGEND, _legend

    fig = Figure()
    few, many = fig.subplots(1, 2)
    for ax, n in ((few, MAX_LEGEND), (many, MAX_LEGEND + 1)):
        for i in range(n):  # a band and its points per series: one name each
            ax.plot([0, 1], [i, i], label=f"series {i}")
            ax.plot([0.5], [i], "o", label=f"series {i}")
        _legend(ax, fontsize=7)
    assert few.get_legend() is not None and len(few.get_legend().get_texts()) == 2 * MAX_LEGEND
    assert many.get_legend() is None
    assert [t.get_text() for t in many.texts] == [
        f"{MAX_LEGEND + 1} series: named in the report's tables"
    ]
