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


def test_only_viz_may_import_matplotlib():
    # The forbidden contract lists its sources one by one (import-linter cannot say
    # "all but viz"): every module and package of swarmsearch but viz must be there, so
    # a new one cannot slip past the rule.
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert config["tool"]["importlinter"]["include_external_packages"] is True
    contracts = config["tool"]["importlinter"]["contracts"]
    rule = next(c for c in contracts if "matplotlib" in c.get("forbidden_modules", []))
    package = ROOT / "src" / "swarmsearch"
    names = {
        f"swarmsearch.{p.stem}"
        for p in package.iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").is_file()
    }
    assert set(rule["source_modules"]) == names - {"swarmsearch.viz"}
    # The recording libraries (the optional view extra) follow the same rule.
    record = next(c for c in contracts if "rerun" in c.get("forbidden_modules", []))
    assert set(record["forbidden_modules"]) == {"rerun", "foxglove", "mcap"}
    assert set(record["source_modules"]) == names - {"swarmsearch.viz"}
    # Only world's point-in-polygon tests (matplotlib.path) are waived, module by module.
    assert all(i.startswith("swarmsearch.world.") for i in rule.get("ignore_imports", []))
    # The RL libraries (the optional rl extra) only in rl: every other module listed.
    learn = next(c for c in contracts if "pettingzoo" in c.get("forbidden_modules", []))
    assert set(learn["forbidden_modules"]) == {"pettingzoo", "gymnasium"}
    assert set(learn["source_modules"]) == names - {"swarmsearch.rl"}
