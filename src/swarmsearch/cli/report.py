"""``swarmsearch report``: figures and a Markdown report from a finished sweep.

::

    swarmsearch report DIR [--out DIR] [--bootstrap N] [--quiet]

Reads ``DIR/results.csv`` (written by ``swarmsearch sweep``) and writes ``report.md``,
``summary.json``, ``bounds.csv`` and the figures into ``--out`` (default
``DIR/report``), atomically (:func:`swarmsearch.experiments.report.write_report`).
Prints where the report is and the verdict on each of the paper's claims and of the
strategy study's claims (s1)-(s7). A missing,
empty or malformed ``results.csv`` gets one line on stderr and exit status 2.

This module exposes :func:`add_parser` (registers the subcommand on the main
parser's subparsers) and :func:`run` (executes it and returns the exit status); the
main command line dispatches to it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from swarmsearch.cli.argtypes import add_out_option, positive_int

__all__ = ["COMMAND", "add_parser", "run"]

COMMAND = "report"
EXIT_USAGE = 2


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``report`` on the main parser's subparsers; returns its parser."""
    p = subparsers.add_parser(
        COMMAND,
        help="figures and a Markdown report from a sweep's results.csv",
        description="Mapping time against speed with confidence bands, the quadratic fit "
        "and the optimum speed, mission and find times, separation, communication, the "
        "lower bound and each run's efficiency, the scale-free time, baselines side by "
        "side, and whether this reproduction shows each of the paper's claims.",
    )
    p.add_argument("sweep_dir", type=Path, metavar="DIR", help="the sweep's output folder")
    add_out_option(p, "where to write the report (default: DIR/report)")
    p.add_argument(
        "--bootstrap", type=positive_int, default=None, metavar="N",
        help="bootstrap resamples for the intervals (default: 2000)",
    )  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(command_run=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Write the report for parsed arguments; returns the exit status (2: bad input)."""
    from swarmsearch.experiments.report import ReportError, write_report

    sweep = Path(args.sweep_dir)
    if sweep.is_file() and sweep.name == "results.csv":
        sweep = sweep.parent  # the table itself was named: its folder is the sweep
    if not sweep.is_dir():
        print(f"swarmsearch: error: {sweep}: no such folder (expected a sweep's output)",
              file=sys.stderr)  # fmt: skip
        return EXIT_USAGE
    try:
        kw = {} if args.bootstrap is None else {"n_boot": args.bootstrap}
        path = write_report(sweep, out_dir=args.out, **kw)
    except ReportError as exc:
        print(f"swarmsearch: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if not args.quiet:
        summary = json.loads((path.parent / "summary.json").read_text(encoding="utf-8"))
        print(f"report written to {path}")
        print(f"  {summary['runs']} runs, {summary['failed']} failed")
        for claim in summary["claims"] + summary.get("strategy_claims", []):
            print(f"  {claim['name']}: {claim['verdict']}")
    return 0
