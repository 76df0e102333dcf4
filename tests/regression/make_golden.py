"""Regenerate the golden missions of ``test_bit_identical.py`` (only on purpose).

Run ``python tests/regression/make_golden.py`` from the repository root with the
project's venv; it flies each mission below through ``swarmsearch run`` and writes
``golden/<name>.json``: the argv, the SHA-256 of ``trajectory.csv`` and the whole
``result.json`` but for ``wall_time_s``. About a minute on one core.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path

from swarmsearch.cli.main import main

MISSIONS: dict[str, list[str]] = {
    "one-laser": ["--aircraft", "1", "--seed", "0"],
    "pair-laser": ["--aircraft", "2", "--seed", "1"],
    "one-camera": ["--aircraft", "1", "--sensors", "camera", "--seed", "2", "--max-time", "120"],
    "pair-mixed": [
        "--aircraft", "2", "--sensors", "laser,camera", "--seed", "3", "--max-time", "200",
    ],
    "pair-serial-lossy": [
        "--aircraft", "2", "--network", "serial-900mhz", "--loss", "0.1", "--seed", "4",
    ],
    "one-gps": ["--aircraft", "1", "--nav", "gps", "--seed", "5"],
    "pair-geojson": [
        "--scenario", "geojson-demo", "--aircraft", "2", "--speed-fts", "15", "--seed", "6",
    ],
    "pair-lawnmower": ["--aircraft", "2", "--strategy", "lawnmower", "--seed", "7"],
    "one-frontier": ["--aircraft", "1", "--strategy", "frontier", "--seed", "8"],
}  # fmt: skip


def main_(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, argv in MISSIONS.items():
        with tempfile.TemporaryDirectory() as d:
            assert main(["run", *argv, "--no-figures", "--quiet", "--out", d]) == 0
            doc = json.loads(Path(d, "result.json").read_text())
            trajectory = Path(d, "trajectory.csv").read_bytes()
        doc.pop("wall_time_s")
        record = {
            "argv": argv,
            "trajectory_sha256": hashlib.sha256(trajectory).hexdigest(),
            "result": doc,
        }
        text = json.dumps(record, indent=1, sort_keys=True) + "\n"
        (out / f"{name}.json").write_text(text)
        print(name, doc["outcome"], doc["sim_time_s"])


if __name__ == "__main__":
    main_(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "golden")
