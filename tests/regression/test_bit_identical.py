"""Whole missions flown through the command line give the same documents, bit for bit.

The golden files in ``golden/`` were first written by the code before the architecture
redesign (main at cc57715, with ``tests/regression/make_golden.py``) and regenerated
once on purpose since: when the vehicle link became MAVLink common (the agent reads its
estimate, and the autopilot its command, in float32 local NED; the first nine missions
kept their outcome, mapping and mission times but for ``one-frontier``, whose tie
between equally scored frontiers now breaks the other way), and again when the
separation rule learnt to survive a bad link (issue 11 item 7: each other aircraft a
region growing with its report's age, motion toward any point of it cancelled, an
altitude layer per id for a silent one; the result gained ``separation.min_3d_m`` and
``separation.time_below_commanded_3d_s`` and the parameter echo ``agent.separation``:
the one-aircraft missions keep every number and their trajectories, the pairs fly
differently, all keep their outcomes; docs/separation.md), and once more when they
were merged onto the MAVLink vehicle link together with the fugitive-found beacon
(``link.found_period_s``: no trajectory moved; the echo gained the signing fields).
``one-gps`` alone was regenerated on 2026-12-24, when the default detection became the
split method with the foliage rule (``search.detection = "split-foliage"``, issue 14,
docs/buildings.md): the other eight missions find the same buildings either way, while
on ``one-gps``'s drifted map the paper's method makes one 1,115 m^2 blob of several
buildings that the split method parts (recall 0.27 -> 0.53, mission 354 -> 314 s). A refactor must
leave every one of them unchanged: ``result.json`` whole but for ``wall_time_s`` (and
the keys listed in :data:`ADDED_KEYS`, which a later release added to the parameter
echo), and the SHA-256 of ``trajectory.csv``. A change that alters results on purpose
regenerates them (``python tests/regression/make_golden.py``) and says why in its commit.

Bit for bit, with one allowance: a float in ``result.json`` may differ from its golden
value in the last bits (relative 1e-9), because the same code on another machine or with
another release of numpy, scipy or GEOS sums and rounds in another order (measured on
2026-12-19: numpy 2.4.6 and shapely 2.2.0 moved building heights, headings and IoUs by
about 1e-14 relative, with every trajectory unchanged). The trajectory's hash stays
exact: a change of behaviour shows there, and in any integer, string or flag.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import pytest

from swarmsearch.cli.main import main

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted(p.stem for p in GOLDEN.glob("*.json"))

# Since the files were regenerated with the radio signing fields and the link's
# found_period_s: the separation rule's presume_lost_s (the majority layer rule; no
# golden mission has a teammate silent long enough to use a layer). List here a path a
# later release adds, ``*`` for every list item.
ADDED_KEYS: tuple[tuple[str, ...], ...] = (
    ("parameters", "agent", "separation", "presume_lost_s"),
    # Allocated search (issue 15 item 2): the rule and its parameters; greedy by default.
    ("run_spec", "search"),
    ("parameters", "agent", "search_rule"),
    ("parameters", "agent", "allocation"),
    # Searching while mapping (issue 15 item 3): its parameter block, off by default.
    ("parameters", "agent", "early_search"),
    # Issue 14, buildings as they are (docs/buildings.md): each detection's outline, the
    # outline IoU, split and merge errors, the method comparison, the new search options.
    ("buildings", "detected", "*", "outline"),
    ("buildings", "detected", "*", "holes"),
    ("buildings", "matches", "*", "outline_iou"),
    ("buildings", "outline_mean_iou"),
    ("buildings", "split_errors"),
    ("buildings", "merge_errors"),
    ("buildings", "split"),
    ("buildings", "merged"),
    ("buildings", "method"),
    ("buildings", "methods"),
    ("parameters", "agent", "search", "detection"),
    ("parameters", "agent", "search", "loop"),
    ("parameters", "agent", "search", "split_step_m"),
    ("parameters", "agent", "search", "split_neck_cells"),
    ("parameters", "agent", "search", "split_min_part_cells"),
    ("parameters", "agent", "search", "outline"),
    # Issue 14, navigation-aware mapping (docs/navigation.md): the own map's error
    # against the truth, the option's block (off by default) and the accuracy the
    # navigation system reports (an echo; zeros for the truth preset).
    ("mapping",),
    ("parameters", "agent", "mapping"),
    ("parameters", "agent", "nav_accuracy"),
    # Issue 15, MAP's guidance options (docs/strategies.md): the paper's by default.
    ("parameters", "agent", "guidance", "mapping"),
    ("parameters", "agent", "guidance", "pass_s"),
    ("parameters", "agent", "guidance", "viewpoint"),
    ("parameters", "agent", "guidance", "pocket_radius_m"),
    # Issue 15, the cover search path's margin and the waiting aircraft's give-way
    # (docs/strategies.md, "A search that covers"): the loop and the hold by default.
    ("parameters", "agent", "search", "cover_margin_m"),
    ("parameters", "agent", "search", "approach"),
    ("parameters", "agent", "guidance", "give_way_m"),
    ("parameters", "agent", "guidance", "give_way_speed_mps"),
    # The search path flown fast between its corners (docs/strategies.md, "Fast
    # straights"): the paper's one loop speed by default.
    ("parameters", "agent", "search", "straights"),
    # Relaying search results beyond the radio's range (docs/comms.md, "Relayed
    # results"): the paper's one hop by default.
    ("parameters", "agent", "link", "relay_results"),
    # Large hiding places searched in strips, and claims given up in SEARCH (docs/city.md,
    # "Claims given up, and large places in strips"): the paper's by default.
    ("parameters", "agent", "search", "max_place_m2"),
    ("parameters", "agent", "search", "yield_claims"),
    # The tail first (docs/city.md, "The largest block first"): off by default.
    ("parameters", "agent", "search", "tail_first"),
    # The separation rule's clearance taken at the closing speed (docs/separation.md,
    # "A clearance at the closing speed"): the own speed, as before, by default.
    ("parameters", "agent", "separation", "clearance"),
    # A set-aside place back at once when nothing else is eligible (docs/strategies.md,
    # "Standing by for a set-aside place"): no golden mission sets a place aside.
    ("parameters", "agent", "aimpoint", "early_return"),
)
"""Paths into ``result.json`` added after the golden files were written: documented
additions to the parameter echo, not changes of any result (``*``: every list item)."""

FLOAT_REL = 1e-9
FLOAT_ABS = 1e-12
"""How far a float may move with the libraries' rounding (see the module docstring)."""

CHANGED_ON_PURPOSE: dict[str, dict[tuple[str, ...], float]] = {}
"""Values a documented change altered on purpose: case -> path -> the new value."""


def _get(doc: dict, path: tuple[str, ...]):
    for key in path:
        doc = doc[key]
    return doc


def _drop(doc, path: tuple[str, ...]) -> None:
    if not path:
        return
    key, rest = path[0], path[1:]
    if key == "*":
        for item in doc if isinstance(doc, list) else ():
            _drop(item, rest)
    elif not rest:
        doc.pop(key, None)
    else:
        _drop(doc.get(key, {}), rest)


def _first_difference(a, b, where: str = "") -> str | None:
    if type(a) is not type(b):
        return f"{where or '/'}: {a!r} != {b!r}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{where}/{k}: only in {'golden' if k in a else 'this run'}"
            d = _first_difference(a[k], b[k], f"{where}/{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            d = _first_difference(x, y, f"{where}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, float) and math.isclose(a, b, rel_tol=FLOAT_REL, abs_tol=FLOAT_ABS):
        return None
    return None if a == b else f"{where}: {a!r} != {b!r}"


def test_the_comparison_forgives_rounding_and_nothing_else():
    assert _first_difference({"x": [0.8035810815255385]}, {"x": [0.803581081525509]}) is None
    assert _first_difference({"x": 0.80358108}, {"x": 0.80358109}) == "/x: 0.80358108 != 0.80358109"
    assert _first_difference({"n": 3}, {"n": 4}) == "/n: 3 != 4"
    assert _first_difference({"m": "CORRAL"}, {"m": "LOITER"}) is not None
    assert _first_difference({"x": 1.0}, {"x": 1}) is not None  # a type change is a change


def test_the_golden_set_covers_the_promised_missions():
    assert len(CASES) >= 6
    argvs = [json.loads((GOLDEN / f"{c}.json").read_text())["argv"] for c in CASES]
    flat = [" ".join(a) for a in argvs]
    assert any("--aircraft 1" in a for a in flat) and any("--aircraft 2" in a for a in flat)
    assert any("camera" in a for a in flat) and any("laser,camera" in a for a in flat)
    assert any("serial-900mhz" in a and "--loss" in a for a in flat)
    assert any("--nav gps" in a for a in flat)


@pytest.mark.parametrize("case", CASES)
def test_mission_is_bit_identical_to_its_golden(case, tmp_path):
    golden = json.loads((GOLDEN / f"{case}.json").read_text())
    out = tmp_path / case
    assert main(["run", *golden["argv"], "--no-figures", "--quiet", "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    doc.pop("wall_time_s")
    for path in ADDED_KEYS:  # also from a golden regenerated since they were added
        _drop(doc, path)
        _drop(golden["result"], path)
    for path, value in CHANGED_ON_PURPOSE.get(case, {}).items():
        assert _get(doc, path) == value, path
        _drop(doc, path)
        _drop(golden["result"], path)
    assert _first_difference(golden["result"], doc) is None
    trajectory = hashlib.sha256((out / "trajectory.csv").read_bytes()).hexdigest()
    assert trajectory == golden["trajectory_sha256"]
