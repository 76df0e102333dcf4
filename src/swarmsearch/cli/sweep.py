"""``swarmsearch sweep``: every run of an experiment spec, on Dask, resumable.

::

    swarmsearch sweep SPEC [--out DIR] [--workers N | --scheduler ADDRESS]
                           [--no-retry-failed] [--dry-run] [--quiet]

``SPEC`` is a built-in spec (``paper-table1``, ``tiny``) or a spec TOML file
(:mod:`swarmsearch.experiments.spec`). Writes ``DIR/runs/<key>.json`` as runs finish,
then ``DIR/results.csv``, ``DIR/spec.toml`` and ``DIR/sweep.json``
(:mod:`swarmsearch.experiments.sweep`); ``DIR`` defaults to ``out/sweep-<spec name>``.
Running the same command again runs only what is missing (and, by default, what
failed): a killed sweep resumes where it stopped.

Exit status: 0 when every run succeeded, 1 when some run failed (its error is in its
row), 2 for a bad spec or an unreachable scheduler, 130 when interrupted (Ctrl-C; what
finished is kept and the table written); SIGTERM stops it the same way.

This module exposes :func:`add_parser` (registers the subcommand on the main
parser's subparsers) and :func:`run` (executes it and returns the exit status).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

from swarmsearch.cli.argtypes import add_out_option, positive_int

__all__ = ["add_parser", "run"]

COMMAND = "sweep"
EXIT_FAILED_RUNS = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
_SHOW_FAILURES = 5


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``sweep`` on the main parser's subparsers; returns its parser."""
    # The built-in specs' names without importing the experiments package (numpy and
    # the rest would cost every command half a second at start-up).
    folder = resources.files("swarmsearch").joinpath("experiments", "builtin")
    names = sorted(
        p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
    )
    p = subparsers.add_parser(
        COMMAND,
        help="run every point of an experiment spec on Dask (resumable)",
        description="Run every point (grid x seeds) of an experiment spec on a Dask cluster: "
        "one result file per run, a re-run skips what is done, results.csv at the end.",
    )
    p.add_argument(
        "spec", metavar="SPEC",
        help=f"built-in spec name ({', '.join(names)}) or path to a spec .toml file",
    )  # fmt: skip
    add_out_option(p, "output folder (default: out/sweep-<spec name>)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=positive_int, default=None, metavar="N",
        help="worker processes of the local Dask cluster (default: min(2, CPUs))",
    )  # fmt: skip
    where.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="use the Dask cluster at this scheduler address (e.g. tcp://host:8786) instead",
    )  # fmt: skip
    p.add_argument(
        "--no-retry-failed", action="store_true",
        help="keep failed runs as they are (default: run them again)",
    )  # fmt: skip
    p.add_argument(
        "--dry-run", action="store_true",
        help="say how many runs the spec has and how many are done; run nothing",
    )  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(command_run=run)
    return p


def _error(message: str) -> int:
    print(f"swarmsearch: error: {message}", file=sys.stderr)
    return EXIT_USAGE


def _varying(spec) -> list[str]:
    """The parameters that differ between points (what names a failed run)."""
    keys = ["scenario"] if len(spec.scenarios) > 1 else []
    return keys + [k for k, v in spec.grid.items() if len(v) > 1] + ["seed"]


def _failures(spec, out: Path) -> str:
    from swarmsearch.experiments.sweep_table import collect_rows

    failed = [r for r in collect_rows(spec, out) if r["error"]]
    lines = []
    for row in failed[:_SHOW_FAILURES]:
        where = ", ".join(f"{k}={row.get(k)}" for k in _varying(spec))
        lines.append(f"  failed {row['key']} ({where}): {row['error']}")
    if len(failed) > _SHOW_FAILURES:
        lines.append(
            f"  ... and {len(failed) - _SHOW_FAILURES} more (column 'error' of results.csv)"
        )
    return "\n".join(lines)


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM (a batch system's stop, ``kill``) ends the sweep like Ctrl-C: table written."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run(args: argparse.Namespace) -> int:
    """Run the sweep with parsed arguments; returns the exit status."""
    from swarmsearch.experiments.spec import SpecError, load_spec
    from swarmsearch.experiments.sweep import (
        SweepError,
        SweepInterrupted,
        default_out,
        run_sweep,
        sweep_status,
    )

    try:
        spec = load_spec(args.spec)
    except SpecError as exc:
        return _error(str(exc))
    out = args.out if args.out is not None else default_out(spec)
    if args.dry_run:
        st = sweep_status(spec, out)
        dims = " x ".join(
            [f"{len(spec.scenarios)} scenarios"] * (len(spec.scenarios) > 1)
            + [f"{len(v)} {k}" for k, v in spec.grid.items()]
            + [f"{len(spec.seeds)} seeds"]
        )
        todo = st["missing"] + (0 if args.no_retry_failed else st["failed"])
        print(
            f"sweep {spec.name}: {spec.size} runs ({dims}); in {out}/: {st['done']} done, "
            f"{st['failed']} failed, {st['missing']} not run; {todo} to run"
        )
        return 0
    try:
        with _sigterm_as_interrupt():
            summary = run_sweep(
                spec,
                out,
                workers=args.workers,
                scheduler=args.scheduler,
                retry_failed=not args.no_retry_failed,
                progress=not args.quiet,
            )
    except SweepError as exc:
        return _error(str(exc))
    except SweepInterrupted as exc:
        s = exc.summary
        print(
            f"swarmsearch: interrupted: {s.done} done, {s.failed} failed, {s.remaining} not run "
            f"(kept in {out}/; run the same command again to resume)",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    if not args.quiet:
        s = summary
        workers = f" on {s.workers} workers" if s.workers else ""
        print(
            f"sweep {s.name}: {s.points} runs: {s.done} done, {s.failed} failed, "
            f"{s.remaining} not run; ran {s.ran} now ({s.skipped} kept){workers} "
            f"in {s.wall_time_s:.1f} s\nwrote results.csv, sweep.json and spec.toml to {out}/"
        )
        if s.failed:
            print(_failures(spec, out))
    return EXIT_FAILED_RUNS if summary.failed else 0
