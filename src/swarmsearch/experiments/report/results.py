"""Reading a sweep's ``results.csv``: one :class:`Run` per row, and how each column was read.

The sweep writes one row per run (:mod:`swarmsearch.experiments.sweep`); the report
knows the sweep's columns by name (:data:`PARAMETER_COLUMNS`, :data:`METRIC_COLUMNS`)
and classifies any other column as a parameter or an unknown measure. A missing, empty
or malformed table is a :class:`ReportError`, one line naming the file, the line and
the column.
"""

from __future__ import annotations

import csv
import io
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from swarmsearch import paper
from swarmsearch.errors import InputError
from swarmsearch.experiments.sweep_point import MOTION_METRICS

__all__ = [
    "METRIC_COLUMNS",
    "PAPER_STRATEGY",
    "PARAMETER_COLUMNS",
    "REPLICATE_PARAMS",
    "ReportError",
    "Run",
    "read_results",
]

CORE_COLUMNS = (
    "scenario",
    "scenario_name",
    "strategy",
    "aircraft",
    "speed_mps",
    "speed_fts",
    "sensor",
    "network",
    "seed",
)
"""Parameters the report reads itself: the rest become part of a run's condition."""

PARAMETER_COLUMNS = (
    *CORE_COLUMNS,
    "max_time",
    "fugitive_emerges",
    "loss",
    "fugitive_moves",
    "fugitive_speed",
    "fugitive_rate",
)
"""The parameter columns the report knows by name: the sweep's resolved parameters, and
the spec keys the strategy claims read (message loss, a fugitive who moves)."""

REPLICATE_PARAMS = ("fugitive",)
"""Parameters whose whole-number values are *cases*, replicated like the seeds rather
than conditions: ``fugitive = 3`` hides him in building 3, and a sweep that puts him in
each building in turn (the ``whole-mission`` study) asks for the mean over the
buildings (a fugitive equally likely in each), not one table row per building. Other
values (``"none"``, ``"random"``) stay part of the condition."""

METRIC_COLUMNS = (
    "mapping_time_s",
    "mission_time_s",
    "observed_fraction",
    "recall",
    "precision",
    "mean_iou",
    "outline_mean_iou",
    "split_errors",
    "merge_errors",
    "found_time_s",
    "separation_min_m",
    "separation_commanded_m",
    "separation_time_below_s",
    "comms_bytes",
    "comms_bytes_per_s",
    "terrain_cells_per_update_mean",
    "wall_time_s",
    # further measures the sweep writes (swarmsearch.experiments.sweep.METRICS)
    "sim_time_s",
    "center_error_m_mean",
    "heading_error_deg_mean",
    "buildings_truth",
    "buildings_detected",
    "fugitive_building",
    "found_by",
    "comms_messages",
    "comms_dropped",
    "decode_errors",
    "distance_flown_m_total",
    # a fugitive who moves: the sweep's own list, but for how he was found (a word)
    *(c for c in MOTION_METRICS if c != "fugitive_found_how"),
)
"""The numeric metric columns the report knows by name (empty string = missing)."""

BOOLEAN_METRIC_COLUMNS = ("fugitive_found", "fugitive_running_at_end")
"""Metric columns written ``true``/``false``: read as 1.0/0.0."""

TEXT_METRIC_COLUMNS = ("key", "outcome", "stop_reason", "error", "fugitive_found_how")
REQUIRED_COLUMNS = ("scenario", "aircraft", "seed", "mapping_time_s")

PAPER_STRATEGY = "voronoi"
"""The paper's strategy: a row with no ``strategy`` flew it, and claims (a)-(c) judge it."""


class ReportError(InputError):
    """A missing, empty or malformed ``results.csv``: one line, naming the file.

    ``field`` is where in the file (``"line 2: column seed"``), empty when the problem
    is the whole file.

    >>> str(ReportError("out/results.csv", "line 2: column seed", "expected a whole number"))
    'out/results.csv: line 2: column seed: expected a whole number'
    """


@dataclass(frozen=True)
class Run:
    """One row of ``results.csv``, parsed.

    ``row`` is the file's line number; ``scenario`` what the sweep ran (a built-in name
    or a path) and ``scenario_name`` its display name; ``params`` the other parameter
    columns (name, raw text) sorted by name, which together with the scenario,
    strategy, sensor and network make the run's *condition*; ``metrics`` every numeric
    metric (None when missing); ``found_how`` how a fugitive who moves was found
    (``open``, ``inside``, or empty).
    """

    row: int
    key: str
    scenario: str
    scenario_name: str
    strategy: str
    aircraft: int
    speed_mps: float
    sensor: str
    network: str
    seed: int
    params: tuple[tuple[str, str], ...]
    metrics: dict[str, float | None]
    outcome: str = ""
    stop_reason: str = ""
    error: str = ""
    found_how: str = ""

    @property
    def speed_fts(self) -> float:
        """The commanded speed, ft/s (the paper's unit, the report's axis)."""
        return self.speed_mps / paper.FT_M

    @property
    def speed_key(self) -> float:
        """The speed in ft/s rounded so that float noise never splits a point."""
        return round(self.speed_fts, 6)

    @property
    def case(self) -> tuple[tuple[str, str], ...]:
        """The replicated parameters of this run (:data:`REPLICATE_PARAMS` with a
        whole-number value), as ``(column, value)`` pairs; empty for most sweeps."""
        return tuple((k, v) for k, v in self.params if k in REPLICATE_PARAMS and v.isdigit())

    @property
    def setting(self) -> tuple[tuple[str, str], ...]:
        """The condition's parameters: :attr:`params` without the :attr:`case`."""
        case = self.case
        return tuple(p for p in self.params if p not in case) if case else self.params

    @property
    def condition(self) -> tuple:
        """Everything but speed, team size, seed and case: one panel of the figures."""
        return (self.scenario, self.strategy, self.sensor, self.network, self.setting)

    @property
    def found_while_mapping(self) -> bool:
        """Whether the run found the fugitive before mapping was over (searching while
        mapping): no mapping time and no detection, but a find time."""
        return (
            self.get("mapping_time_s") is None
            and self.get("recall") is None
            and self.get("found_time_s") is not None
        )

    @property
    def failed(self) -> bool:
        """Whether the run ended in an error (its ``error`` cell is not empty)."""
        return bool(self.error)

    @property
    def commanded_separation_m(self) -> float:
        """The separation the run commanded, m (the paper's 75 ft when not recorded)."""
        c = self.get("separation_commanded_m")
        return paper.SEPARATION_M if c is None else c

    def get(self, name: str) -> float | None:
        """The metric ``name``, or None when the run does not report it."""
        return self.metrics.get(name)

    def param(self, name: str) -> str | None:
        """The parameter column ``name`` as written (None when absent or empty)."""
        value = dict(self.params).get(name)
        return value or None


Where = tuple[str, str]
"""(file, field) of a cell, for a :class:`ReportError` about it."""


def _number(text: str, *, where: Where) -> float | None:
    t = text.strip()
    if t == "" or t.lower() in ("none", "null", "nan"):
        return None
    try:
        value = float(t)
    except ValueError:
        raise ReportError(*where, f"expected a number, got {text!r}") from None
    return value if math.isfinite(value) else None


def _whole(text: str, *, where: Where) -> int:
    value = _number(text, where=where)
    if value is None or value != int(value):
        raise ReportError(*where, f"expected a whole number, got {text!r}")
    return int(value)


def read_results(path: str | Path) -> tuple[list[Run], dict[str, list[str]]]:
    """Parse a sweep's ``results.csv``.

    Parameters
    ----------
    path : path-like
        The CSV file (a header row, then one row per run).

    Returns
    -------
    runs : list of Run
        Every row, failed ones included (``Run.failed``).
    columns : dict
        ``{"parameters": [...], "metrics": [...], "ignored": [...]}``: how the
        columns were read. An unknown column is a parameter, unless its values
        differ between the seeds of runs that share every known parameter (then it
        is a metric the report does not know, e.g. a new counter).

    Raises
    ------
    ReportError
        The file is missing, empty, has no runs, lacks a required column, or holds a
        value of the wrong kind (the message names the row and the column).
    """
    path = Path(path)
    header, records = _read_table(path)
    known = set(PARAMETER_COLUMNS) | set(METRIC_COLUMNS) | set(TEXT_METRIC_COLUMNS)
    unknown = [h for h in header if h not in known]
    extra_params, extra_metrics = _classify_unknown(records, unknown)
    condition_params = sorted(
        [c for c in PARAMETER_COLUMNS if c in header and c not in CORE_COLUMNS] + extra_params
    )
    runs = [
        _parse_run(str(path), i, rec, metric_columns=(*METRIC_COLUMNS, *extra_metrics),
                   condition_params=condition_params)
        for i, rec in records
    ]  # fmt: skip
    columns = {
        "parameters": [h for h in header if h in PARAMETER_COLUMNS or h in extra_params],
        "metrics": [h for h in header if h in METRIC_COLUMNS or h in extra_metrics],
        "ignored": [h for h in header if h in TEXT_METRIC_COLUMNS],
    }
    return runs, columns


def _read_table(path: Path) -> tuple[list[str], list[tuple[int, dict[str, str]]]]:
    """The header and the non-blank rows as (line number, {column: text}), checked."""
    file = str(path)
    if not path.is_file():
        raise ReportError(file, "", "no such file (expected a sweep's results.csv)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportError(file, "", f"cannot read ({exc})") from None
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader, None)
        rows = list(reader)
    except csv.Error as exc:
        raise ReportError(file, "", f"not a CSV file ({exc})") from None
    if not header or not any(h.strip() for h in header):
        raise ReportError(file, "", "empty (expected a header row and one row per run)")
    header = [h.strip() for h in header]
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise ReportError(file, "", f"duplicate column(s) {', '.join(dup)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if "speed_mps" not in header and "speed_fts" not in header:
        missing.append("speed_mps or speed_fts")
    if missing:
        raise ReportError(file, "", f"missing column(s) {', '.join(missing)}")
    rows = [r for r in rows if any(v.strip() for v in r)]
    if not rows:
        raise ReportError(file, "", "no runs (only a header)")
    records = []
    for i, values in enumerate(rows, start=2):
        if len(values) != len(header):
            raise ReportError(
                file, f"line {i}", f"expected {len(header)} fields, got {len(values)}"
            )
        records.append((i, dict(zip(header, values, strict=True))))
    return header, records


def _parse_run(
    file: str,
    i: int,
    rec: dict[str, str],
    *,
    metric_columns: tuple[str, ...],
    condition_params: list[str],
) -> Run:
    """Line ``i`` of the table as a :class:`Run` (a cell of the wrong kind raises)."""
    error = rec.get("error", "").strip()

    def where(col: str) -> Where:
        return file, f"line {i}: column {col}"

    aircraft = _whole(rec["aircraft"], where=where("aircraft"))
    if aircraft < 1:
        raise ReportError(*where("aircraft"), f"expected at least 1, got {aircraft}")
    seed = _whole(rec["seed"], where=where("seed"))
    speed = _number(rec.get("speed_mps", ""), where=where("speed_mps"))
    if speed is None:
        fts = _number(rec.get("speed_fts", ""), where=where("speed_fts"))
        speed = None if fts is None else fts * paper.FT_M
    if speed is None or speed <= 0:
        raise ReportError(*where("speed_mps"), "expected a positive speed")
    metrics: dict[str, float | None] = {}
    for col in metric_columns:
        text = rec.get(col, "")
        if col in BOOLEAN_METRIC_COLUMNS and text.strip().lower() in ("true", "false"):
            metrics[col] = 1.0 if text.strip().lower() == "true" else 0.0
            continue
        try:
            metrics[col] = _number(text, where=where(col))
        except ReportError:
            # A failed run's leftovers, or a measure the report does not know,
            # need not be numbers.
            if not error and col in METRIC_COLUMNS:
                raise
            metrics[col] = None
    source = rec["scenario"].strip()
    name = rec.get("scenario_name", "").strip()
    if not name:
        name = Path(source).stem if source.endswith(".toml") else source
    return Run(
        row=i,
        key=rec.get("key", "").strip(),
        scenario=source,
        scenario_name=name,
        strategy=rec.get("strategy", "").strip() or PAPER_STRATEGY,
        aircraft=aircraft,
        speed_mps=speed,
        sensor=rec.get("sensor", "").strip(),
        network=rec.get("network", "").strip(),
        seed=seed,
        params=tuple((c, rec[c].strip()) for c in condition_params),
        metrics=metrics,
        outcome=rec.get("outcome", "").strip(),
        stop_reason=rec.get("stop_reason", "").strip(),
        error=error,
        found_how=rec.get("fugitive_found_how", "").strip(),
    )


def _classify_unknown(
    records: list[tuple[int, dict[str, str]]], unknown: list[str]
) -> tuple[list[str], list[str]]:
    """Split unknown columns into parameters (crossed with the seeds) and metrics.

    A grid parameter takes the same set of values for every seed of a point (the
    sweep crosses it with the seeds); a measured quantity differs from seed to seed.
    With one seed per point nothing tells them apart, and the column is a parameter.
    """
    groups: dict[tuple, dict[str, list[dict[str, str]]]] = defaultdict(lambda: defaultdict(list))
    for _, rec in records:
        point = tuple(rec.get(c, "").strip() for c in PARAMETER_COLUMNS if c != "seed")
        groups[point][rec.get("seed", "").strip()].append(rec)
    params, metrics = [], []
    for col in unknown:
        crossed = True
        for by_seed in groups.values():
            sets = {frozenset(r[col].strip() for r in rs) for rs in by_seed.values()}
            if len(sets) > 1:
                crossed = False
                break
        (params if crossed else metrics).append(col)
    return params, metrics
