"""Run every benchmark script in this folder, one after another (``make bench``).

Each script prints its own table; this runner only orders them and reports failures.
Figures are single-core (one process at a time) and depend on the machine's load:
compare medians, and run twice when a number matters.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = [
    "bench_raycast.py",
    "bench_mapping.py",
    "bench_plan.py",
    "bench_codec.py",
    "bench_sim.py",
]


def main() -> int:
    failed = []
    for name in SCRIPTS + sorted(p.name for p in HERE.glob("bench_*.py") if p.name not in SCRIPTS):
        print(f"\n=== {name} ===", flush=True)
        if subprocess.run([sys.executable, str(HERE / name)], check=False).returncode != 0:
            failed.append(name)
    if failed:
        print(f"\nfailed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
