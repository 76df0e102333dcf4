"""The sweep's table: column order and cells of results.csv.

Reading the run files back (collect_rows) is tested on a real sweep's output in
test_sweep.py.
"""

from swarmsearch.experiments.sweep_table import results_columns, write_results_csv


def test_results_columns_and_cells(tmp_path):
    rows = [
        {"key": "b", "seed": 1, "zeta": 2, "outcome": "LOITER", "mapping_time_s": 0.1, "error": ""},
        {"key": "a", "seed": 0, "alpha.x": True, "outcome": "", "recall": None, "error": "E: x"},
    ]
    cols = results_columns(rows, params=["alpha.x", "zeta"])
    assert cols == [
        "key",
        "alpha.x",
        "seed",
        "zeta",
        "outcome",
        "mapping_time_s",
        "recall",
        "error",
    ]
    path = write_results_csv(rows, tmp_path / "t.csv", params=["alpha.x", "zeta"])
    lines = path.read_text().splitlines()
    assert lines[1] == "b,,1,2,LOITER,0.1,,"
    assert lines[2] == "a,true,0,,,,,E: x"
    assert results_columns([]) == []
