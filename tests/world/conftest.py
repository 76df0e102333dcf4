"""Fixtures for the world tests: write a scenario file, load it, catch its error."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from swarmsearch.world import ScenarioError, load_scenario


@pytest.fixture
def write_scenario(tmp_path: Path):
    """Write dedented text to ``tmp_path / name`` and return the path."""

    def write(text: str, name: str = "village.toml") -> Path:
        p = tmp_path / name
        p.write_text(textwrap.dedent(text), encoding="utf-8")
        return p

    return write


@pytest.fixture
def scenario_error(write_scenario):
    """Load TOML text that must fail; return its message, checked to be one line
    starting with the file name."""

    def run(text: str, name: str = "village.toml", *, expect_file: str | None = None) -> str:
        path = write_scenario(text, name)
        with pytest.raises(ScenarioError) as info:
            load_scenario(path)
        msg = str(info.value)
        assert "\n" not in msg, msg
        assert msg.startswith(f"{expect_file or name}: "), msg
        return msg

    return run
