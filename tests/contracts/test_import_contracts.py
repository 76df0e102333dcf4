"""The one rule of decentralization, enforced (DESIGN.md).

The aircraft's brain (agent, mapping, planning, comms) must never import the truth
(world, sim). ``lint-imports`` checks the contracts in pyproject.toml, including
indirect imports; this test runs it so the rule holds in every test run, and checks
that the contract really covers the packages it names.
"""

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_contract_names_the_brain_and_the_truth():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    contracts = config["tool"]["importlinter"]["contracts"]
    brain = next(c for c in contracts if c["name"].startswith("Decentralization"))
    assert {"swarmsearch.agent", "swarmsearch.mapping", "swarmsearch.planning"} <= set(
        brain["source_modules"]
    )
    assert {"swarmsearch.world", "swarmsearch.sim"} <= set(brain["forbidden_modules"])


def test_import_contracts_hold():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert exe, "import-linter is a test dependency (pip install -e '.[test]')"
    proc = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "broken" in proc.stdout.lower() and "0 broken" in proc.stdout.lower()
