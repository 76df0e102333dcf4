"""The parameters the documentation names exist, and its `--set` examples are accepted.

A parameter renamed in the code and not in the prose leaves a reader with an example
that fails (or, worse, a name to search for that is not there). This reads README.md
and docs/*.md as a reader would: every `--set KEY=VALUE` must build a mission, and
every backticked dotted name of a parameter block (`search.loop`, `guidance.give_way_m
= 45.72`) must name a field of that block, a module of the package, or one of the
names below that the text itself says are gone.
"""

from __future__ import annotations

import dataclasses
import re
from functools import cache
from pathlib import Path

import pytest

from swarmsearch.cli.mission import parse_settings
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.overrides import PLAIN_TARGETS, plain_target_classes
from swarmsearch.sim.parameter_docs import block_classes
from swarmsearch.sim.runspec import RunSpec

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PACKAGE = ROOT / "src" / "swarmsearch"

HISTORICAL = {
    # docs/real-towns.md tells how the end rule's depth was given before it was renamed.
    "aimpoint.min_node_value_cells",
}


@cache
def known_parameters() -> tuple[frozenset[str], frozenset[str]]:
    """(every settable dotted name, every block name), as the --set resolver sees them."""
    # Every target of the resolver has its class (else its names would go unchecked).
    assert set(plain_target_classes()) | {"agent"} == set(PLAIN_TARGETS)
    classes = block_classes()  # the plain targets, agent, and agent's blocks
    # agent's own fields include its blocks: "agent.mapping" is the parameter echo's
    # name of a block (docs/navigation.md).
    names = {f"{head}.{f.name}" for head, cls in classes.items() for f in dataclasses.fields(cls)}
    return frozenset(names), frozenset(classes)


def _texts() -> list[tuple[str, str]]:
    return [(str(p.relative_to(ROOT)), p.read_text(encoding="utf-8")) for p in DOCS]


SET_RE = re.compile(r"--set[ =]([a-z_]+\.[a-z_0-9]+)=([^\s`),;\]]+)")
NAME_RE = re.compile(r"`(?:--set )?([a-z_]+)\.([a-z_0-9]+)(?:\s*=\s*[^`]*)?`")


def _set_examples() -> list[tuple[str, str, str]]:
    out = set()
    for where, text in _texts():
        for key, value in SET_RE.findall(text):
            for alternative in value.split("|"):  # `--set search.outline=regular|cells`
                out.add((where, key, alternative))
    return sorted(out)


def test_the_docs_give_set_examples_to_check():
    # The reader's regexes find the examples (a test over nothing would pass anyway).
    keys = {key for _, key, _ in _set_examples()}
    assert {"search.loop", "guidance.give_way_m", "height_map.resolution_m"} <= keys


@pytest.mark.parametrize(("where", "key", "value"), _set_examples())
def test_every_set_example_in_the_docs_builds_a_mission(where, key, value):
    overrides = parse_settings([f"{key}={value}"])
    if key == "search.cover_margin_m":  # a margin is checked against a cover's radius
        overrides["search.loop"] = "cover"
    spec = RunSpec(scenario="tiny", aircraft=1, fugitive="none", max_time_s=1.0)
    build_simulation(spec.with_overrides(overrides))  # raises on an unknown or bad key


def _is_module(head: str, tail: str) -> bool:
    return (PACKAGE / head / f"{tail}.py").exists() or (PACKAGE / head / tail).is_dir()


def test_every_parameter_the_docs_name_exists():
    names, blocks = known_parameters()
    unknown = []
    for where, text in _texts():
        for head, tail in NAME_RE.findall(text):
            if head not in blocks:
                continue
            dotted = f"{head}.{tail}"
            if dotted in names or dotted in HISTORICAL or _is_module(head, tail):
                continue
            if re.fullmatch(r"(py|png|md|json|csv|toml|rrd|mcap)", tail):
                continue  # a file name: `agent.py`, `separation.png`
            unknown.append(f"{where}: `{dotted}`")
    assert not unknown, "the docs name parameters that do not exist:\n" + "\n".join(unknown)


def test_the_checker_tells_a_wrong_name_from_a_right_one():
    names, blocks = known_parameters()
    assert "search.loop" in names and "guidance.give_way_m" in names
    assert "agent.plan_rate_hz" in names and "sim.dt_s" in names
    assert "search.stand_off" not in names and "aimpoint.min_node_value_cells" not in names
    assert {"search", "aimpoint", "vehicle", "laser", "agent"} <= blocks
