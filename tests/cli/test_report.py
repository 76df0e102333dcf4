"""``swarmsearch report``: where it says the report is, and one line for bad input."""

import argparse

import pytest

from swarmsearch.cli.report import add_parser, run

from ..experiments.report.sweeps import PNG, make_rows, write_csv


def _cli(argv):
    parser = argparse.ArgumentParser(prog="swarmsearch")
    add_parser(parser.add_subparsers(dest="command"))
    return run(parser.parse_args(argv))


def test_cli_writes_the_report_and_says_where(tmp_path, capsys):
    folder = write_csv(tmp_path / "sweep", make_rows(strategies=("voronoi",), seeds=2))
    out = tmp_path / "elsewhere"
    assert _cli(["report", str(folder), "--out", str(out), "--bootstrap", "100"]) == 0
    text = capsys.readouterr().out
    assert str(out / "report.md") in text and "(b) optimum" in text
    # the strategy claims too; one strategy: nothing to compare
    assert "(s1) best coordinated strategy" in text and "(s7) a fugitive who moves" in text
    assert "(s6) separation kept by every strategy in every run: shown" in text
    assert (out / "mapping_time.png").read_bytes()[:8] == PNG


@pytest.mark.parametrize("make", ["missing", "empty", "malformed", "nofolder", "csv-named"])
def test_cli_bad_input_is_one_line_on_stderr_with_status_2(tmp_path, capsys, make):
    folder = tmp_path / "sweep"
    if make != "nofolder":
        folder.mkdir()
    if make == "empty":
        (folder / "results.csv").write_text("")
    elif make in ("malformed", "csv-named"):
        (folder / "results.csv").write_text("scenario,aircraft\nmckenna,1\n")
    target = folder / "results.csv" if make == "csv-named" else folder
    assert _cli(["report", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swarmsearch: error: ") and err.count("\n") == 1
    if make in ("malformed", "csv-named"):
        assert "missing column(s)" in err
