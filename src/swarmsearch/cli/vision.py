"""``swarmsearch vision-demo``: the paper's Figs. 6-7, a camera aircraft around an oval.

::

    swarmsearch vision-demo [--out DIR] [--seed S] [--small] [--outlier-share X]
                            [--laps N] [--no-figures] [--quiet]

Writes ``vision.json`` (the demo's measures,
:func:`swarmsearch.experiments.vision_demo.run_vision_demo`)
and, unless ``--no-figures``, ``vision_path.png``, ``vision_map.png`` and
``vision_depth.png`` into ``DIR`` (default ``out/vision-demo-seed<S>``), atomically.

This module exposes :func:`add_parser` (registers the subcommand on the main
parser's subparsers) and :func:`run` (executes it and returns the exit status); the
main command line dispatches to it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from swarmsearch.cli.argtypes import add_out_option, positive_float, seed, share

__all__ = ["add_parser", "run"]

COMMAND = "vision-demo"


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``vision-demo`` on the main parser's subparsers; returns its parser."""
    p = subparsers.add_parser(
        COMMAND,
        help="fly a camera aircraft around an oval over an obstacle (Figs. 6-7)",
        description="A camera-only aircraft flies an oval with a tall obstacle mid-way along "
        "one leg, maps it with inverse-depth EKF feature points and climbs over it.",
    )
    add_out_option(p, "output folder (default: out/vision-demo-seed<S>)")
    p.add_argument("--seed", type=seed, default=0, help="run seed (default: 0)")
    p.add_argument(
        "--small", action="store_true",
        help="a scaled-down scene and flight that runs in a few seconds (for tests)",
    )  # fmt: skip
    p.add_argument(
        "--outlier-share", type=share, default=None, metavar="X",
        help="share of detections with a wrong or new descriptor (default: 0.1)",
    )  # fmt: skip
    p.add_argument(
        "--laps", type=positive_float, default=None, metavar="N",
        help="laps of the oval to fly (default: 1; 0.55 with --small)",
    )  # fmt: skip
    p.add_argument("--no-figures", action="store_true", help="write vision.json only")
    p.add_argument("--quiet", action="store_true", help="no summary on stdout")
    p.set_defaults(command_run=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run the demo with parsed arguments and write its outputs; returns the exit status."""
    from swarmsearch.experiments.vision_demo import VisionDemoConfig, run_vision_demo
    from swarmsearch.fileio import write_json

    overrides: dict = {}
    if args.outlier_share is not None:
        overrides["outlier_share"] = args.outlier_share
    if args.laps is not None:
        overrides["laps"] = args.laps
    cfg = VisionDemoConfig.small(**overrides) if args.small else VisionDemoConfig(**overrides)
    out = args.out or Path("out") / (
        f"vision-demo-seed{args.seed}" + ("-small" if args.small else "")
    )
    result = run_vision_demo(cfg, seed=args.seed)
    paths = {"vision": write_json(Path(out) / "vision.json", result.summary())}
    if not args.no_figures:
        from swarmsearch.viz.vision import write_vision_figures

        paths |= write_vision_figures(result, out)
    if not args.quiet:
        s = result.summary()

        def num(key: str, fmt: str) -> str:
            return "-" if s[key] is None else format(s[key], fmt)

        print(
            f"  features initialised {s['features_initialised']}, converged "
            f"{s['features_converged']}, outliers rejected {s['outliers_rejected']}\n"
            f"  converged points: error median {num('position_error_m_median', '.2f')} m, "
            f"p95 {num('position_error_m_p95', '.2f')} m, NEES mean {num('nees_mean', '.2f')} "
            f"(3 if consistent)\n"
            f"  obstacle in map: {s['obstacle_in_map']}, min clearance "
            f"{s['min_clearance_m']:.1f} m, max altitude {s['max_altitude_m']:.1f} m\n"
            f"  {s['sim_time_s']:.0f} s simulated in {s['wall_time_s']:.1f} s\n"
            f"wrote {', '.join(p.name for p in paths.values())} to {out}/"
        )
    return 0
