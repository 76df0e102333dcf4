"""The options that describe a mission, and what they make: shared by ``run``, ``fly``
and ``world`` (the run spec, the one-line summary, option names in errors)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from swarmsearch.cli.argtypes import add_out_option, positive_float, positive_int, seed
from swarmsearch.cli.watch import add_watch_options
from swarmsearch.errors import InputError

if TYPE_CHECKING:  # the simulation is imported when a run starts: `--help` stays quick
    from swarmsearch.cli.watch import Watch
    from swarmsearch.sim.runspec import RunSpec


def add_mission_options(run: argparse.ArgumentParser) -> None:
    """The options that describe a mission (``run``, ``fly`` and ``world`` share them)."""
    run.add_argument(
        "--scenario",
        default="mckenna",
        help="built-in scenario name or path to a .toml file (default: mckenna)",
    )
    run.add_argument(
        "--aircraft",
        type=positive_int,
        default=None,
        help="number of aircraft (default: as many as the scenario lists)",
    )
    speed = run.add_mutually_exclusive_group()
    speed.add_argument(
        "--speed", type=positive_float, metavar="M_PER_S", help="commanded search speed in m/s"
    )
    speed.add_argument(
        "--speed-fts",
        type=positive_float,
        metavar="FT_PER_S",
        help="commanded search speed in ft/s (default: 20 ft/s)",
    )
    run.add_argument(
        "--sensors",
        default=None,
        metavar="LIST",
        help="comma-separated sensor per aircraft, the last repeated: laser, "
        "camera or laser+camera (default: as the scenario says)",
    )
    run.add_argument("--seed", type=seed, default=0, help="run seed (default: 0)")
    run.add_argument(
        "--max-time",
        type=positive_float,
        default=1800.0,
        metavar="S",
        help="simulated time limit in seconds (default: 1800)",
    )
    run.add_argument(
        "--until",
        default="mission",
        metavar="WHEN",
        help="mission (default: to CORRAL, LOITER or the time limit) or mapped: stop once "
        "every aircraft has mapped and made its building list (a mapping study)",
    )
    add_out_option(run, "output folder (default: out/<scenario>-<n>ac-<speed>fts-seed<S>)")
    net = run.add_argument_group(
        "network (default: the scenario's [network] table, else ethernet-11mbps)"
    )
    net.add_argument(
        "--network",
        metavar="PRESET",
        default=None,
        help="ideal, ethernet-11mbps, serial-900mhz or none (nothing delivered)",
    )
    net.add_argument(
        "--loss", type=float, default=None, metavar="P", help="frame loss probability in [0, 1]"
    )
    net.add_argument("--latency", type=float, default=None, metavar="S", help="latency, s")
    net.add_argument(
        "--bandwidth", type=positive_float, default=None, metavar="BPS", help="channel rate, bit/s"
    )
    sign = run.add_argument_group("radio signing (MAVLink 2, a 32-byte team key)")
    sign.add_argument(
        "--sign",
        action="store_true",
        help="sign every radio frame and refuse unsigned, forged and replayed ones; "
        "without --key a fresh key is written beside the results as team.key (0600)",
    )
    sign.add_argument(
        "--key",
        metavar="FILE",
        default=None,
        help="the team key: 32 raw bytes or 64 hex digits (implies --sign)",
    )
    run.add_argument(
        "--fugitive",
        metavar="WHERE",
        default=None,
        help="where the fugitive hides: a building index, 'seed' (drawn from the seed) or "
        "'none' (nobody; the mission ends in LOITER); default: the scenario's [fugitive]",
    )
    run.add_argument(
        "--fugitive-moves",
        action="store_true",
        help="the fugitive may run from building to building when no aircraft sees him go "
        "(speed and rate: the scenario's [fugitive] table); the team re-searches by its "
        "belief over where he can be (docs/fugitive.md)",
    )
    run.add_argument(
        "--fugitive-speed",
        metavar="M/S",
        type=float,
        default=None,
        help="with --fugitive-moves: his running speed, m/s (default: the scenario's)",
    )
    run.add_argument(
        "--fugitive-rate",
        metavar="PER_S",
        type=float,
        default=None,
        help="with --fugitive-moves: how often he decides to run, per s (default: the "
        "scenario's, 1/120)",
    )
    run.add_argument(
        "--nav",
        metavar="PRESET",
        default="truth",
        help="navigation estimate error: truth (none, default), dgps (cm, the paper's "
        "GTMax) or gps (metres, no corrections)",
    )
    run.add_argument(
        "--strategy",
        metavar="NAME",
        default="voronoi",
        help="mapping strategy of every aircraft: voronoi (the paper's, default), "
        "lawnmower, frontier, partition or sweep (coordinated: docs/strategies.md), or an "
        "installed plugin's name (entry-point group "
        "swarmsearch.strategies; docs/strategies.md)",
    )
    run.add_argument(
        "--search",
        metavar="RULE",
        default="greedy",
        help="how each aircraft picks its next hiding place: greedy (the paper's "
        "greedy-with-exceptions, default) or allocated (an OR-Tools allocation of the open "
        "places to the team with each one's order; needs the alloc extra)",
    )
    run.add_argument(
        "--search-while-mapping",
        action="store_true",
        help="an aircraft still mapping may search a building it has already mapped "
        "completely, when it is near and the loop is short against the mapping left "
        "(docs/strategies.md); off by default: the paper's strict phase order",
    )
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="any parameter by dotted name, e.g. search.standoff_m=7 (a TOML value; "
        "repeatable; `swarmsearch parameters` lists them, as does docs/parameters.md)",
    )
    run.add_argument("--no-figures", action="store_true", help="write data files only")
    run.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    add_watch_options(run)


def _buildings_line(b: dict) -> str:
    if b.get("detected") is None:
        return f"not detected yet ({len(b['truth'])} in the truth)"

    # Each score is None where it is undefined: recall with no truth building,
    # precision with no detection, IoU with no match.
    def score(name: str) -> str:
        value = b.get(name)
        return "-" if value is None else f"{value:.2f}"

    return (
        f"{len(b['detected'])} detected, {len(b['truth'])} in the truth "
        f"(recall {score('recall')}, precision {score('precision')}, "
        f"mean IoU {score('mean_iou')})"
    )


def _fugitive_line(f: dict) -> str:
    if f["building"] is None:
        return "nobody hides"
    if f["found_time_s"] is None:
        return f"in building {f['building']}, not found"
    when = f"{f['found_time_s']:.1f} s"
    line = f"in building {f['building']}, found at {when} by aircraft {f['found_by']}"
    moving = f.get("moving")
    if moving is not None:
        line += (
            f" ({moving['found_how']}; he ran {moving['moves']} times, "
            f"{moving['time_in_open_s']:.0f} s in the open)"
        )
    return line


def _separation_line(sep: dict) -> str:
    if sep["min_m"] is None:
        return "- (one aircraft)"
    return (
        f"min {sep['min_m']:.1f} m (commanded {sep['commanded_m']:.2f} m, "
        f"{sep['time_below_commanded_s']:.1f} s below)"
    )


def _comms_line(c: dict) -> str:
    cells = c["cells_per_terrain_update_mean"]
    return (
        f"{c['messages']} messages, {c['bytes'] / 1000:.0f} kB ({c['bytes_per_s_mean']:.0f} B/s), "
        f"{c['dropped']} dropped, {c['decode_errors']} decode errors, "
        f"{'-' if cells is None else f'{cells:.0f}'} cells per terrain update"
    )


def _refused_text(c: dict) -> str:
    """What the signature check refused (a signed run's radio line ends with it)."""
    n = {k: sum(p[f"refused_{k}"] for p in c["per_aircraft"])
         for k in ("unsigned", "bad_signature", "replay")}  # fmt: skip
    return (
        f"; signed, refused {n['unsigned']} unsigned, {n['bad_signature']} badly signed, "
        f"{n['replay']} replayed"
    )


def _navigation_line(nav: dict) -> str:
    per = nav["per_aircraft"]
    if nav["preset"] == "truth":
        return "truth (no error)"
    rms = ", ".join(
        f"{p['rms_horizontal_m']:.2f} m / {p['rms_vertical_m']:.2f} m" for p in per if p["samples"]
    )
    return f"{nav['preset'] or 'custom'}: RMS error horizontal / vertical {rms or '-'}"


def _notice(line: str) -> None:
    """A one-off line on stderr (what the command is doing before its progress starts)."""
    print(line, file=sys.stderr, flush=True)


def _summary(result, paths: dict[str, Path], *, compile_s: float = 0.0) -> str:
    d = result.to_dict()
    signed = bool(d["run_spec"] and d["run_spec"]["sign"])
    mt = d["mapping_time_s"]
    of = d["observed_fraction"]
    rows = [
        ("scenario", d["scenario"]),
        ("aircraft", f"{d['aircraft']} ({', '.join(d['sensors'])})"),
        ("speed", f"{d['speed_mps']:.3f} m/s ({d['speed_fts']:.1f} ft/s)"),
        ("seed", str(d["seed"])),
        ("outcome", f"{d['outcome']} ({d['stop_reason']})"),
        ("mapping time", "not finished" if mt is None else f"{mt:.1f} s"),
        ("observed at end of MAP", "-" if of is None else f"{100 * of:.1f} %"),
        ("hiding places", _buildings_line(d["buildings"])),
        ("fugitive", _fugitive_line(d["fugitive"])),
        ("mission time", f"{d['mission_time_s']:.1f} s"),
        ("distance flown", ", ".join(f"{x:.0f} m" for x in d["distance_flown_m"])),
        ("separation", _separation_line(d["separation"])),
        ("radio", _comms_line(d["comms"]) + (_refused_text(d["comms"]) if signed else "")),
        ("navigation", _navigation_line(d["navigation"])),
        (
            "wall time",
            f"{d['wall_time_s']:.2f} s "
            f"(real-time factor {d['sim_time_s'] / max(d['wall_time_s'], 1e-9):.0f})"
            + (f"; kernels compiled first in {compile_s:.1f} s" if compile_s >= 0.05 else ""),
        ),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"  {k:<{width}}  {v}" for k, v in rows]
    out_dir = next(iter(paths.values())).parent
    lines.append(f"wrote {', '.join(p.name for p in paths.values())} to {out_dir}/")
    return "\n".join(lines)


def finish_run(
    result,
    out: Path,
    watch: Watch,
    args: argparse.Namespace,
    *,
    compile_s: float,
    extra: dict[str, Path] | None = None,
    then: Callable[[dict[str, Path]], None] | None = None,
) -> int:
    """Write a finished mission's data and figures, print its summary, hold the live view.

    Parameters
    ----------
    result : RunResult
        The finished mission.
    out : Path
        Its output folder.
    watch : Watch
        The live views; their files join the list.
    args : argparse.Namespace
        Parsed ``run``/``fly`` options (``no_figures``, ``quiet``).
    compile_s : float
        Wall time the kernels took to compile first, s (named in the summary).
    extra : dict of str to Path, optional
        More files written beside the data (listed before the figures).
    then : callable, optional
        Called with the paths once the data is written, before the figures.

    Returns
    -------
    int
        The exit status, 0.
    """
    from swarmsearch.sim.outputs import write_data

    paths = write_data(result, out)
    paths |= watch.paths
    if then is not None:
        then(paths)
    paths |= extra or {}
    if not args.no_figures:
        from swarmsearch.viz.figures import write_figures

        paths |= write_figures(result, out)
    if not args.quiet:
        print(_summary(result, paths, compile_s=compile_s))
    watch.hold()
    return 0


_FLAGS = {
    "speed": "--speed",
    "max_time": "--max-time",
    "fugitive_emerges": "--fugitive-emerges",
    "latency": "--latency",
    "bandwidth": "--bandwidth",
    "overrides": "--set",
}
"""RunSpec field -> the option that sets it, where the two names differ beyond '--'."""


def _as_option(exc: InputError) -> InputError:
    """A RunSpec field's error as the command line's option (``sensors`` -> ``--sensors``,
    ``network.loss`` -> ``--loss``, a dotted parameter -> ``--set search.standoff_m``)."""
    if exc.file or not exc.field or exc.field.startswith("-"):
        return exc
    head, dot, key = exc.field.partition(".")
    if dot and head == "network":
        return InputError("", "--network" if key == "preset" else "--" + key, exc.detail)
    if dot:
        return InputError("", f"--set {exc.field}", exc.detail)
    return InputError("", _FLAGS.get(exc.field, "--" + exc.field.replace("_", "-")), exc.detail)


def parse_settings(items: Sequence[str]) -> dict[str, object]:
    """``--set NAME=VALUE`` pairs as overrides; VALUE is read as TOML, else a string."""
    import tomllib

    out: dict[str, object] = {}
    for item in items:
        name, eq, text = item.partition("=")
        if not eq or not name.strip():
            raise InputError("", "--set", f"expected NAME=VALUE, got {item!r}")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        out[name.strip()] = value
    return out


def run_spec_from_args(args: argparse.Namespace) -> RunSpec:
    """The :class:`~swarmsearch.sim.runspec.RunSpec` that ``run``'s options describe."""
    from swarmsearch.sim.runspec import RunSpec, speed_mps

    return RunSpec(
        scenario=args.scenario,
        aircraft=args.aircraft,
        sensors=None if args.sensors is None else tuple(args.sensors.split(",")),
        speed_mps=speed_mps(mps=args.speed, fts=args.speed_fts),
        seed=args.seed,
        network=args.network,
        loss=args.loss,
        latency_s=args.latency,
        bandwidth_bps=args.bandwidth,
        nav=args.nav,
        strategy=args.strategy,
        search=args.search,
        fugitive=None if args.fugitive is None else args.fugitive.strip(),
        fugitive_moves=bool(getattr(args, "fugitive_moves", False)),
        fugitive_speed_mps=getattr(args, "fugitive_speed", None),
        fugitive_rate_per_s=getattr(args, "fugitive_rate", None),
        search_while_mapping=bool(getattr(args, "search_while_mapping", False)),
        max_time_s=args.max_time,
        until=getattr(args, "until", "mission"),
        overrides=tuple(parse_settings(args.set).items()),
        sign=bool(args.sign),
        key_file=args.key,
    )
