"""What every Rerun stream of a mission shares: the rerun module, the timeline, the
application id, the blueprint, and the merge of a mission's parts into one file.

A mission is one recording (:class:`~swarmsearch.viz.rerun_log.RerunRecorder`, and in
``fly`` each agent process's :class:`~swarmsearch.viz.rerun_maps.AircraftMapLog`
besides), all on the ``sim_time`` timeline of :data:`TIMELINE`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from swarmsearch.errors import InputError

__all__ = ["APPLICATION_ID", "TIMELINE", "merge_recordings", "mission_blueprint", "require_rerun"]


TIMELINE = "sim_time"
APPLICATION_ID = "swarmsearch"


def require_rerun(option: str = "record") -> Any:
    """The ``rerun`` module, or a one-line :class:`InputError` naming ``option`` and
    saying what to install."""
    try:
        import rerun
    except ImportError:
        raise InputError(
            "", option, "needs rerun-sdk, not installed: pip install 'swarmsearch[view]'"
        ) from None
    return rerun


def merge_recordings(sources: list[Path], target: Path) -> None:
    """Merge ``.rrd`` files (one mission's parts: the world's and each agent's) into
    ``target`` with the wheel's own ``rerun rrd merge`` (it keeps the blueprint);
    written beside the target, then renamed over it."""
    import subprocess
    import sys

    tmp = target.with_name(target.name + ".merging")
    cmd = [sys.executable, "-m", "rerun", "rrd", "merge", "--continue-on-error", "-o", str(tmp)]
    done = subprocess.run(
        [*cmd, *map(str, sources)], capture_output=True, text=True, timeout=300, check=False
    )
    if done.returncode != 0 or not tmp.exists():
        tmp.unlink(missing_ok=True)
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"rerun rrd merge failed ({done.returncode}): {last}")
    tmp.replace(target)


def mission_blueprint(n_aircraft: int) -> Any:
    """The layout a newcomer sees first: the world in 3D (left), one map panel per
    aircraft (tabs beside it), the plots and the mode timeline below."""
    import rerun.blueprint as rrb

    top_down = rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital, position=[0.0, -60.0, 320.0], look_target=[0.0, 0.0, 0.0]
    )
    # Only the trails accumulate; every other entity shows its latest value.
    world = rrb.Spatial3DView(
        name="World (hide truth/ for the operator's view)",
        origin="/",
        contents=["/world/**", "/truth/**"],
    )
    trails = rrb.Spatial3DView(
        name="Paths",
        origin="/",
        contents=["/world/trails/**", "/world/buildings", "/truth/**"],
        time_ranges=[
            rrb.VisibleTimeRange(
                "sim_time",
                start=rrb.TimeRangeBoundary.infinite(),
                end=rrb.TimeRangeBoundary.cursor_relative(),
            )
        ],
        eye_controls=top_down,
    )
    maps = [
        rrb.Spatial3DView(
            name=f"Aircraft {i}: map and plan",
            origin="/",
            contents=[f"/maps/{i}/**", f"/world/aircraft/{i}/**", f"/world/commands/{i}"],
            eye_controls=top_down,
        )
        for i in range(n_aircraft)
    ]
    plots = rrb.Vertical(
        rrb.TimeSeriesView(name="Closest pair, m", origin="/plots/separation"),
        rrb.TimeSeriesView(name="Coverage", origin="/plots/coverage"),
        rrb.TimeSeriesView(name="Radio", origin="/plots/radio"),
    )
    timeline = rrb.Vertical(
        rrb.StateTimelineView(name="Modes", origin="/modes"),
        rrb.TextLogView(name="Events", origin="/log"),
    )
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.Tabs(world, trails, name="Team"),
                rrb.Tabs(*maps, name="Aircraft"),
            ),
            rrb.Horizontal(plots, timeline),
            row_shares=[3, 2],
        ),
        collapse_panels=True,
    )
