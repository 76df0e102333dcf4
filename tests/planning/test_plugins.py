"""Strategies from outside: a real installed distribution's ``swarmsearch.strategies``
entry point, found by importlib.metadata and flown by ``run --strategy``."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from swarmsearch.cli.main import main
from swarmsearch.errors import InputError
from swarmsearch.experiments.spec import SpecError, parse_spec
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import plugins
from swarmsearch.planning.strategies import (
    STRATEGIES,
    MappingStrategy,
    make_mapping_planner,
    strategy_names,
)
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

DOCS = Path(__file__).resolve().parents[2] / "docs" / "strategies.md"


def docs_example() -> str:
    """The complete minimal example of docs/strategies.md (its first python block), so
    that the page's code is the code this test installs and flies."""
    text = DOCS.read_text(encoding="utf-8")
    return text.split("```python\n", 1)[1].split("```", 1)[0]


# Bad factories beside the good one, for the one-line errors.
BAD_FACTORIES = """

def make_nothing(area_grid, **kwargs):
    return object()  # not a MappingStrategy


def make_broken(area_grid, **kwargs):
    raise RuntimeError("no planner today")
"""

ENTRY_POINTS = """
[swarmsearch.strategies]
mine = mine_strategy:make_planner
nothing = mine_strategy:make_nothing
broken = mine_strategy:make_broken
missing = no_such_module:make
voronoi = mine_strategy:make_planner
"""


def install(site: Path) -> Path:
    """Install the plugin distribution into ``site`` as pip lays one out: the package
    and its ``*.dist-info`` (METADATA and entry_points.txt)."""
    (site / "mine_strategy").mkdir(parents=True)
    (site / "mine_strategy" / "__init__.py").write_text(docs_example() + BAD_FACTORIES)
    info = site / "mine_strategy-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mine-strategy\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    (info / "top_level.txt").write_text("mine_strategy\n")
    return site


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The plugin installed on sys.path for this test only (module and path removed)."""
    site = install(tmp_path / "site")
    monkeypatch.setattr(plugins, "_warned", set())  # each test sees the warnings afresh
    monkeypatch.syspath_prepend(str(site))  # also invalidates the import caches
    yield site
    sys.modules.pop("mine_strategy", None)
    importlib.invalidate_caches()


# The "voronoi" plugin is shadowed on purpose; its warning is checked once, below.
pytestmark = pytest.mark.filterwarnings("ignore:strategy plugin 'voronoi'")

AREA = GridSpec((0.0, 0.0), 3.048, (20, 20))


def test_the_plugin_is_found_by_its_entry_point_and_built_ins_win(plugin):
    with pytest.warns(UserWarning, match="plugin 'voronoi' .* is ignored: a built-in"):
        names = strategy_names()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert strategy_names() == names  # warned once only
    assert names[: len(STRATEGIES)] == STRATEGIES
    assert set(names[len(STRATEGIES) :]) == {"mine", "nothing", "broken", "missing"}
    planner = make_mapping_planner("mine", AREA, aircraft_index=1, n_aircraft=2)
    assert isinstance(planner, MappingStrategy) and type(planner).__name__ == "NearestNode"
    # "voronoi" is also a plugin's name: the built-in wins.
    assert type(make_mapping_planner("voronoi", AREA)).__name__ == "MappingPlanner"
    with pytest.raises(ValueError, match=r"or a plugin \('broken', 'mine'"):
        make_mapping_planner("spiral", AREA)
    with pytest.raises(
        InputError, match="expected one of voronoi, lawnmower, frontier, partition, sweep or a plug"
    ):
        RunSpec(strategy="spiral")


@pytest.mark.parametrize(
    "name, fragment",
    [
        ("nothing", "plugin 'nothing' (mine_strategy:make_nothing) returned a object, not a Mapp"),
        ("broken", "plugin 'broken' (mine_strategy:make_broken) failed to build a planner: Runt"),
        ("missing", "plugin 'missing' (no_such_module:make) failed to load: ModuleNotFoundError"),
    ],
)
def test_a_bad_plugin_is_named_on_one_line(plugin, name, fragment):
    with pytest.raises(InputError, match=r"^strategy: ") as err:
        make_mapping_planner(name, AREA)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_a_bad_plugin_on_the_command_line_is_one_line_without_traceback(plugin, tmp_path):
    src = Path(__file__).resolve().parents[2] / "src"
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsearch", "run", "--scenario", "tiny", "--max-time", "5",
         "--strategy", "missing", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
        env={"PYTHONPATH": f"{plugin}:{src}", "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert (
        "--strategy: plugin 'missing' (no_such_module:make) failed to load"
        in (proc.stderr.strip().splitlines()[-1])
    )


def test_a_mission_flies_the_plugins_planner(plugin):
    sim = build_simulation(RunSpec(scenario="tiny", strategy="mine", max_time_s=40.0))
    assert all(type(a.mapping).__name__ == "NearestNode" for a in sim.agents)
    result = sim.run().to_dict()
    assert result["strategy"] == "mine"
    aimpoints = sys.modules["mine_strategy"].AIMPOINTS
    assert len(aimpoints) >= 10  # ~1 Hz for 40 s of mapping
    plan = sim.agents[0]._map_area.last_plan
    assert plan.reason.startswith("mapping: nearest open node")
    # The aircraft flew to what the plugin chose: its announced aimpoint is the last one.
    assert tuple(sim.agents[0]._map_area.aimpoint) == pytest.approx(aimpoints[-1][2:])


def test_run_strategy_names_the_plugin(plugin, tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["run", "--scenario", "tiny", "--strategy", "mine", "--max-time", "30"]
    assert main([*argv, "--out", str(out)]) == 0
    assert json.loads((out / "result.json").read_text())["strategy"] == "mine"
    assert sys.modules["mine_strategy"].AIMPOINTS


def test_a_sweep_spec_may_name_the_plugin(plugin):
    text = 'name = "mine"\nscenario = "tiny"\nseeds = 1\n[grid]\nspeed_fts = [20]\n'
    spec = parse_spec(text + 'strategy = ["voronoi", "mine"]\n', filename="study.toml")
    assert [p["strategy"] for p in spec.points()] == ["voronoi", "mine"]
    with pytest.raises(SpecError, match="'sweep', 'broken', 'mine"):
        parse_spec(text + 'strategy = ["nope"]\n', filename="study.toml")


def test_strategies_lists_the_built_ins_and_the_plugins(plugin, capsys):
    assert main(["strategies"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines[: len(STRATEGIES)]] == list(STRATEGIES)
    assert "mine       plugin (swarmsearch.strategies): mine_strategy:make_planner" in lines


def test_the_flight_unpickler_admits_a_plugins_classes_not_its_functions(plugin):
    # The agent's final state holds its planner, an instance of the plugin's class.
    import pickle

    from swarmsearch.flight import safe_pickle

    planner = make_mapping_planner("mine", AREA, aircraft_index=0, n_aircraft=1)
    back = safe_pickle.loads(safe_pickle.dumps(planner))
    assert type(back).__name__ == "NearestNode" and back.aircraft_index == 0
    factory = importlib.import_module("mine_strategy").make_planner
    with pytest.raises(pickle.UnpicklingError, match=r"refused class mine_strategy\.make_planner"):
        safe_pickle.loads(pickle.dumps(factory))


def test_a_plugin_strategy_flies_in_separate_processes_as_in_one(plugin, tmp_path):
    # fly: the world and each agent as processes (the agents import the plugin and send
    # their state, planner and all, back at the end): the same result as run.
    src = Path(__file__).resolve().parents[2] / "src"
    env = {"PYTHONPATH": f"{plugin}:{src}", "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}
    argv = ["--scenario", "tiny", "--aircraft", "2", "--seed", "1", "--strategy", "mine",
            "--max-time", "30", "--no-figures", "--quiet"]  # fmt: skip
    docs = []
    for command in (["run"], ["fly", "--lockstep"]):
        out = tmp_path / command[0]
        proc = subprocess.run(
            [sys.executable, "-W", "ignore", "-m", "swarmsearch", *command, *argv,
             "--out", str(out)],
            capture_output=True, text=True, timeout=240, env=env,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        doc = json.loads((out / "result.json").read_text())
        for key in ("wall_time_s", "processes", "flight"):
            doc.pop(key, None)
        docs.append(doc)
    assert docs[0]["strategy"] == "mine" and docs[0]["coverage_curve"][-1][1] > 0.3
    assert docs[1] == docs[0]
