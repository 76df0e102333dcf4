"""Experiment specs: a TOML file naming a scenario, a grid of parameters and the seeds.

A spec describes a parameter study; :meth:`Spec.points` expands it into one point (a
flat dict of parameters) per run, and :func:`point_key` names each point by a stable
hash, which :mod:`swarmsearch.experiments.sweep` uses as the run's file name.

Spec file schema
----------------
.. code-block:: toml

    name = "my-study"                 # optional, default: the file name; [A-Za-z0-9._-]
    description = "one line"          # optional
    scenario = "mckenna"              # a built-in name or a path relative to this file;
                                      # or a list of them (the outermost grid dimension)
    seeds = 5                         # a count (seeds 0..4) or a list [0, 3, 7]
    record = [0]                      # optional: a Rerun recording of the runs of these
                                      # seeds (runs/<key>.rrd); true: of every run
    [grid]                            # every combination of these lists is run
    speed_fts = [5, 10, 15, 20, 25, 30]   # or speed_mps = [...]
    aircraft = [1, 2]
    strategy = ["voronoi"]
    [fixed]                           # the same for every run
    max_time = 1800
    network = "serial-900mhz"
    "search.standoff_m" = 7.0         # any dataclass parameter by dotted name

Keys of ``[grid]`` (each a non-empty list of distinct values) and ``[fixed]`` (one
value); a key may be in one of the two tables, not both:

======================  ===============================================================
``speed_fts``           commanded search speed, ft/s (> 0)
``speed_mps``           the same in m/s; exactly one of the two, in grid or fixed
``aircraft``            team size (whole number >= 1; default: the scenario's)
``strategy``            mapping strategy: ``"voronoi"`` (the paper's) or a baseline
``search``              next hiding place: ``"greedy"`` (the paper's, default) or
                        ``"allocated"`` (:mod:`swarmsearch.planning.allocation`)
``sensors``             ``"laser"``, ``"camera,laser"``, ...: one per aircraft, the last
                        repeated (each ``laser``, ``camera`` or ``laser+camera``)
``network``             a network preset (:data:`swarmsearch.comms.presets.PRESETS`)
``loss``                frame loss probability in [0, 1], replacing the preset's
``latency``             link latency, s (>= 0)
``bandwidth``           channel rate, bit/s (> 0)
``max_time``            simulated time limit, s (> 0; default 1800)
``until``               ``"mission"`` (default) or ``"mapped"``: stop each run once
                        every aircraft has mapped and made its building list
``fugitive_emerges``    ``"search"`` or ``"any"`` (:class:`~swarmsearch.sim.simulation.SimConfig`)
``fugitive_moves``      ``true``: he runs between buildings unseen (docs/fugitive.md)
``fugitive_speed``      his running speed, m/s (> 0), replacing the scenario's
                        ``[fugitive] speed``; only with ``fugitive_moves = true``
``fugitive_rate``       how often he decides to run, per s (>= 0), replacing
                        ``[fugitive] move_rate``; only with ``fugitive_moves = true``
``search_while_mapping`` ``true``: search completely mapped buildings while mapping
                        (:mod:`swarmsearch.agent.early_search`)
``fugitive``            where he hides: a building index of the scenario, ``"seed"``
                        (drawn from the run's seed, the default) or ``"none"`` (nobody)
``nav``                 navigation error preset: ``"truth"`` (default), ``"dgps"``, ``"gps"``
                        (:data:`swarmsearch.sim.navigation.NAVIGATION_PRESETS`); its
                        fields can be changed with ``navigation.*`` dotted parameters
``block.field``         any parameter by dotted name (:mod:`swarmsearch.sim.overrides`),
                        e.g. ``"aimpoint.distance_weight"``, ``"sim.dt_s"``; quoted, or
                        as a TOML sub-table (``[fixed.search]`` ``standoff_m = 7.0``)
======================  ===============================================================

Every value is checked when the spec is loaded, with the scenario loaded and each
point's network and dotted parameters built through their dataclasses, so a typo fails
at once, not half-way through a sweep. A mistake raises :class:`SpecError` with one
line such as ``study.toml: grid.speed_fts[2]: expected a positive number, got -5``.

Points and keys
---------------
A point is ``{"scenario": ..., <the [fixed] values>, <one grid combination>, "seed":
s}``: only what the spec says (defaults are not written in, so a run's key does not
change when a default does). Order: scenarios outermost, then the grid keys in file
order (the first varies slowest), seeds innermost. A built-in scenario is named as
such; a scenario file by its absolute path (so a study folder that moves gets new
keys). :func:`point_key` is the first 16 hex digits of the SHA-256 of the point's
canonical JSON (sorted keys, no spaces, ASCII; a whole float written as an integer,
so ``20`` and ``20.0`` are one point).

The keys are made in :mod:`swarmsearch.experiments.spec_keys` and the parameters
checked in :mod:`swarmsearch.experiments.spec_params`; their public names are
re-exported here.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

from swarmsearch.errors import InputError
from swarmsearch.experiments.spec_keys import canonical_json, point_key
from swarmsearch.experiments.spec_params import (
    PARAMETER_KEYS,
    check_overrides,
    check_points,
    check_value,
    strategy_names,
)
from swarmsearch.inputs import Reader, builtin_names, locate, parse_toml, read_toml, show

__all__ = [
    "PARAMETER_KEYS",
    "Spec",
    "SpecError",
    "builtin_specs",
    "canonical_json",
    "check_overrides",
    "load_spec",
    "parse_spec",
    "point_key",
    "spec_from_dict",
    "strategy_names",
]

_TOP_KEYS = ("name", "description", "scenario", "seeds", "record", "grid", "fixed")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*\Z")
_DOTTED = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_]*\Z")


class SpecError(InputError):
    """An experiment spec is unreadable or says something impossible.

    ``str(error)`` is one line, ``"<file>: <field>: <detail>"`` (an
    :class:`~swarmsearch.errors.InputError`), so a command line prints it as it is.

    >>> str(SpecError("a.toml", "grid.aircraft[0]", "expected a whole number >= 1, got 0"))
    'a.toml: grid.aircraft[0]: expected a whole number >= 1, got 0'
    """


@dataclass(frozen=True)
class Spec:
    """A parameter study: scenarios x grid x seeds, with the fixed parameters.

    Build one with :func:`load_spec` or :func:`parse_spec`, which check every value.

    Attributes
    ----------
    name : str
        The study's name (the default output folder is ``out/sweep-<name>``).
    scenarios : tuple of str
        Built-in scenario names or absolute paths of scenario files.
    seeds : tuple of int
        Run seeds, distinct, >= 0.
    grid : dict of str to tuple
        Each grid key's values, in file order (read-only by convention).
    fixed : dict of str to value
        Parameters shared by every run.
    description : str
        One line.
    path : Path or None
        The spec file, if it came from one.
    text : str
        The spec's TOML source (a sweep keeps a copy).
    record : tuple of int or None
        The seeds whose runs are recorded (Rerun, ``runs/<key>.rrd``); None: none. A
        recording changes no result, so it is not part of a point or its key.
    """

    name: str
    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    fixed: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    path: Path | None = None
    text: str = field(default="", repr=False)
    record: tuple[int, ...] | None = None

    def records(self, point: dict[str, Any]) -> bool:
        """Whether the run of ``point`` is recorded."""
        return self.record is not None and point.get("seed") in self.record

    @property
    def size(self) -> int:
        """Number of points (runs)."""
        return len(self.scenarios) * math.prod(len(v) for v in self.grid.values()) * len(self.seeds)

    def points(self) -> list[dict[str, Any]]:
        """Every run's parameters, in a deterministic order (see the module docstring).

        >>> spec = parse_spec('scenario = "tiny"\\nseeds = 2\\n[grid]\\nspeed_fts = [10, 20]')
        >>> [(p["speed_fts"], p["seed"]) for p in spec.points()]
        [(10, 0), (10, 1), (20, 0), (20, 1)]
        """
        names = list(self.grid)
        out = []
        for scenario in self.scenarios:
            for combo in itertools.product(*(self.grid[k] for k in names)):
                for seed in self.seeds:
                    out.append(
                        {
                            "scenario": scenario,
                            **self.fixed,
                            **dict(zip(names, combo, strict=True)),
                            "seed": seed,
                        }
                    )
        return out

    def digest(self) -> str:
        """A stable hash of what the spec runs (name, scenarios, seeds, grid, fixed)."""
        return point_key(
            {
                "name": self.name,
                "scenarios": list(self.scenarios),
                "seeds": list(self.seeds),
                "grid": {k: list(v) for k, v in self.grid.items()},
                "fixed": self.fixed,
            }
        )


def _flatten(r: Reader, table: Any, section: str) -> dict[str, Any]:
    """A [grid]/[fixed] table with TOML sub-tables turned into dotted keys, keys checked."""
    if not isinstance(table, dict):
        r.expect(section, f"a table [{section}]", table)
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key in PARAMETER_KEYS and not (key == "search" and isinstance(value, dict)):
            out[key] = value  # (``search`` is a key and a block: a table is the block)
        elif isinstance(value, dict) and "." not in key:
            # ``search.standoff_m = 7`` unquoted (or [fixed.search]) parses as a sub-table.
            for sub, v in value.items():
                if isinstance(v, dict):
                    r.expect(f"{section}.{key}.{sub}", "a value (block.field names one level)", v)
                out[f"{key}.{sub}"] = v
        else:
            out[key] = value
    for key in out:
        if key not in PARAMETER_KEYS and not _DOTTED.match(key):
            extra = ", or a dotted parameter name such as 'search.standoff_m'"
            if key in ("scenario", "seed", "seeds"):
                extra += f"; {key!r} is a top-level key"
            r.unknown(f"{section}.{key}", key, PARAMETER_KEYS, extra)
    return out


MAX_RUNS = 1_000_000
"""Most runs a spec may name (seeds times grid points): at about a second a run on a
fast machine, far beyond any study; a larger count is a slip (``seeds = 4367292110``
once tried to build the list)."""


def _read_seeds(r: Reader, value: Any) -> tuple[int, ...]:
    if value is None:
        r.fail("seeds", "missing required field, expected a count (5) or a list ([0, 3, 7])")
    if isinstance(value, int) and not isinstance(value, bool):
        if not 1 <= value <= MAX_RUNS:
            r.expect("seeds", f"a count from 1 to {MAX_RUNS:,} or a list of seeds", value)
        return tuple(range(value))
    if not isinstance(value, list) or not value:
        r.expect(
            "seeds", f"a count from 1 to {MAX_RUNS:,} or a non-empty list of whole numbers >= 0",
            value,
        )  # fmt: skip
    for i, s in enumerate(value):
        r.whole(s, f"seeds[{i}]", minimum=0)
    if len(set(value)) != len(value):
        dup = next(s for s in value if value.count(s) > 1)
        r.fail("seeds", f"seed {dup} is listed twice")
    return tuple(value)


def _read_record(r: Reader, value: Any, seeds: tuple[int, ...]) -> tuple[int, ...] | None:
    """``record``: true (every run), false (none) or a list of the spec's seeds."""
    if value is None or value is False:
        return None
    if value is True:
        return seeds
    if not isinstance(value, list) or not value:
        r.expect("record", "true, false or a non-empty list of the spec's seeds", value)
    for i, s in enumerate(value):
        r.whole(s, f"record[{i}]", minimum=0)
        if s not in seeds:
            r.fail(f"record[{i}]", f"seed {s} is not one of the spec's seeds")
    return tuple(value)


def _read_scenarios(r: Reader, value: Any, base_dir: Path) -> tuple[str, ...]:
    from swarmsearch.world import ScenarioError, builtin_scenarios, load_scenario

    if value is None:
        r.fail("scenario", "missing required field, expected a built-in name or a file path")
    listed = isinstance(value, list)
    items = value if listed else [value]
    if not items:
        r.expect("scenario", "a scenario name or path, or a non-empty list of them", value)
    builtins = builtin_scenarios()
    out = []
    for i, item in enumerate(items):
        where = f"scenario[{i}]" if listed else "scenario"
        if not isinstance(item, str) or not item or "\x00" in item:
            r.expect(where, "a built-in scenario name or a path to a .toml file", item)
        if item in builtins:
            resolved = item
        else:
            path = (base_dir / item).resolve()
            if not path.is_file():
                r.fail(
                    where,
                    f"unknown scenario {item!r}: not a built-in ({', '.join(builtins)}) "
                    f"and no file {path}",
                )
            resolved = str(path)
        try:
            load_scenario(resolved)
        except ScenarioError as exc:
            r.fail(where, f"scenario {item!r} does not load: {exc}")
        if resolved in out:
            r.fail(where, f"scenario {item!r} is listed twice")
        out.append(resolved)
    return tuple(out)


def spec_from_dict(
    raw: Mapping[str, Any],
    *,
    filename: str = "<spec>",
    base_dir: str | Path = ".",
    path: Path | None = None,
    text: str = "",
) -> Spec:
    """Check a parsed spec table and build the :class:`Spec` (raises :class:`SpecError`)."""
    r = Reader(filename, SpecError)
    raw = dict(raw)
    for key in raw:
        if key not in _TOP_KEYS:
            extra = "; parameters go in [grid] or [fixed]" if key in PARAMETER_KEYS else ""
            r.unknown(key, key, _TOP_KEYS, extra)
    default_name = Path(filename).name.removesuffix(".toml") if filename != "<spec>" else "spec"
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not _NAME.match(name):
        r.expect("name", "a name of letters, digits, '.', '_' or '-'", name)
    description = raw.get("description", "")
    r.string(description, "description")
    scenarios = _read_scenarios(r, raw.get("scenario"), Path(base_dir))
    seeds = _read_seeds(r, raw.get("seeds"))
    record = _read_record(r, raw.get("record"), seeds)

    grid_raw = _flatten(r, raw.get("grid", {}), "grid")
    fixed = _flatten(r, raw.get("fixed", {}), "fixed")
    origin: dict[str, str] = {}
    grid: dict[str, tuple[Any, ...]] = {}
    for key, values in grid_raw.items():
        where = f"grid.{key}"
        if key in fixed:
            r.fail(where, f"also in [fixed]; give {key!r} in one table only")
        if not isinstance(values, list) or not values:
            r.expect(where, "a non-empty list of values (one value: put it in [fixed])", values)
        seen: dict[str, int] = {}
        for i, v in enumerate(values):
            check_value(r, key, v, f"{where}[{i}]")
            c = canonical_json(v)
            if c in seen:
                r.fail(f"{where}[{i}]", f"{show(v)} is the same value as {where}[{seen[c]}]")
            seen[c] = i
        grid[key] = tuple(values)
        origin[key] = where
    for key, value in fixed.items():
        check_value(r, key, value, f"fixed.{key}")
        origin[key] = f"fixed.{key}"
    speeds = [k for k in ("speed_fts", "speed_mps") if k in origin]
    if len(speeds) == 2:
        r.fail(origin["speed_mps"], "give speed_fts or speed_mps, not both")
    if not speeds:
        r.fail("grid", "missing the speed: expected speed_fts or speed_mps in [grid] or [fixed]")
    spec = Spec(
        name=name,
        scenarios=scenarios,
        seeds=seeds,
        grid=grid,
        fixed=fixed,
        description=description,
        path=path,
        text=text,
        record=record,
    )
    if spec.size > MAX_RUNS:
        r.fail("grid", f"expected at most {MAX_RUNS:,} runs (seeds x grid), got {spec.size:,}")
    check_points(r, spec, origin)
    return spec


def parse_spec(
    text: str, *, filename: str = "<spec>", base_dir: str | Path = ".", path: Path | None = None
) -> Spec:
    """Parse and check a spec's TOML text; scenario paths are relative to ``base_dir``.

    >>> parse_spec('scenario = "tiny"\\nseeds = [3]\\n[fixed]\\nspeed_mps = 5').points()
    [{'scenario': 'tiny', 'speed_mps': 5, 'seed': 3}]
    """
    raw = parse_toml(text, filename=filename, error=SpecError)
    return spec_from_dict(raw, filename=filename, base_dir=base_dir, path=path, text=text)


def _builtin_dir() -> Traversable:
    return resources.files("swarmsearch.experiments").joinpath("builtin")


def builtin_specs() -> list[str]:
    """Names of the built-in specs, sorted (``load_spec`` accepts each).

    >>> "paper-table1" in builtin_specs()
    True
    """
    return builtin_names(_builtin_dir())


def load_spec(name_or_path: str | Path) -> Spec:
    """Load and check a spec: a built-in by name (``"paper-table1"``) or a TOML file.

    Raises
    ------
    SpecError
        One line naming the file and field, for any mistake (including a missing
        file or an unknown built-in name).

    >>> spec = load_spec("tiny")
    >>> spec.size, spec.points()[0]["scenario"]
    (2, 'tiny')
    """
    builtin = isinstance(name_or_path, str) and name_or_path in builtin_specs()
    src = locate(name_or_path, _builtin_dir(), error=SpecError, kind="spec")
    text, raw = read_toml(src, error=SpecError, kind="spec")
    if builtin or not isinstance(src, Path):
        # A built-in names built-in scenarios; a path in one is the working directory's.
        return spec_from_dict(raw, filename=src.name, base_dir=Path.cwd(), text=text)
    path = src.resolve()
    return spec_from_dict(raw, filename=src.name, base_dir=path.parent, path=path, text=text)
