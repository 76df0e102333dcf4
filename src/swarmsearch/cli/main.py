"""The ``swarmsearch`` command line.

::

    swarmsearch run [--scenario NAME|PATH] [--aircraft N] [--sensors LIST]
                    [--speed M_PER_S | --speed-fts FT_PER_S] [--seed S] [--max-time S]
                    [--network PRESET] [--loss P] [--latency S] [--bandwidth BPS]
                    [--fugitive WHERE] [--fugitive-moves [--fugitive-speed M/S]
                    [--fugitive-rate PER_S]] [--nav PRESET] [--sign] [--key FILE]
                    [--out DIR] [--no-figures] [--quiet]
    swarmsearch scenarios
    swarmsearch strategies
    swarmsearch parameters [BLOCK|BLOCK.NAME] [--markdown]
    swarmsearch vision-demo [--out DIR] [--seed S] [--small]
    swarmsearch sweep SPEC [--out DIR] [--workers N | --scheduler ADDRESS]
    swarmsearch report DIR [--out DIR]
    swarmsearch export RUN_DIR --mcap FILE
    swarmsearch view FILE.rrd [--port N] [--no-browser]

A user's mistake (a bad scenario file, an impossible parameter) is reported on one
line with a non-zero exit, never with a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from swarmsearch import __version__
from swarmsearch.cli import export as export_cli
from swarmsearch.cli import fly as fly_cli
from swarmsearch.cli import parameters as parameters_cli
from swarmsearch.cli import report as report_cli
from swarmsearch.cli import sweep as sweep_cli
from swarmsearch.cli import view as view_cli
from swarmsearch.cli import vision
from swarmsearch.cli.mission import (
    _as_option,
    _notice,
    add_mission_options,
    finish_run,
    run_spec_from_args,
)
from swarmsearch.cli.watch import Watch
from swarmsearch.errors import FlightError, InputError, ParameterError

EXIT_USAGE = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="swarmsearch",
        description="Collaborative mapping and search by autonomous rotorcraft "
        "(after Johnson et al., AHS Forum 69, 2013).",
    )
    parser.add_argument("--version", action="version", version=f"swarmsearch {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="fly one mission and write its results")
    add_mission_options(run)
    fly_cli.add_parsers(sub, add_mission_options)

    sub.add_parser("scenarios", help="list the built-in scenarios")
    sub.add_parser(
        "strategies", help="list the mapping strategies: the built-ins and the installed plugins"
    )
    parameters_cli.add_parser(sub)
    vision.add_parser(sub)
    sweep_cli.add_parser(sub)
    report_cli.add_parser(sub)
    export_cli.add_parser(sub)
    view_cli.add_parser(sub)
    return parser


def _cmd_scenarios() -> int:
    from swarmsearch.world import builtin_descriptions

    descriptions = builtin_descriptions()
    width = max(len(n) for n in descriptions)
    for name, text in descriptions.items():
        print(f"{name:<{width}}  {text}")
    return 0


def _cmd_strategies() -> int:
    from swarmsearch.planning.plugins import ENTRY_POINT_GROUP, plugin_entry_points
    from swarmsearch.planning.strategies import STRATEGIES

    plugins = plugin_entry_points(STRATEGIES)
    width = max(len(n) for n in (*STRATEGIES, *plugins))
    for name in STRATEGIES:
        print(f"{name:<{width}}  built-in")
    for name, ep in plugins.items():
        print(f"{name:<{width}}  plugin ({ENTRY_POINT_GROUP}): {ep.value}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.progress import RunProgress
    from swarmsearch.sim.warmup import warm_up

    try:
        spec = run_spec_from_args(args)
        sim = build_simulation(spec)
    except InputError as exc:
        raise _as_option(exc) from None
    name = sim.world.scenario.name
    n = len(sim.agents)
    out = args.out or Path("out") / f"{name}-{n}ac-{spec.speed_fts:.0f}fts-seed{spec.seed}"
    # Compile (or load from the cache) the numba kernels before the timed run, so the
    # real-time factor measures the mission, not the compiler.
    # Only the kernels of the sensors this team carries (a laser team skips the camera's).
    kinds = ["+".join(k) for k in sim.sensors]
    compile_s = warm_up(notice=None if args.quiet else _notice, sensors=kinds)
    key_path = None
    if spec.sign and spec.key_file is None:  # a fresh key: kept beside the results (0600)
        key_path = sim.setup.signing_key.write(Path(out) / "team.key")
    with Watch(args, Path(out)) as watch:
        sim.observers.extend(watch.observers)
        progress = None if args.quiet else RunProgress(sim, spec.max_time_s, name)
        try:
            result = sim.run(progress=progress)
        finally:
            if progress is not None:
                progress.close()
        extra = {} if key_path is None else {"key": key_path}
        return finish_run(result, out, watch, args, compile_s=compile_s, extra=extra)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``swarmsearch`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "scenarios":
            return _cmd_scenarios()
        if args.command == "strategies":
            return _cmd_strategies()
        if args.command == parameters_cli.COMMAND:
            return parameters_cli.run(args)
        if args.command == vision.COMMAND:
            return vision.run(args)
        if args.command == sweep_cli.COMMAND:
            return sweep_cli.run(args)
        if args.command == report_cli.COMMAND:
            return report_cli.run(args)
        if args.command == export_cli.COMMAND:
            return export_cli.run(args)
        if args.command == view_cli.COMMAND:
            return view_cli.run(args)
        if args.command in fly_cli.COMMANDS:
            return fly_cli.run(args)
        return _cmd_run(args)
    except (InputError, ParameterError) as exc:
        # The user's mistake: one line. Anything else is a bug and keeps its traceback.
        print(f"swarmsearch: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except FlightError as exc:
        print(f"swarmsearch: flight stopped: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("swarmsearch: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`swarmsearch parameters | head`): stop quietly, and
        # point stdout at nothing so that the interpreter's final flush cannot fail.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
