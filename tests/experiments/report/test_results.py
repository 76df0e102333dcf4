"""Reading results.csv: how columns are classified, and one-line errors for a bad table."""

import numpy as np
import pytest

from swarmsearch.errors import InputError
from swarmsearch.experiments.report import Analysis, ReportError, read_results, write_report

from .sweeps import COLUMNS, make_rows, write_csv


def test_unknown_columns_are_parameters_unless_they_vary_with_the_seed(tmp_path):
    rng = np.random.default_rng(3)
    rows = []
    for standoff in (5.0, 9.0):
        for r in make_rows(strategies=("voronoi",), aircraft=(1,), seeds=2):
            rows.append(r | {"search.standoff_m": standoff, "gadgets": rng.random()})
    folder = write_csv(tmp_path, rows, [*COLUMNS, "search.standoff_m", "gadgets"])
    runs, columns = read_results(folder / "results.csv")
    assert "search.standoff_m" in columns["parameters"]
    assert "gadgets" in columns["metrics"]
    an = Analysis(runs, columns, sweep_dir=folder, n_boot=50, seed=0)
    assert len(an.conditions) == 2
    assert {an.label(c) for c in an.conditions} == {
        "voronoi, search.standoff_m=5.0",
        "voronoi, search.standoff_m=9.0",
    }


def test_a_run_reads_its_speed_condition_and_metrics(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(2,), seeds=1, speeds=(10,))
    rows[0]["separation_commanded_m"] = ""
    runs, _ = read_results(write_csv(tmp_path, rows) / "results.csv")
    (r,) = runs
    assert r.speed_fts == pytest.approx(10.0) and r.speed_key == 10.0
    assert r.condition == ("mckenna", "voronoi", "laser", "ethernet-11mbps", ())
    assert r.get("comms_bytes_per_s") == 1800.0 and r.get("no such metric") is None
    assert r.commanded_separation_m == pytest.approx(22.86)  # the paper's 75 ft, by default
    assert not r.failed and r.row == 2


@pytest.mark.parametrize(
    "content, fragment",
    [
        (None, "no such file"),
        ("", "empty"),
        (",".join(COLUMNS) + "\n", "no runs"),
        ("scenario,aircraft,seed\nmckenna,1,0\n", "missing column(s) mapping_time_s"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,0,5,fast\n",
         "line 2: column mapping_time_s: expected a number, got 'fast'"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,one,0,5,10\n",
         "column aircraft"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,0,5\n",
         "line 2: expected 5 fields, got 4"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,0,-5,10\n",
         "positive speed"),
    ],
)  # fmt: skip
def test_a_bad_table_gives_a_one_line_error(tmp_path, content, fragment):
    if content is not None:
        (tmp_path / "results.csv").write_text(content)
    with pytest.raises(ReportError, match=None) as err:
        write_report(tmp_path)
    message = str(err.value)
    assert fragment in message and "\n" not in message
    assert "results.csv" in message


def test_a_report_error_is_an_input_error_naming_the_file_and_the_cell(tmp_path):
    path = tmp_path / "results.csv"
    path.write_text("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,x,5,10\n")
    with pytest.raises(InputError) as err:
        read_results(path)
    assert isinstance(err.value, ReportError)
    assert err.value.file == str(path) and err.value.field == "line 2: column seed"
    assert str(err.value) == f"{path}: line 2: column seed: expected a number, got 'x'"
