"""Experiment specs: the file contract, its errors, the points and their keys."""

import json
import shutil
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.experiments.spec import (
    PARAMETER_KEYS,
    Spec,
    SpecError,
    builtin_specs,
    canonical_json,
    check_overrides,
    load_spec,
    parse_spec,
    point_key,
)
from swarmsearch.world import load_scenario

CONTRACT = """
name = "my-study"
scenario = "mckenna"              # a built-in name or a path relative to this file
seeds = 5                         # a count (seeds 0..4) or a list [0, 3, 7]
[grid]                            # every combination of these lists is run
speed_fts = [5, 10, 15, 20, 25, 30]   # or speed_mps = [...]
aircraft = [1, 2]
strategy = ["voronoi"]            # later: "lawnmower", "frontier"
[fixed]                           # the same for every run
max_time = 1800
network = "serial-900mhz"
"""


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_the_contract_example_loads_and_expands(tmp_path):
    spec = load_spec(write(tmp_path, CONTRACT))
    assert spec.name == "my-study" and spec.scenarios == ("mckenna",)
    assert spec.seeds == (0, 1, 2, 3, 4)
    assert spec.size == 6 * 2 * 1 * 5 == len(spec.points())
    first, second, last = spec.points()[0], spec.points()[1], spec.points()[-1]
    assert first == {
        "scenario": "mckenna",
        "max_time": 1800,
        "network": "serial-900mhz",
        "speed_fts": 5,
        "aircraft": 1,
        "strategy": "voronoi",
        "seed": 0,
    }
    # seeds innermost, then the grid keys in file order (the last varies fastest)
    assert second == {**first, "seed": 1}
    assert spec.points()[5] == {**first, "aircraft": 2}
    assert spec.points()[10] == {**first, "speed_fts": 10}
    assert last == {**first, "speed_fts": 30, "aircraft": 2, "seed": 4}
    assert spec.path == (tmp_path / "study.toml").resolve()
    assert spec.text.startswith("\nname = ")


def test_points_order_with_scenario_list_and_seed_list(tmp_path):
    spec = parse_spec(
        'scenario = ["tiny", "mckenna"]\nseeds = [7, 3]\n'
        "[grid]\nspeed_mps = [2.5, 5]\n[fixed]\naircraft = 2\n"
    )
    got = [(p["scenario"], p["speed_mps"], p["seed"]) for p in spec.points()]
    assert got == [
        ("tiny", 2.5, 7),
        ("tiny", 2.5, 3),
        ("tiny", 5, 7),
        ("tiny", 5, 3),
        ("mckenna", 2.5, 7),
        ("mckenna", 2.5, 3),
        ("mckenna", 5, 7),
        ("mckenna", 5, 3),
    ]
    assert all(p["aircraft"] == 2 for p in spec.points())
    assert spec.points() == spec.points()  # deterministic
    assert spec.size == 8


def test_a_spec_without_grid_is_one_point_per_seed():
    spec = parse_spec('scenario = "tiny"\nseeds = 3\n[fixed]\nspeed_fts = 20')
    assert [p["seed"] for p in spec.points()] == [0, 1, 2] and spec.grid == {}


def test_builtin_specs():
    assert {"paper-table1", "tiny"} <= set(builtin_specs())
    paper = load_spec("paper-table1")
    assert paper.grid["speed_fts"] == (5, 10, 15, 20, 25, 30)
    assert paper.grid["aircraft"] == (1, 2)
    assert paper.scenarios == ("mckenna",) and paper.fixed["strategy"] == "voronoi"
    assert len(paper.seeds) >= 5  # enough for a confidence interval
    assert paper.size == 12 * len(paper.seeds)
    tiny = load_spec("tiny")
    assert tiny.size == 2 and tiny.fixed["max_time"] == 120


# -- keys ---------------------------------------------------------------------------------


def test_point_key_is_a_fixed_literal():
    # These literals must never change: they name the run files of existing sweeps.
    assert point_key({"scenario": "tiny", "speed_fts": 20, "seed": 0}) == "f3f108675b061839"
    point = {
        "scenario": "mckenna",
        "speed_fts": 15,
        "aircraft": 2,
        "strategy": "voronoi",
        "max_time": 1800,
        "network": "serial-900mhz",
        "loss": 0.05,
        "search.standoff_m": 7.5,
        "seed": 3,
    }
    assert point_key(point) == "59087ea6bb72a0c2"
    assert canonical_json(point) == (
        '{"aircraft":2,"loss":0.05,"max_time":1800,"network":"serial-900mhz",'
        '"scenario":"mckenna","search.standoff_m":7.5,"seed":3,"speed_fts":15,'
        '"strategy":"voronoi"}'
    )


def test_point_key_ignores_order_and_whole_float_spelling():
    a = {"scenario": "tiny", "speed_fts": 20, "max_time": 120, "seed": 1}
    b = {"seed": 1, "max_time": 120.0, "speed_fts": 20.0, "scenario": "tiny"}
    assert point_key(a) == point_key(b)
    assert len(point_key(a)) == 16 and int(point_key(a), 16) >= 0


def test_point_keys_are_distinct_across_a_spec():
    spec = load_spec("paper-table1")
    keys = [point_key(p) for p in spec.points()]
    assert len(set(keys)) == len(keys) == spec.size


values = st.one_of(
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.text(max_size=8),
    st.booleans(),
)


@given(st.dictionaries(st.sampled_from((*PARAMETER_KEYS, "seed")), values, min_size=1))
def test_changing_any_value_changes_the_key(point):
    key = point_key(point)
    assert point_key(dict(reversed(point.items()))) == key
    for name, value in point.items():
        changed = dict(point)
        changed[name] = [value]  # a different JSON value whatever the original
        assert point_key(changed) != key
        changed[name] = "other" if value != "other" else "another"
        assert point_key(changed) != key


def test_spec_digest_is_stable_and_content_based():
    text = 'name = "d"\nscenario = "tiny"\nseeds = 2\n[grid]\nspeed_fts = [10, 20]\n'
    assert parse_spec(text).digest() == parse_spec("# comment\n" + text).digest()
    assert parse_spec(text).digest() != parse_spec(text.replace("20]", "25]")).digest()


# -- paths and dotted parameters ----------------------------------------------------------


def test_scenario_path_is_relative_to_the_spec_file(tmp_path):
    sub = tmp_path / "scenarios"
    sub.mkdir()
    shutil.copy(load_scenario("tiny").path, sub / "small.toml")
    spec_dir = tmp_path / "studies"
    spec_dir.mkdir()
    path = write(
        spec_dir, 'scenario = "../scenarios/small.toml"\nseeds = 1\n[fixed]\nspeed_fts = 9'
    )
    spec = load_spec(path)
    assert spec.scenarios == (str((sub / "small.toml").resolve()),)
    assert Path(spec.points()[0]["scenario"]).is_file()


def test_dotted_parameters_quoted_or_as_sub_tables():
    spec = parse_spec(
        'scenario = "tiny"\nseeds = 1\n'
        '[grid]\nspeed_fts = [20]\n"aimpoint.distance_weight" = [0.5, 0.8]\n'
        "search.standoff_m = [6.0, 7.0]\n"
        "[fixed.vehicle]\nyaw_rate_max_rad_s = 0.4\n"
    )
    assert spec.grid["search.standoff_m"] == (6.0, 7.0)
    assert spec.fixed == {"vehicle.yaw_rate_max_rad_s": 0.4}
    assert spec.size == 4
    assert {p["aimpoint.distance_weight"] for p in spec.points()} == {0.5, 0.8}


def test_check_overrides_reaches_every_block():
    check_overrides(
        {
            "search.standoff_m": 7.0,
            "aimpoint.distance_weight": 0.8,
            "agent.separation_m": 30.0,
            "vehicle.yaw_rate_max_rad_s": 0.4,
            "laser.mount_pitch_deg": 28.0,
            "camera.hfov_deg": 60.0,
            "sim.dt_s": 0.02,
            "navigation.horizontal_sigma_m": 1.0,
        }
    )
    with pytest.raises(ValueError, match=r"laser\.no_such"):
        check_overrides({"laser.no_such": 1})
    with pytest.raises(ValueError, match=r"NavigationParams\.yaw_sigma_rad"):
        check_overrides({"navigation.yaw_sigma_rad": -1})


def test_nav_is_a_grid_key():
    spec = parse_spec(GRID + 'nav = ["truth", "gps"]\n[fixed]\n"navigation.yaw_sigma_rad" = 0.01')
    assert "nav" in PARAMETER_KEYS
    assert [(p["nav"], p["seed"]) for p in spec.points()] == [
        ("truth", 0),
        ("truth", 1),
        ("gps", 0),
        ("gps", 1),
    ]


def test_fugitive_is_a_grid_key():
    spec = parse_spec(BASE + '[grid]\nspeed_fts = [20]\nfugitive = [2, "none", "seed"]')
    assert "fugitive" in PARAMETER_KEYS
    assert [p["fugitive"] for p in spec.points()] == [2, 2, "none", "none", "seed", "seed"]


# -- errors -------------------------------------------------------------------------------

BASE = 'scenario = "tiny"\nseeds = 2\n'
GRID = BASE + "[grid]\nspeed_fts = [20]\n"
SPEED = "\n[grid]\nspeed_fts = [20]"
TINY = 'scenario = "tiny"\n'


@pytest.mark.parametrize(
    "text, message",
    [
        ("scenario = [", "study.toml: invalid TOML"),
        (
            GRID + "speed = 5\n[fixed]\n",
            "study.toml: grid.speed: unknown key (did you mean 'speed_",
        ),
        ('speed_fts = 5\nscenario = "tiny"\nseeds = 1', "study.toml: speed_fts: unknown key"),
        ('scenario = "tiny"\nseeds = 1\ncomment = 1', "study.toml: comment: unknown key"),
        (GRID + "aircrafts = [1]", "grid.aircrafts: unknown key (did you mean 'aircraft'?"),
        (GRID + 'scenario = ["tiny"]', "grid.scenario: unknown key (expected one of"),
        (GRID + "aircraft = [1.5]", "grid.aircraft[0]: expected a whole number >= 1, got 1.5"),
        (GRID + "aircraft = [true]", "grid.aircraft[0]: expected a whole number >= 1, got true"),
        (GRID + "aircraft = [2, 300]", "grid.aircraft[1]: expected a whole number from 1 to 254"),
        (GRID + "aircraft = 2", "grid.aircraft: expected a non-empty list of values"),
        (GRID + "aircraft = []", "grid.aircraft: expected a non-empty list of values"),
        (
            GRID + "aircraft = [1, 2, 1]",
            "grid.aircraft[2]: 1 is the same value as grid.aircraft[0]",
        ),
        (BASE + "[grid]\nspeed_fts = [20, 20.0]", "grid.speed_fts[1]: 20.0 is the same value"),
        (BASE + "[grid]\nspeed_fts = [5, -5]", "grid.speed_fts[1]: expected a positive number"),
        (
            BASE + '[grid]\nspeed_fts = ["fast"]',
            'grid.speed_fts[0]: expected a positive number, got "fast"',
        ),
        (
            BASE + "[grid]\nspeed_fts = [5]\n[fixed]\nspeed_mps = 2",
            "fixed.speed_mps: give speed_fts or speed_mps, not both",
        ),
        (BASE + "[grid]\naircraft = [1]", "study.toml: grid: missing the speed"),
        (GRID + "[fixed]\nspeed_fts = 20", "grid.speed_fts: also in [fixed]"),
        (GRID + '[fixed]\nstrategy = "no-such"', "fixed.strategy: expected one of 'voronoi'"),
        (
            GRID + '[fixed]\nnetwork = "wifi"',
            "fixed.network: expected a network preset, one of ideal",
        ),
        (GRID + "[fixed]\nloss = 1.5", "fixed.loss: expected a probability in [0, 1], got 1.5"),
        (GRID + "[fixed]\nlatency = -1", "fixed.latency: expected a number of seconds >= 0"),
        (GRID + "[fixed]\nbandwidth = 0", "fixed.bandwidth: expected a positive number, got 0"),
        (GRID + "[fixed]\nmax_time = 0", "fixed.max_time: expected a positive number, got 0"),
        (
            GRID + '[fixed]\nnetwork = "none"\nloss = 0.5',
            "fixed.loss: network.preset: 'none' delivers nothing",
        ),
        (
            GRID + '[fixed]\nsensors = "laser,sonar"',
            "fixed.sensors: expected a comma-separated list of laser",
        ),
        (
            GRID + '[fixed]\nfugitive_emerges = "never"',
            "fixed.fugitive_emerges: expected one of 'search', 'any'",
        ),
        (
            GRID + '[fixed]\nnav = "rtk"',
            'fixed.nav: expected a navigation preset, one of truth, dgps, gps, got "rtk"',
        ),
        (GRID + 'nav = ["gps", ["dgps"]]', "grid.nav[1]: expected a navigation preset, one of"),
        (
            GRID + '[fixed]\n"navigation.horizontal_sigma_m" = -2.0',
            "fixed.navigation.horizontal_sigma_m: NavigationParams.horizontal_sigma_m: expected",
        ),
        (
            GRID + '[fixed]\n"search.no_such" = 1',
            "fixed.search.no_such: unknown parameter (expected one of",
        ),
        (GRID + '[fixed]\n"warp.factor" = 9', "fixed.warp.factor: unknown block 'warp' (expected"),
        (GRID + '[fixed]\nnetwork = ["wifi"]', "fixed.network: expected a network preset"),
        (GRID + '[fixed]\nfugitive = "attic"', "fixed.fugitive: expected a building index"),
        (GRID + "fugitive = [0, true]", "grid.fugitive[1]: expected a building index"),
        (
            GRID + "fugitive = [0, 3]",
            "fugitive: expected a building index from 0 to 2 (the scenario has 3 buildings), "
            "got 3 (scenario tiny)",
        ),
        (GRID + "[fixed]\nstrategy = {a = 1}", "fixed.strategy: expected one of"),
        (GRID + "[fixed]\nfugitive_emerges = [1]", "fixed.fugitive_emerges: expected one of"),
        (GRID + '[fixed]\n"search.standoff_m" = -1.0', "fixed.search.standoff_m: "),
        (GRID + '"vehicle.yaw_rate_max_rad_s" = [0.4, -1.0]', "grid.vehicle.yaw_rate_max_rad_s: "),
        (GRID + '[fixed]\n"a.b.c" = 1', "fixed.a.b.c: unknown key"),
        (
            GRID + "[fixed]\nsearch = {standoff_m = {x = 1}}",
            "fixed.search.standoff_m: expected a value",
        ),
        ("seeds = 1" + SPEED, "study.toml: scenario: missing required field"),
        (
            'scenario = "nowhere"\nseeds = 1' + SPEED,
            "study.toml: scenario: unknown scenario 'nowhere': not a built-in",
        ),
        (
            "scenario = 3\nseeds = 1" + SPEED,
            "study.toml: scenario: expected a built-in scenario name",
        ),
        (
            "scenario = []\nseeds = 1" + SPEED,
            "study.toml: scenario: expected a scenario name or path",
        ),
        (
            'scenario = ["tiny", "tiny"]\nseeds = 1' + SPEED,
            "study.toml: scenario[1]: scenario 'tiny' is listed twice",
        ),
        (
            'scenario = "bad.toml"\nseeds = 1' + SPEED,
            "study.toml: scenario: scenario 'bad.toml' does not load: bad.toml: area.min: missing",
        ),
        (TINY + SPEED, "study.toml: seeds: missing required field"),
        (TINY + "seeds = 0" + SPEED, "study.toml: seeds: expected a count from 1 to 1,000,000"),
        # Found by the fuzz test: a huge count tried to build the list (MemoryError).
        (TINY + "seeds = 4367292110" + SPEED, "study.toml: seeds: expected a count from 1 to"),
        (
            TINY + "seeds = 1000\n[grid]\nspeed_fts = " + str(list(range(1, 1002))),
            "study.toml: grid: expected at most 1,000,000 runs (seeds x grid), got 1,001,000",
        ),
        ('scenario = "\\u0000"\nseeds = 1' + SPEED, "study.toml: scenario: expected a"),
        (
            TINY + 'seeds = "five"' + SPEED,
            "study.toml: seeds: expected a count from 1 to 1,000,000 or a non-empty list",
        ),
        (
            TINY + "seeds = []" + SPEED,
            "study.toml: seeds: expected a count from 1 to 1,000,000 or a non-empty list",
        ),
        (
            TINY + "seeds = [0, -2]" + SPEED,
            "study.toml: seeds[1]: expected a whole number >= 0, got -2",
        ),
        (TINY + "seeds = [4, 4]" + SPEED, "study.toml: seeds: seed 4 is listed twice"),
        ('name = "my study"\n' + GRID, "study.toml: name: expected a name of letters"),
        ("description = 3\n" + GRID, "study.toml: description: expected a string, got 3"),
        (BASE + "grid = 3", "study.toml: grid: expected a table [grid], got 3"),
        # not a finite number: refused everywhere (a NaN could not even be hashed)
        (BASE + "[grid]\nspeed_fts = [inf]", "grid.speed_fts[0]: expected a positive number"),
        (GRID + "[fixed]\nlatency = inf", "fixed.latency: expected a number of seconds >= 0"),
        (GRID + "[fixed]\nloss = nan", "fixed.loss: expected a probability in [0, 1], got nan"),
        (
            GRID + '[fixed]\n"search.standoff_m" = nan',
            "fixed.search.standoff_m: expected a finite number, string, boolean or a list",
        ),
        (
            GRID + '"laser.layers_deg" = [[0.0, inf]]',
            "grid.laser.layers_deg[0]: expected a finite number, string, boolean or a list",
        ),
        # a dotted parameter of the wrong type names the key as the spec wrote it
        (
            GRID + '[fixed]\n"search.standoff_m" = "far"',
            'fixed.search.standoff_m: expected a finite number, got "far"',
        ),
        (
            GRID + '"laser.mount_offset_m" = [[1, 0]]',
            "grid.laser.mount_offset_m: expected a list of 3 finite numbers, got [1, 0]",
        ),
    ],
)
def test_mistakes_are_one_line_errors_naming_file_and_field(tmp_path, text, message):
    write(tmp_path, "[area]\n", "bad.toml")  # a scenario file that does not load
    with pytest.raises(SpecError) as err:
        load_spec(write(tmp_path, text))
    msg = str(err.value)
    assert message in msg, msg
    assert "\n" not in msg and msg.startswith("study.toml: ")
    assert isinstance(err.value, ValueError)


@pytest.mark.parametrize(
    "name, message",
    [
        ("no-such-study", "no-such-study: unknown spec: not a built-in (one of "),
        ("missing.toml", "missing.toml: cannot read the spec file: no such file"),
    ],
)
def test_load_spec_names_a_missing_spec(tmp_path, monkeypatch, name, message):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SpecError, match="^" + message.replace("(", r"\(")):
        load_spec(name)


def test_load_spec_of_a_directory_or_binary_file(tmp_path):
    with pytest.raises(SpecError, match="is a directory"):
        load_spec(tmp_path)
    bad = tmp_path / "bin.toml"
    bad.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SpecError, match=r"bin\.toml: expected UTF-8 text"):
        load_spec(bad)


def test_spec_is_frozen():
    spec = parse_spec(GRID)
    with pytest.raises(AttributeError):
        spec.name = "x"  # type: ignore[misc]
    assert isinstance(spec, Spec) and json.loads(canonical_json(spec.points()))


@pytest.mark.parametrize(
    "name", ["baselines", "scales", "camera-vs-laser", "hiding-places", "real-towns"]
)
def test_every_builtin_study_loads_and_expands(name):
    spec = load_spec(name)
    points = spec.points()
    assert len(points) == spec.size > 0
    assert len({point_key(p) for p in points}) == len(points)
