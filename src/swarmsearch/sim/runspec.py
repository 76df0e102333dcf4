"""One run, described once: :class:`RunSpec`, what every way of starting a mission fills.

The command line (``swarmsearch run``), a sweep's points, the benchmarks and the tests
all describe a mission with a :class:`RunSpec` and hand it to
:func:`swarmsearch.sim.build.build_simulation`; nothing else resolves a scenario, a
team, a speed, a network or a navigation preset. A ``RunSpec`` holds plain values
(names, numbers, the dotted overrides) and checks their form when it is made; what
needs the scenario or the parameter records (a fugitive's building index, an override
refused by its dataclass, a speed above the airframe's limit) is checked by the
builder, once. Every mistake is an :class:`~swarmsearch.errors.InputError` naming the
field (the CLI shows it with the option's name) or a
:class:`~swarmsearch.errors.ParameterError`.

>>> spec = RunSpec(aircraft=2, speed_mps=speed_mps(fts=15.0), seed=3)
>>> round(spec.speed_fts, 6), spec.aircraft
(15.0, 2)
>>> RunSpec(strategy="voronio")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
swarmsearch.errors.InputError: strategy: expected one of voronoi, ..., sweep, got 'voronio'
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from swarmsearch.errors import InputError
from swarmsearch.inputs import is_number
from swarmsearch.paper import DEFAULT_SPEED_MPS, FT_M
from swarmsearch.planning.allocation import SEARCH_RULES, ensure_solver
from swarmsearch.planning.strategies import STRATEGIES, describe_choices, strategy_names
from swarmsearch.sim.navigation import NAVIGATION_PRESETS
from swarmsearch.vehicles.autopilot_link import MAX_AIRCRAFT_ID
from swarmsearch.world.scenario import SENSOR_KINDS

__all__ = ["FUGITIVE_EMERGES", "UNTIL", "RunSpec", "speed_mps"]

FUGITIVE_EMERGES = ("search", "any")

UNTIL = ("mission", "mapped")
"""How far a run goes: the whole mission, or until every aircraft has mapped and made
its building list (a mapping study's runs need no search)."""
"""When the fugitive gives himself up (:class:`~swarmsearch.sim.simulation.SimConfig`)."""


def speed_mps(*, mps: float | None = None, fts: float | None = None) -> float:
    """The commanded search speed in m/s from either unit; the default if neither.

    The one place a speed given in ft/s becomes SI (the CLI's ``--speed-fts``, a spec's
    ``speed_fts``).

    >>> speed_mps(fts=20.0) == DEFAULT_SPEED_MPS
    True
    >>> speed_mps(mps=3.0)
    3.0
    """
    if mps is not None and fts is not None:
        raise InputError("", "speed", "give the speed in m/s or in ft/s, not both")
    if mps is not None:
        return float(mps)
    if fts is not None:
        return float(fts) * FT_M
    return DEFAULT_SPEED_MPS


MAX_TEAM = MAX_AIRCRAFT_ID + 1
"""Most aircraft in a team: ids 0 to ``MAX_AIRCRAFT_ID`` (253), MAVLink system ids ``id + 1``
(1-254: 0 is MAVLink's broadcast id and 255 the ground station's). The radio could carry
one more sender, but an aircraft's autopilot port could not, and ``run`` and ``fly`` take
the same teams."""

TEAM_SIZES = (
    f"a whole number from 1 to {MAX_TEAM} (MAVLink system ids 1-{MAX_TEAM}: 0 is the "
    "broadcast id, 255 the ground station's)"
)
"""What a team size is expected to be, as the errors of a spec and of a RunSpec say it."""


def _bad(field_name: str, expected: str, got: Any) -> InputError:
    return InputError("", field_name, f"expected {expected}, got {got!r}")


@dataclass(frozen=True)
class RunSpec:
    """Everything that defines one mission; the same spec gives the same result.

    Attributes
    ----------
    scenario : str
        A built-in scenario's name (``swarmsearch scenarios``) or a path to a ``.toml``
        or ``.geojson`` file.
    aircraft : int or None
        Team size; None: as many as the scenario lists (more repeat its last start,
        shifted; see :func:`~swarmsearch.world.with_aircraft_count`).
    sensors : tuple of str or None
        What each aircraft carries, one of :data:`SENSOR_KINDS` per aircraft, the last
        repeated for the rest of the team; None: as the scenario says.
    speed_mps : float
        Commanded search speed, m/s (:func:`speed_mps` converts ft/s).
    seed : int
        The run's seed (>= 0): one ``SeedSequence`` spawned per component.
    network : str or None
        A network preset (``ideal``, ``ethernet-11mbps``, ``serial-900mhz``, ``none``);
        None: the scenario's ``[network]`` table, else ``ethernet-11mbps``.
    loss, latency_s, bandwidth_bps : float or None
        Per-key overrides of the network (frame loss probability, latency in s,
        channel rate in bit/s), winning over the preset and the scenario's table.
    nav : str
        Navigation error preset: ``truth`` (none), ``dgps`` or ``gps``.
    strategy : str
        Mapping strategy of every aircraft (``voronoi``, the paper's, a baseline, or an
        installed ``swarmsearch.strategies`` plugin's name).
    search : str
        How every aircraft picks its next hiding place: ``greedy`` (the paper's
        greedy-with-exceptions, the default) or ``allocated`` (an OR-Tools allocation
        of the open places to the team, :mod:`swarmsearch.planning.allocation`; needs
        the ``alloc`` extra).
    search_while_mapping : bool
        An aircraft still mapping may search a building it has already mapped
        completely (:mod:`swarmsearch.agent.early_search`); off by default (the
        paper's strict phase order).
    fugitive : int, str or None
        Where he hides: a building index, ``"seed"`` (drawn from the seed) or
        ``"none"``; None: the scenario's ``[fugitive]`` table.
    fugitive_emerges : str
        ``"search"`` (to an aircraft in SEARCH within his radius, the default) or
        ``"any"``.
    fugitive_moves : bool
        He may run from building to building when no aircraft sees him go, at the
        scenario's ``[fugitive]`` speed and rate, and the team re-searches by its belief
        over where he can be (docs/fugitive.md); off by default (the paper's fugitive).
    fugitive_speed_mps, fugitive_rate_per_s : float or None
        With ``fugitive_moves``: his running speed, m/s (> 0), and how often he decides
        to run, per s (>= 0), replacing the scenario's ``[fugitive]`` ``speed`` and
        ``move_rate`` (the team's belief takes the rate too); None: the scenario's.
    max_time_s : float
        Simulated time limit, s.
    until : str
        ``"mission"`` (the default: to CORRAL, LOITER or the time limit) or
        ``"mapped"``: stop once every aircraft has mapped and made its building list
        (outcome ``MAPPED``); the mapping, the detections and the separation up to
        then are those of the whole mission, bit for bit.
    overrides : tuple of (str, value) pairs
        Any parameter by dotted name (``("search.standoff_m", 7.0)``), sorted by name
        (:mod:`swarmsearch.sim.overrides`); build with :meth:`with_overrides`.
    sign : bool
        Sign every radio frame with a team key and refuse frames that fail the check
        (:mod:`swarmsearch.comms.signing`). Signing changes no decision on a network
        without a bandwidth limit (frames are 13 bytes longer).
    key_file : str or None
        The team key's file (32 raw bytes or 64 hex digits); implies ``sign``. None
        with ``sign``: a fresh key per run. Only the path is held, never the key.
    """

    scenario: str = "mckenna"
    aircraft: int | None = None
    sensors: tuple[str, ...] | None = None
    speed_mps: float = DEFAULT_SPEED_MPS
    seed: int = 0
    network: str | None = None
    loss: float | None = None
    latency_s: float | None = None
    bandwidth_bps: float | None = None
    nav: str = "truth"
    strategy: str = "voronoi"
    search: str = "greedy"
    search_while_mapping: bool = False
    fugitive: int | str | None = None
    fugitive_emerges: str = "search"
    fugitive_moves: bool = False
    fugitive_speed_mps: float | None = None
    fugitive_rate_per_s: float | None = None
    max_time_s: float = 1800.0
    until: str = "mission"
    overrides: tuple[tuple[str, Any], ...] = field(default=())
    sign: bool = False
    key_file: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, str) or not self.scenario.strip():
            raise _bad("scenario", "a built-in name or a file path", self.scenario)
        if self.aircraft is not None and not (
            isinstance(self.aircraft, int) and not isinstance(self.aircraft, bool)
        ):
            raise _bad("aircraft", "a whole number >= 1", self.aircraft)
        if self.aircraft is not None and not 1 <= self.aircraft <= MAX_TEAM:
            raise _bad("aircraft", TEAM_SIZES, self.aircraft)
        if self.sensors is not None:
            kinds = tuple(str(k).strip() for k in self.sensors)
            if not kinds:
                raise _bad("sensors", "at least one of " + ", ".join(SENSOR_KINDS), "")
            for k in kinds:
                if k not in SENSOR_KINDS:
                    raise _bad("sensors", ", ".join(SENSOR_KINDS), k)
            object.__setattr__(self, "sensors", kinds)
        if not (is_number(self.speed_mps) and self.speed_mps > 0):
            raise _bad("speed", "a positive number of m/s", self.speed_mps)
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise _bad("seed", "a whole number >= 0", self.seed)
        if self.network is not None and not isinstance(self.network, str):
            raise _bad("network", "a preset name", self.network)
        if self.loss is not None and not (is_number(self.loss) and 0.0 <= self.loss <= 1.0):
            raise _bad("loss", "a probability in [0, 1]", self.loss)
        if self.latency_s is not None and not (is_number(self.latency_s) and self.latency_s >= 0):
            raise _bad("latency", "a non-negative number of seconds", self.latency_s)
        if self.bandwidth_bps is not None and not (
            is_number(self.bandwidth_bps) and self.bandwidth_bps > 0
        ):
            raise _bad("bandwidth", "a positive number of bit/s", self.bandwidth_bps)
        if self.nav not in NAVIGATION_PRESETS:
            raise _bad("nav", "one of " + ", ".join(NAVIGATION_PRESETS), self.nav)
        # A built-in name needs no look-up; any other must be an installed plugin's.
        if not isinstance(self.strategy, str) or (
            self.strategy not in STRATEGIES and self.strategy not in strategy_names()
        ):
            raise _bad("strategy", "one of " + describe_choices(), self.strategy)
        if self.search not in SEARCH_RULES:
            raise _bad("search", "one of " + ", ".join(SEARCH_RULES), self.search)
        if self.search == "allocated":
            ensure_solver("search")
        if not isinstance(self.search_while_mapping, bool):
            raise _bad("search_while_mapping", "true or false", self.search_while_mapping)
        if self.fugitive is not None and not (
            (isinstance(self.fugitive, int) and not isinstance(self.fugitive, bool))
            or isinstance(self.fugitive, str)
        ):
            raise _bad("fugitive", "a building index, 'seed' or 'none'", self.fugitive)
        if self.fugitive_emerges not in FUGITIVE_EMERGES:
            raise _bad("fugitive_emerges", "one of " + ", ".join(FUGITIVE_EMERGES),
                       self.fugitive_emerges)  # fmt: skip
        if not isinstance(self.fugitive_moves, bool):
            raise _bad("fugitive_moves", "true or false", self.fugitive_moves)
        self._check_motion()
        if not (is_number(self.max_time_s) and self.max_time_s > 0):
            raise _bad("max_time", "a positive number of seconds", self.max_time_s)
        if self.until not in UNTIL:
            raise _bad("until", "one of " + ", ".join(UNTIL), self.until)
        pairs = tuple(sorted((str(k), v) for k, v in dict(self.overrides).items()))
        for key, _ in pairs:
            head, dot, tail = key.partition(".")
            if not (head and dot and tail) or "." in tail:
                raise _bad("overrides", "'block.field' names, e.g. 'search.standoff_m'", key)
        object.__setattr__(self, "overrides", pairs)
        if not isinstance(self.sign, bool):
            raise _bad("sign", "true or false", self.sign)
        if self.key_file is not None:
            if not isinstance(self.key_file, str) or not self.key_file.strip():
                raise _bad("key", "the path of a key file", self.key_file)
            object.__setattr__(self, "sign", True)

    def _check_motion(self) -> None:
        """A moving fugitive's speed (> 0) and rate (>= 0), only with ``fugitive_moves``."""
        for name, value, sign in (
            ("fugitive_speed", self.fugitive_speed_mps, "a positive number of m/s"),
            ("fugitive_rate", self.fugitive_rate_per_s, "a number of decisions per s >= 0"),
        ):
            if value is None:
                continue
            if not is_number(value) or value < 0 or (value == 0 and "positive" in sign):
                raise _bad(name, sign, value)
            if not self.fugitive_moves:
                raise InputError("", name, "applies only to a fugitive who moves (fugitive_moves)")

    # -- views --------------------------------------------------------------------------
    @property
    def speed_fts(self) -> float:
        """The commanded search speed in ft/s (for names and tables)."""
        return self.speed_mps / FT_M

    @property
    def override_map(self) -> dict[str, Any]:
        """The dotted overrides as a dict."""
        return dict(self.overrides)

    def with_overrides(self, values: Mapping[str, Any]) -> RunSpec:
        """The same spec with more dotted overrides (later ones win)."""
        return replace(self, overrides=tuple({**self.override_map, **values}.items()))

    # -- from other descriptions -------------------------------------------------------
    @classmethod
    def from_point(cls, point: Mapping[str, Any]) -> RunSpec:
        """The spec of one sweep point (the keys of an experiment spec file).

        Keys: ``scenario``, ``seed``, ``speed_mps`` or ``speed_fts``, ``aircraft``,
        ``sensors`` (``"laser,camera"``), ``fugitive``, ``network``, ``loss``,
        ``latency``, ``bandwidth``, ``nav``, ``strategy``, ``search``, ``fugitive_emerges``,
        ``fugitive_moves``, ``fugitive_speed`` (m/s), ``fugitive_rate`` (per s),
        ``search_while_mapping``, ``max_time``, ``until``, and dotted parameter names.

        >>> RunSpec.from_point({"scenario": "tiny", "seed": 1, "speed_fts": 10,
        ...                     "search.standoff_m": 7.0}).overrides
        (('search.standoff_m', 7.0),)
        """
        p = dict(point)
        kwargs: dict[str, Any] = {
            "scenario": p.get("scenario", "mckenna"),
            "seed": p.get("seed", 0),
            "speed_mps": speed_mps(mps=p.get("speed_mps"), fts=p.get("speed_fts")),
            "aircraft": p.get("aircraft"),
            "network": p.get("network"),
            "loss": p.get("loss"),
            "latency_s": p.get("latency"),
            "bandwidth_bps": p.get("bandwidth"),
            "nav": p.get("nav", "truth"),
            "strategy": p.get("strategy", "voronoi"),
            "search": p.get("search", "greedy"),
            "fugitive": p.get("fugitive"),
            "fugitive_emerges": p.get("fugitive_emerges", "search"),
            "fugitive_moves": p.get("fugitive_moves", False),
            "fugitive_speed_mps": p.get("fugitive_speed"),
            "fugitive_rate_per_s": p.get("fugitive_rate"),
            "search_while_mapping": p.get("search_while_mapping", False),
            "until": p.get("until", "mission"),
            "overrides": tuple((k, v) for k, v in p.items() if "." in k),
        }
        if "sensors" in p:
            kwargs["sensors"] = tuple(str(p["sensors"]).split(","))
        if "max_time" in p:
            kwargs["max_time_s"] = float(p["max_time"])
        return cls(**kwargs)

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]) -> RunSpec:
        """The spec :meth:`to_dict` wrote (a ``result.json``'s ``run_spec``), checked.

        Keys left out take their defaults; an unknown key is an
        :class:`~swarmsearch.errors.InputError` naming it.

        >>> spec = RunSpec(aircraft=3, sensors=("laser", "camera"), max_time_s=60.0,
        ...                overrides=(("search.standoff_m", 7.0),))
        >>> RunSpec.from_dict(spec.to_dict()) == spec
        True
        """
        if not isinstance(doc, Mapping):
            raise _bad("run_spec", "a table of the run's fields", doc)
        known = set(cls.__dataclass_fields__)
        unknown = sorted(str(k) for k in doc if k not in known)
        if unknown:
            raise InputError("", "run_spec", f"unknown field {unknown[0]!r}")
        kwargs = dict(doc)
        sensors = kwargs.get("sensors")
        if sensors is not None:
            if not isinstance(sensors, list | tuple):
                raise _bad("sensors", "a list of sensor kinds", sensors)
            kwargs["sensors"] = tuple(sensors)
        overrides = kwargs.pop("overrides", None)
        if overrides is not None:
            if not isinstance(overrides, Mapping):
                raise _bad("overrides", "a table of dotted names", overrides)
            kwargs["overrides"] = tuple(overrides.items())
        return cls(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        """Plain values, as a JSON document or a log would hold them.

        ``fugitive_moves`` and ``search_while_mapping`` appear only when on, his speed
        and rate only when given, ``until`` only when not ``"mission"`` (a paper run's
        document is unchanged).
        """
        doc = {
            "scenario": self.scenario,
            "aircraft": self.aircraft,
            "sensors": None if self.sensors is None else list(self.sensors),
            "speed_mps": self.speed_mps,
            "seed": self.seed,
            "network": self.network,
            "loss": self.loss,
            "latency_s": self.latency_s,
            "bandwidth_bps": self.bandwidth_bps,
            "nav": self.nav,
            "strategy": self.strategy,
            "search": self.search,
            "fugitive": self.fugitive,
            "fugitive_emerges": self.fugitive_emerges,
            "max_time_s": self.max_time_s,
            "overrides": dict(self.overrides),
            "sign": self.sign,
            "key_file": self.key_file,  # a path: the key itself is never in a document
        }
        if self.fugitive_moves:
            doc["fugitive_moves"] = True
        if self.fugitive_speed_mps is not None:
            doc["fugitive_speed_mps"] = self.fugitive_speed_mps
        if self.fugitive_rate_per_s is not None:
            doc["fugitive_rate_per_s"] = self.fugitive_rate_per_s
        if self.search_while_mapping:
            doc["search_while_mapping"] = True
        if self.until != "mission":
            doc["until"] = self.until
        return doc
