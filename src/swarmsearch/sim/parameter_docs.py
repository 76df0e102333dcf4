"""The reference of every parameter ``--set`` takes, read from the records themselves.

Each settable record (:mod:`swarmsearch.sim.overrides` lists them) documents its fields
in a numpydoc ``Attributes`` section; this module reads those sections, so the reference
(``swarmsearch parameters``, ``docs/parameters.md``) cannot drift from the code: a field
added without a description fails a test, and the Markdown file is regenerated from here
(``swarmsearch parameters --markdown > docs/parameters.md``) and checked against it.

Defaults are the records' own. A run fills a few of them from its mission before any
override (:data:`SET_BY_THE_RUN`): those are shown with what sets them.
"""

from __future__ import annotations

import dataclasses
import re
import textwrap
import typing
from dataclasses import MISSING, dataclass
from typing import Any

__all__ = ["SET_BY_THE_RUN", "ParameterDoc", "block_classes", "markdown", "parameter_docs"]

SET_BY_THE_RUN: dict[str, str] = {
    "aimpoint.view_range_m": "The run sets it from the sensor's geometry at the mapping "
    "altitude: the laser's, else the camera's",
    "agent.swath_m": "The run sets it from the sensor's swath at the mapping altitude",
    "early_search.enabled": "The run sets it from --search-while-mapping",
    "nav_accuracy": "The run sets the block from the navigation preset (--nav)",
}
"""Parameters a run fills from its mission before the overrides: an override still
applies, after it. (The fields it owns outright, which ``--set`` refuses, are
:data:`swarmsearch.agent.config.MISSION_FIELDS`.)"""

_ENTRY = re.compile(r"^(?P<names>[A-Za-z_][\w, ]*?)\s*:\s*(?P<kind>.+)$")
_ROLE = re.compile(r":[a-z]+:`(?P<tilde>~?)(?P<target>[^`]+)`")


def _plain(text: str) -> str:
    """A docstring's reStructuredText as Markdown: roles as code (``~`` keeps the last
    name, as Sphinx shows it), double backticks as single."""

    def role(m: re.Match) -> str:
        target = m["target"].rsplit(".", 1)[-1] if m["tilde"] else m["target"]
        return f"`{target}`"

    return _ROLE.sub(role, text).replace("``", "`")


@dataclass(frozen=True)
class ParameterDoc:
    """One settable parameter: ``block.name``, its type, default and description."""

    block: str
    name: str
    kind: str
    default: Any
    text: str
    note: str = ""

    @property
    def key(self) -> str:
        """The dotted name ``--set`` takes."""
        return f"{self.block}.{self.name}"

    @property
    def default_text(self) -> str:
        """The default as a TOML value would write it."""
        return _toml(self.default)


def block_classes() -> dict[str, type]:
    """Every ``--set`` prefix and its record: the plain targets, ``agent`` and each of
    :class:`~swarmsearch.agent.config.AgentConfig`'s parameter blocks, in that order."""
    from swarmsearch.agent.config import AgentConfig
    from swarmsearch.sim.overrides import plain_target_classes

    out = dict(plain_target_classes())
    out["agent"] = AgentConfig
    hints = typing.get_type_hints(AgentConfig)
    for f in dataclasses.fields(AgentConfig):
        cls = hints[f.name]
        if isinstance(cls, type) and dataclasses.is_dataclass(cls):
            out[f.name] = cls
    return out


def _attribute_texts(cls: type) -> dict[str, tuple[str, str]]:
    """``name -> (type as documented, description)`` from the numpydoc ``Attributes``
    (or ``Parameters``) section of ``cls``'s docstring; one entry may name several
    fields (``area_min, area_max : tuple of float``)."""
    doc = textwrap.dedent((cls.__doc__ or "").split("\n", 1)[-1])
    lines = doc.splitlines()
    out: dict[str, tuple[str, str]] = {}
    i = 0
    while i < len(lines):
        if lines[i].strip() in ("Attributes", "Parameters") and set(
            lines[i + 1].strip() if i + 1 < len(lines) else ""
        ) == {"-"}:
            i += 2
            while i < len(lines):
                line = lines[i]
                if line and not line.startswith(" "):
                    m = _ENTRY.match(line.strip())
                    if m is None:
                        break  # the next section, or prose after the list
                    body: list[str] = []
                    i += 1
                    while i < len(lines) and (not lines[i] or lines[i].startswith(" ")):
                        body.append(lines[i].strip())
                        i += 1
                    text = _plain(" ".join(" ".join(body).split()))
                    for name in m["names"].split(","):
                        out[name.strip()] = (m["kind"].strip(), text)
                    continue
                if line.strip() and set(line.strip()) == {"-"}:
                    break
                i += 1
        i += 1
    return out


def _default(f: dataclasses.Field) -> Any:
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


def parameter_docs() -> list[ParameterDoc]:
    """Every parameter ``--set`` takes, block by block in :func:`block_classes` order
    and field by field in the record's order. Blocks of ``agent`` appear as blocks, not
    as fields of ``agent``; the fields a run owns (``MISSION_FIELDS``) are left out."""
    from swarmsearch.agent.config import MISSION_FIELDS

    docs: list[ParameterDoc] = []
    for block, cls in block_classes().items():
        texts = _attribute_texts(cls)
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            hint = hints[f.name]
            if isinstance(hint, type) and dataclasses.is_dataclass(hint):
                continue  # a block of its own
            if block == "agent" and f.name in MISSION_FIELDS:
                continue
            kind, text = texts.get(f.name, ("", ""))
            key = f"{block}.{f.name}"
            note = SET_BY_THE_RUN.get(key, SET_BY_THE_RUN.get(block, ""))
            docs.append(ParameterDoc(block, f.name, kind, _default(f), text, note))
    return docs


def _toml(value: Any) -> str:
    if value is MISSING:
        return "(required)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if value is None:
        return "(none)"  # TOML has no null: such a default is only the record's
    return str(value)


def markdown() -> str:
    """``docs/parameters.md``: a table per block (name, default, description)."""
    docs = parameter_docs()
    classes = block_classes()
    out = [
        "# Parameters",
        "",
        "Every parameter `--set NAME=VALUE` takes (on `run` and `fly`, and as a quoted",
        "dotted key of an experiment spec's `[grid]` or `[fixed]`, docs/experiments.md),",
        "generated from the records' docstrings by `swarmsearch parameters --markdown`",
        "(a test fails when this file and the code disagree). Values are TOML; lengths",
        "are metres, times seconds, angles as each name says. A value is checked by its",
        "record: a wrong type or an impossible value is one line naming the key.",
        "",
        "A run owns its mission fields (`agent.aircraft_id`, the area, `agent.speed_mps`,",
        "`agent.sensors`, `agent.strategy`, `agent.search_rule`, `agent.team_size`,",
        "`agent.ground_reference_m`): they come from `--speed`, `--sensors`, `--strategy`,",
        "`--search`, `--aircraft` and the scenario, and `--set` refuses them.",
        "",
    ]
    for block, cls in classes.items():
        rows = [d for d in docs if d.block == block]
        if not rows:
            continue
        out += [f"## `{block}`: {cls.__name__}", ""]
        summary = _plain((cls.__doc__ or "").strip().splitlines()[0].strip())
        if summary:
            out += [summary, ""]
        out += ["| name | default | description |", "|---|---|---|"]
        for d in rows:
            text = d.text.replace("|", "\\|")
            if d.note:
                text += f" *({d.note}.)*"
            out.append(f"| `{d.key}` | `{d.default_text}` | {text} |")
        out.append("")
    return "\n".join(out)
