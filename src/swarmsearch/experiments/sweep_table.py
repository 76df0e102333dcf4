"""The table of a sweep: run files in, rows in point order, ``results.csv`` out.

``OUT/runs/<key>.json`` holds one run's row (and its ``result.json`` document or
traceback); :func:`collect_rows` reads the rows of a spec's points back in point
order, skipping a missing or unusable file (then the run is redone), and
:func:`write_results_csv` writes them as ``OUT/results.csv`` in the column order of
:func:`results_columns`. The rows come from
:func:`swarmsearch.experiments.sweep_point.run_point`; the session that runs them and
writes the files is :mod:`swarmsearch.experiments.sweep`.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from swarmsearch.experiments.spec import Spec, canonical_json, point_key
from swarmsearch.experiments.sweep_point import METRICS, MOTION_METRICS, RESOLVED_PARAMETERS
from swarmsearch.fileio import atomic_write_text

__all__ = ["RESULTS_CSV", "RUNS_DIR", "collect_rows", "results_columns", "write_results_csv"]

RUNS_DIR = "runs"
RESULTS_CSV = "results.csv"

_RECORD_ONLY = ("result", "traceback")  # in a run file, not in the row


def results_columns(rows: Sequence[Mapping[str, Any]], params: Sequence[str] = ()) -> list[str]:
    """Column order: ``key``, parameters sorted, :data:`METRICS`, :data:`MOTION_METRICS`,
    others sorted, ``error``.

    ``params`` names the parameter columns beyond :data:`RESOLVED_PARAMETERS` (the
    spec's keys); a column only appears if some row has it.

    >>> results_columns([{"key": "k", "seed": 0, "outcome": "LOITER", "error": ""}])
    ['key', 'seed', 'outcome', 'error']
    """
    present = set().union(*(r.keys() for r in rows)) - set(_RECORD_ONLY) if rows else set()
    param_set = (set(RESOLVED_PARAMETERS) | set(params)) & present
    metrics = [m for m in (*METRICS, *MOTION_METRICS) if m in present]
    fixed = {"key", "error"} | param_set | set(metrics)
    head = ["key"] if "key" in present else []
    tail = ["error"] if "error" in present else []
    return head + sorted(param_set) + metrics + sorted(present - fixed) + tail


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | dict):
        return canonical_json(value)
    return str(value)


def write_results_csv(
    rows: Sequence[Mapping[str, Any]], path: str | Path, *, params: Sequence[str] = ()
) -> Path:
    """Write rows as CSV atomically (columns: :func:`results_columns`); returns the path.

    Floats are written in Python's shortest round-trip form, None as an empty cell.
    """
    columns = results_columns(rows, params)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return atomic_write_text(path, buf.getvalue())


def _read_row(path: Path, key: str) -> dict[str, Any] | None:
    """A run file's row, or None if it is missing or unusable (then the run is redone)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("key") != key or not isinstance(doc.get("error"), str):
        return None
    return {k: v for k, v in doc.items() if k not in _RECORD_ONLY}


def collect_rows(spec: Spec, out: str | Path) -> list[dict[str, Any]]:
    """The rows of every point of ``spec`` that has a run file in ``out``, in point order."""
    runs = Path(out) / RUNS_DIR
    rows = []
    for point in spec.points():
        key = point_key(point)
        row = _read_row(runs / f"{key}.json", key)
        if row is not None:
            rows.append(row)
    return rows
