"""Sweeps: every point of a spec run on Dask, one result file per run, one table at the end.

::

    from swarmsearch.experiments.spec import load_spec
    from swarmsearch.experiments.sweep import run_sweep
    summary = run_sweep(load_spec("paper-table1"), "out/sweep-paper-table1", workers=2)

Layout of the output folder ``OUT``:

``OUT/runs/<key>.json``
    One file per run, named by :func:`~swarmsearch.experiments.spec.point_key`, written
    atomically by the sweep's client as each run finishes: the flat row
    (:func:`~swarmsearch.experiments.sweep_point.run_point`) at the top level, plus
    ``"result"``, the run's whole ``result.json`` document
    (:meth:`~swarmsearch.sim.simulation.RunResult.to_dict`, about 10-40 kB), or, for a
    run that raised, ``"traceback"``.
``OUT/results.csv``
    Every run of the spec that has a file, in the spec's point order: ``key``, the
    parameter columns (sorted), the metrics (:data:`METRICS`, in that order), any other
    column, then ``error``. Empty cell: no value (a failed run, an unfinished mapping).
``OUT/spec.toml``
    A copy of the spec file.
``OUT/sweep.json``
    The last session: the spec's name and digest, counts, wall time, workers.

Resuming: a point whose run file exists is not run again, so a sweep that was killed
picks up where it stopped and nothing finished is lost. A point that FAILED (its row
has a non-empty ``error``) is retried by the next sweep unless ``retry_failed=False``:
a failure is usually an environment problem fixed since (a missing module, memory), and
a deterministic failure costs one run to confirm. A run file that cannot be read is
run again. Determinism (same point, same result, bit for bit) makes a resumed table
equal to an uninterrupted one, except the ``wall_time_s`` column.

Workers: a :class:`~dask.distributed.LocalCluster` of worker processes (one thread
each; simulations are CPU-bound Python) or an existing cluster by scheduler address.
Workers need swarmsearch installed and, for a scenario given by path, the same file
at the same absolute path (a shared file system). Results travel back to the client,
so only the client writes to ``OUT``.

This module holds the session (:func:`run_sweep`, :func:`sweep_status`, the Dask
client and the summary); one run is :mod:`swarmsearch.experiments.sweep_point`, the
run files and the table :mod:`swarmsearch.experiments.sweep_table`. Their public names
are re-exported here.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import signal
import sys
import threading
import time
import traceback
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from swarmsearch.experiments.spec import Spec, canonical_json, point_key

# One run and the table live in their own modules since issue #10; their public names
# are re-exported here so that ``from swarmsearch.experiments.sweep import run_point``
# keeps working. The underscored ones are the session's own helpers from them.
from swarmsearch.experiments.sweep_point import (
    METRICS,
    RESOLVED_PARAMETERS,
    _one_line,
    _speeds,
    run_point,
)
from swarmsearch.experiments.sweep_table import (
    _RECORD_ONLY,
    RESULTS_CSV,
    RUNS_DIR,
    _read_row,
    collect_rows,
    results_columns,
    write_results_csv,
)
from swarmsearch.fileio import atomic_write_text, plain_json, write_json
from swarmsearch.sim.progress import Ticker, is_terminal

__all__ = [
    "METRICS",
    "RESOLVED_PARAMETERS",
    "SweepError",
    "SweepInterrupted",
    "SweepSummary",
    "collect_rows",
    "default_out",
    "default_workers",
    "results_columns",
    "run_point",
    "run_sweep",
    "sweep_status",
    "write_results_csv",
]


SPEC_COPY = "spec.toml"
SWEEP_JSON = "sweep.json"


class SweepError(Exception):
    """A sweep cannot start (an unreachable scheduler, an unusable output folder)."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a sweep; what finished was written. ``summary``: the session."""

    def __init__(self, summary: SweepSummary) -> None:
        super().__init__(f"sweep {summary.name} interrupted")
        self.summary = summary


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep session did (the content of ``sweep.json``).

    Attributes
    ----------
    points : int
        Runs in the spec.
    done, failed, remaining : int
        Runs with a successful result, with a recorded error, and with no file, now.
    ran, skipped : int
        Runs executed in this session, and runs left as they were (already done, or
        failed with ``retry_failed=False``).
    interrupted : bool
        Stopped early by Ctrl-C (what finished is kept).
    wall_time_s : float
        This session's wall time, seconds.
    workers : int
        Dask workers at the start (0 when nothing had to run).
    """

    name: str
    spec_digest: str
    out: str
    points: int
    done: int
    failed: int
    remaining: int
    ran: int
    skipped: int
    interrupted: bool
    retry_failed: bool
    wall_time_s: float
    workers: int
    scheduler: str
    started_utc: str
    versions: dict[str, str]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# -- the sweep ---------------------------------------------------------------------------


def default_out(spec: Spec) -> Path:
    """``out/sweep-<spec name>``."""
    return Path("out") / f"sweep-{spec.name}"


def default_workers() -> int:
    """Worker processes of the local cluster by default: min(2, CPU count)."""
    return max(1, min(2, os.cpu_count() or 1))


@contextmanager
def _client(
    workers: int | None, scheduler: str | None, client: Any, connect_timeout_s: float
) -> Iterator[tuple[Any, str]]:
    """A Dask client: the one given, one on the cluster at ``scheduler``, or a new local one."""
    if client is not None:
        yield client, str(client.scheduler_info().get("address", "client"))
        return
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            remote = Client(scheduler, timeout=connect_timeout_s)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(
                f"cannot reach the Dask scheduler at {scheduler}: {_one_line(exc)}"
            ) from None
        try:
            yield remote, scheduler
        finally:
            remote.close()
        return
    n = workers or default_workers()
    with _sigint_ignored():
        # The worker processes inherit the ignored SIGINT: Ctrl-C in a terminal reaches
        # the whole process group, and only the client should act on it (close the
        # cluster, write the table), not every worker with a traceback of its own.
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
    with cluster, Client(cluster) as local:
        yield local, "local"


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT while child processes start (main thread only; else a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _cost(point: Mapping[str, Any]) -> int:
    """Priority: slow speeds and large teams take longest, so they start first."""
    speed = _speeds(point)["speed_mps"]
    return round(1000.0 * point.get("aircraft", 1) / max(speed, 1e-3))


def _spec_text(spec: Spec) -> str:
    if spec.text:
        return spec.text
    # A spec built in code: the same content as TOML (values are TOML-compatible JSON).
    lines = [f"name = {json.dumps(spec.name)}"]
    if spec.description:
        lines.append(f"description = {json.dumps(spec.description)}")
    lines.append(f"scenario = {canonical_json(list(spec.scenarios))}")
    lines.append(f"seeds = {canonical_json(list(spec.seeds))}")
    lines.append("[grid]")
    lines += [f"{json.dumps(k)} = {canonical_json(list(v))}" for k, v in spec.grid.items()]
    lines.append("[fixed]")
    lines += [f"{json.dumps(k)} = {canonical_json(v)}" for k, v in spec.fixed.items()]
    return "\n".join(lines) + "\n"


def _versions() -> dict[str, str]:
    import dask
    import distributed

    from swarmsearch import __version__

    return {
        "swarmsearch": __version__,
        "dask": dask.__version__,
        "distributed": distributed.__version__,
        "python": platform.python_version(),
    }


def run_sweep(
    spec: Spec,
    out: str | Path | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    retry_failed: bool = True,
    progress: bool = True,
    connect_timeout_s: float = 10.0,
) -> SweepSummary:
    """Run every point of ``spec`` not yet done, on Dask; write the run files and the table.

    Parameters
    ----------
    spec : Spec
    out : path, optional
        Output folder (default :func:`default_out`).
    workers : int, optional
        Worker processes of the local cluster (default :func:`default_workers`).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``) instead.
    client : dask.distributed.Client, optional
        Use this client (tests share one cluster); ``workers``/``scheduler`` ignored.
    retry_failed : bool
        Run the points whose run file records an error again (default).
    progress : bool
        A progress bar on stderr: done, failed and remaining counts and an ETA.
    connect_timeout_s : float
        How long to try to reach ``scheduler``, seconds.

    Returns
    -------
    SweepSummary
        Also written to ``OUT/sweep.json``.

    Raises
    ------
    SweepError
        The scheduler cannot be reached.
    SweepInterrupted
        A ``KeyboardInterrupt``, raised after writing what finished (run files,
        ``results.csv``, ``sweep.json``); its ``summary`` has the counts.
    """
    wall0 = time.perf_counter()
    started = datetime.now(UTC).isoformat(timespec="seconds")
    out = Path(out) if out is not None else default_out(spec)
    runs = out / RUNS_DIR
    try:
        runs.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SweepError(f"cannot create the output folder {out}: {exc.strerror}") from None
    atomic_write_text(out / SPEC_COPY, _spec_text(spec))

    points = spec.points()
    keys = [point_key(p) for p in points]
    if len(set(keys)) != len(keys):  # distinct points hash apart; this would be a bug
        raise SweepError(f"spec {spec.name}: two points share a key")
    rows: dict[str, dict[str, Any]] = {}
    for key in keys:
        row = _read_row(runs / f"{key}.json", key)
        if row is not None:
            rows[key] = row
    todo = [
        (p, k)
        for p, k in zip(points, keys, strict=True)
        if k not in rows or (retry_failed and rows[k]["error"])
    ]
    state = {"ran": 0, "workers": 0, "scheduler": "local" if scheduler is None else scheduler}

    def counts() -> tuple[int, int, int]:
        failed = sum(1 for r in rows.values() if r["error"])
        return len(rows) - failed, failed, len(points) - len(rows)

    interrupted = False
    try:
        if todo:
            with _client(workers, scheduler, client, connect_timeout_s) as (cl, where):
                state["scheduler"] = where
                state["workers"] = len(cl.scheduler_info().get("workers", {}))
                _run_all(cl, spec, todo, runs, rows, progress, counts, state)
    except KeyboardInterrupt:
        interrupted = True

    write_results_csv(collect_rows(spec, out), out / RESULTS_CSV, params=_param_keys(spec))
    done, failed, remaining = counts()
    summary = SweepSummary(
        name=spec.name,
        spec_digest=spec.digest(),
        out=str(out),
        points=len(points),
        done=done,
        failed=failed,
        remaining=remaining,
        ran=state["ran"],
        skipped=len(points) - len(todo),
        interrupted=interrupted,
        retry_failed=retry_failed,
        wall_time_s=time.perf_counter() - wall0,
        workers=state["workers"],
        scheduler=state["scheduler"],
        started_utc=started,
        versions=_versions(),
    )
    write_json(out / SWEEP_JSON, summary.to_dict())
    if interrupted:
        raise SweepInterrupted(summary)
    return summary


def sweep_status(spec: Spec, out: str | Path) -> dict[str, int]:
    """How many of the spec's runs in ``out`` are done, failed, and missing (no file)."""
    rows = collect_rows(spec, out)
    failed = sum(1 for r in rows if r["error"])
    return {"done": len(rows) - failed, "failed": failed, "missing": spec.size - len(rows)}


def _param_keys(spec: Spec) -> list[str]:
    return sorted({k for p in spec.points() for k in p})


def _run_all(client, spec, todo, runs: Path, rows, progress: bool, counts, state) -> None:
    """Submit every point, write each run file as it arrives (``state["ran"]`` counts)."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    by_future = {}
    for point, key in todo:
        rrd = str(runs / f"{key}.rrd") if spec.records(point) else None
        fut = client.submit(
            run_point, point, full=True, record=rrd, pure=False, priority=_cost(point)
        )
        by_future[fut] = (point, key)
    # A bar on a terminal; elsewhere (a CI log) a line every few seconds instead.
    terminal = progress and is_terminal(sys.stderr)
    bar = tqdm(
        total=len(todo),
        desc=f"sweep {spec.name}",
        unit="run",
        file=sys.stderr,
        disable=not terminal,
        dynamic_ncols=True,
        smoothing=0.05,
    )
    ticker = Ticker(sys.stderr) if progress and not terminal else None
    wall0 = time.monotonic()

    def show(refresh: bool) -> None:
        done, failed, remaining = counts()
        text = f"done {done}, failed {failed}, remaining {remaining}"
        bar.set_postfix_str(text, refresh=refresh)
        if ticker is not None:
            elapsed = time.monotonic() - wall0
            ticker(f"sweep {spec.name}: {text}, {elapsed:.0f} s elapsed", force=remaining == 0)

    show(True)
    pending = as_completed(list(by_future))
    try:
        for fut in pending:
            point, key = by_future.pop(fut)
            try:
                record = fut.result()
            except Exception as exc:  # the worker died (KilledWorker) or could not run it
                record = {
                    **plain_json(dict(point)),
                    "key": key,
                    **dict.fromkeys(METRICS),
                    **plain_json(_speeds(point)),
                    "outcome": "",
                    "error": _one_line(exc),
                    "traceback": "".join(traceback.format_exception(exc)),
                }
            fut.release()
            write_json(runs / f"{key}.json", record)
            rows[key] = {k: v for k, v in record.items() if k not in _RECORD_ONLY}
            state["ran"] += 1
            show(False)
            bar.update(1)
    except KeyboardInterrupt:
        client.cancel(list(by_future))
        raise
    finally:
        bar.close()
