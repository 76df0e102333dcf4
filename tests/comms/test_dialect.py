"""The generated MAVLink dialect: in step with its XML, importable on its own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from swarmsearch.comms.dialect import mavlink

DIALECT_DIR = Path(mavlink.__file__).parent


# ---------------------------------------------------------------------------------------
# The generated module
# ---------------------------------------------------------------------------------------
def test_generated_module_matches_the_xml(tmp_path, monkeypatch, capsys):
    from pymavlink.generator import mavgen

    (tmp_path / "swarmsearch.xml").write_bytes((DIALECT_DIR / "swarmsearch.xml").read_bytes())
    monkeypatch.chdir(tmp_path)
    opts = mavgen.Opts("swarmsearch_mavlink.py", wire_protocol="2.0", language="Python3")
    assert mavgen.mavgen(opts, ["swarmsearch.xml"])
    capsys.readouterr()
    regenerated = (tmp_path / "swarmsearch_mavlink.py").read_bytes()
    assert regenerated == (DIALECT_DIR / "swarmsearch_mavlink.py").read_bytes(), (
        "swarmsearch_mavlink.py is stale or edited: regenerate it (dialect/__init__.py)"
    )


def test_generated_module_imports_alone():
    # Loaded by path in an isolated interpreter: it must need nothing of swarmsearch,
    # numpy or even pymavlink (only the standard library, and fastcrc if present).
    path = DIALECT_DIR / "swarmsearch_mavlink.py"
    code = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('m', {str(path)!r})\n"
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
        "bad = [k for k in sys.modules if k.split('.')[0] in "
        "('swarmsearch', 'numpy', 'pymavlink')]\n"
        "assert not bad, bad\n"
        "print(m.MAVLINK_MSG_ID_SWARMSEARCH_TERRAIN)\n"
    )
    res = subprocess.run(
        [sys.executable, "-I", "-c", code], capture_output=True, text=True, check=False
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "43002"
