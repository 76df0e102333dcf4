"""``swarmsearch export``: a finished run as an MCAP file for Foxglove.

::

    swarmsearch export RUN_DIR --mcap FILE [--quiet]

Reads ``RUN_DIR/result.json`` (written by ``swarmsearch run`` or ``fly``), flies the
mission its ``run_spec`` describes again in this process with a
:class:`~swarmsearch.viz.mcap_log.McapLogger` attached, and writes ``FILE``. Runs are
deterministic, so the replay is the run; the replay's outcome, mission time and mapping
time are checked against ``result.json`` and a one-line warning says when they differ
(a ``fly --realtime`` flight, a changed parameter default, another version): the file
is still written, and shows the replay. A missing folder or file, malformed JSON or a
result without ``run_spec`` is one line on stderr and exit status 2.

This module exposes :func:`add_parser` and :func:`run`; the main command line
dispatches to it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from swarmsearch.errors import InputError

__all__ = ["COMMAND", "add_parser", "read_run", "reproduced", "run"]

COMMAND = "export"
_CHECKED = ("outcome", "mission_time_s", "mapping_time_s")
"""What the replay must share with result.json to count as the same run."""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``export`` on the main parser's subparsers; returns its parser."""
    p = subparsers.add_parser(
        COMMAND,
        help="a finished run as an MCAP file for Foxglove (flies it again)",
        description="Fly the mission of RUN_DIR/result.json again (runs are deterministic) "
        "and record it as an MCAP file in Foxglove's schemas: poses and /tf, each "
        "aircraft's height map, laser returns, modes, detected buildings, the fugitive.",
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run's output folder")
    p.add_argument("--mcap", type=Path, required=True, metavar="FILE",
                   help="the MCAP file to write (replaced if it exists)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="print nothing but errors and warnings")
    return p


def read_run(run_dir: Path) -> tuple[dict[str, Any], Any]:
    """``result.json`` of ``run_dir`` and the :class:`~swarmsearch.sim.runspec.RunSpec`
    it echoes; an :class:`InputError` naming what is wrong otherwise."""
    from swarmsearch.sim.runspec import RunSpec

    run_dir = Path(run_dir)
    if run_dir.is_file() and run_dir.name == "result.json":
        run_dir = run_dir.parent  # the result itself was named: its folder is the run
    if not run_dir.is_dir():
        raise InputError(str(run_dir), "", "no such folder (expected a run's output folder)")
    path = run_dir / "result.json"
    if not path.is_file():
        raise InputError(str(path), "", "not found (expected the result of swarmsearch run)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(str(path), "", f"cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise InputError(str(path), "", f"not valid JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(doc, dict):
        raise InputError(str(path), "", f"expected a JSON object, got {type(doc).__name__}")
    if doc.get("run_spec") is None:
        raise InputError(str(path), "run_spec", "missing: this result does not say how to fly "
                         "its mission again")  # fmt: skip
    try:
        spec = RunSpec.from_dict(doc["run_spec"])
    except InputError as exc:
        field = "run_spec" + (f".{exc.field}" if exc.field and exc.field != "run_spec" else "")
        raise InputError(str(path), field, exc.detail) from None
    return doc, spec


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)
    return a == b


def reproduced(doc: dict[str, Any], replay: dict[str, Any]) -> list[str]:
    """What differs between ``result.json`` and the replay's result (empty: the same run)."""
    return [
        f"{k} {doc.get(k)!r} -> {replay.get(k)!r}"
        for k in _CHECKED
        if not _same(doc.get(k), replay.get(k))
    ]


def run(args: argparse.Namespace) -> int:
    """Export the run of parsed arguments; returns the exit status."""
    doc, spec = read_run(args.run_dir)
    try:
        from swarmsearch.viz.mcap_log import McapLogger, import_foxglove

        import_foxglove()
    except ImportError as exc:
        raise InputError("", "--mcap", str(exc)) from None
    from swarmsearch.sim.build import build_simulation

    try:
        sim = build_simulation(spec)
    except InputError as exc:  # e.g. a scenario file that has moved since the run
        if exc.file:
            raise
        raise InputError("result.json", f"run_spec.{exc.field}".rstrip("."), exc.detail) from None
    logger = McapLogger(args.mcap)
    sim.observers.append(logger)
    if not args.quiet:
        print(f"flying {doc.get('scenario', spec.scenario)} again ({len(sim.agents)} aircraft, "
              f"up to {spec.max_time_s:g} s simulated) ...", file=sys.stderr)  # fmt: skip
    wall0 = time.perf_counter()
    try:
        result = sim.run()
    except BaseException:
        logger.abort()  # no half file, not even under the temporary name
        raise
    wall = time.perf_counter() - wall0
    replay = result.to_dict()
    diff = reproduced(doc, replay)
    if diff:
        print(f"swarmsearch: warning: the run was not reproduced ({'; '.join(diff)}); "
              f"{args.mcap} shows the replay", file=sys.stderr)  # fmt: skip
    if not args.quiet:
        size = Path(args.mcap).stat().st_size
        print(f"wrote {args.mcap} ({size / 1e6:.1f} MB, {logger.messages} messages; "
              f"{result.sim_time_s:.0f} s simulated in {wall:.1f} s)")  # fmt: skip
    return 0
