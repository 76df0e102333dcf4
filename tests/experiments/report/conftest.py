"""The report of a default synthetic sweep, written once for the report's tests."""

import json

import pytest

from .sweeps import make_rows, write_csv


@pytest.fixture(scope="session")
def report(tmp_path_factory):
    """(sweep folder, path of report.md, summary.json) of the default synthetic sweep."""
    folder = write_csv(tmp_path_factory.mktemp("sweep"), make_rows())
    from swarmsearch.experiments.report import write_report

    path = write_report(folder)
    return folder, path, json.loads((path.parent / "summary.json").read_text())
