"""Write a run's data files: ``result.json`` and ``trajectory.csv`` (figures: ``viz``)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from swarmsearch.fileio import atomic_write_text, write_json
from swarmsearch.sim.recorder import TRAJECTORY_COLUMNS
from swarmsearch.sim.simulation import RunResult


def trajectory_csv(result: RunResult) -> str:
    """The trajectory as CSV text: t, aircraft, x, y, z, vx, vy, vz, yaw, mode."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TRAJECTORY_COLUMNS)
    for row in result.recorder.rows:
        t, i, x, y, z, vx, vy, vz, yaw, mode = row
        w.writerow(
            (
                f"{t:.3f}",
                i,
                f"{x:.3f}",
                f"{y:.3f}",
                f"{z:.3f}",
                f"{vx:.3f}",
                f"{vy:.3f}",
                f"{vz:.3f}",
                f"{yaw:.5f}",
                mode,
            )
        )
    return buf.getvalue()


def write_data(result: RunResult, out_dir: str | Path) -> dict[str, Path]:
    """Write ``result.json`` and ``trajectory.csv`` into ``out_dir``; returns their paths."""
    out = Path(out_dir)
    return {
        "result": write_json(out / "result.json", result.to_dict()),
        "trajectory": atomic_write_text(out / "trajectory.csv", trajectory_csv(result)),
    }
