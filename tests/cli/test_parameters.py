"""`swarmsearch parameters` and docs/parameters.md: every `--set` key, from the code."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import pytest

from swarmsearch.agent.config import MISSION_FIELDS, AgentConfig
from swarmsearch.cli.main import main
from swarmsearch.experiments.spec_params import check_overrides
from swarmsearch.sim.parameter_docs import block_classes, markdown, parameter_docs

ROOT = Path(__file__).resolve().parents[2]


def test_docs_parameters_md_is_the_generated_reference():
    # Regenerate with: swarmsearch parameters --markdown > docs/parameters.md
    assert (ROOT / "docs" / "parameters.md").read_text() == markdown()


def test_every_settable_field_is_listed_once_with_a_description():
    docs = parameter_docs()
    keys = [d.key for d in docs]
    assert len(keys) == len(set(keys))
    missing = [d.key for d in docs if not d.text]
    assert not missing, f"fields without a docstring entry: {missing}"
    # Every field of every record is there, but the blocks (listed as blocks) and
    # the mission fields a run owns.
    expected = set()
    for block, cls in block_classes().items():
        for f in dataclasses.fields(cls):
            if block == "agent" and (f.name in MISSION_FIELDS or f.name in block_classes()):
                continue
            expected.add(f"{block}.{f.name}")
    assert set(keys) == expected
    assert MISSION_FIELDS.keys() <= {f.name for f in dataclasses.fields(AgentConfig)}


def test_each_default_as_shown_is_a_value_set_accepts():
    for d in parameter_docs():
        if d.default is None:  # shown as (none): TOML cannot write it
            assert d.default_text == "(none)"
            continue
        value = tomllib.loads(f"v = {d.default_text}")["v"]
        check_overrides({d.key: value})  # raises on a key or value it refuses


def test_the_docstrings_markup_is_read_as_markdown():
    text = {d.key: d.text for d in parameter_docs()}
    # :func:`~swarmsearch.planning.base.depth_cells` is shown as Sphinx shows it.
    assert "`depth_cells`" in text["aimpoint.min_node_value_m"]
    assert ":func:" not in markdown() and "``" not in markdown()


def test_one_block_one_parameter_and_mistakes(capsys):
    assert main(["parameters", "aimpoint"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("[aimpoint]  (AimpointParams)\n")
    assert "  aimpoint.early_return = true\n" in out and "[search]" not in out
    assert main(["parameters", "link.relay_results"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1] == "  link.relay_results = false" and len(out) >= 3
    # A run-set note is shown where the run fills the value.
    assert main(["parameters", "aimpoint.view_range_m"]) == 0
    assert "The run sets it from the sensor" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["parameters", "serch"], "serch: unknown block (did you mean 'search'?"),
        (["parameters", "search.stand_off"], "search.stand_off: unknown parameter"),
        (["parameters", "agent.speed_mps"], "agent.speed_mps: unknown parameter"),
        (["parameters", "search", "--markdown"], "--markdown prints every block"),
    ],
)
def test_a_wrong_name_is_one_line(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0], err
