"""Mapping strategies: the paper's Voronoi aimpoints and two baselines behind one contract.

Every strategy is a stateful planner that an aircraft calls at most every
``replan_interval_s`` (:meth:`MappingStrategy.due`) with its own observed mask and
state, and that answers with a :class:`~swarmsearch.planning.base.MappingPlan`:

- ``"voronoi"``: the paper's rule, :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner`
  (the default everywhere);
- ``"lawnmower"``: :class:`~swarmsearch.planning.lawnmower.LawnmowerPlanner`, a
  boustrophedon over a strip of the area per aircraft, then help elsewhere;
- ``"frontier"``: :class:`~swarmsearch.planning.frontier.FrontierPlanner`,
  nearest-frontier exploration in the style of Yamauchi (1997) and ROS explore_lite;
- ``"partition"``: :class:`~swarmsearch.planning.coordinated.PartitionPlanner`, the
  coordinated strategy: the paper's aimpoints, each aircraft in its own balanced share
  of the unobserved area, redrawn at every plan from the positions it heard.

A strategy that coordinates with the team also satisfies :class:`TeamAwareStrategy`:
the agent then tells it, before each plan, which teammates are still mapping and
where they last reported to be (only what the radio brought).

The contract (checked for every registered strategy by
``tests/planning/test_strategies.py``, PettingZoo style): ``plan(t, observed,
position_xy, heading_rad, *, avoid_xy=())`` returns a ``MappingPlan`` whose
``aimpoint_xy`` is None exactly when ``done``, lies inside the area grid otherwise,
and whose arrays are read-only; ``t`` must not decrease; bad input raises
ValueError naming the argument. Every strategy ends by the same rule, so that
mapping times compare: done when no unobserved region holds a Voronoi node of
value >= ``min_node_value_m`` ("complete"), when the observed fraction reaches
``coverage_goal`` ("coverage"), or when what remains was given up after bounded
retries ("abandoned"). No strategy can chase one goal forever: each bounds its
retries (REFERENCE.md: explore_lite quitting or RACER livelocking are what to avoid).

Every planner is a :class:`~swarmsearch.planning.base.Planner`, whose ``plan`` checks
the inputs, applies the end rule and hands the choice to the planner; this module only
names them (imports run one way: strategies -> planners -> base).

A strategy from outside the package is an installed plugin in the entry-point group
``swarmsearch.strategies`` (:mod:`~swarmsearch.planning.plugins`): its name is accepted
wherever a built-in one is (:func:`strategy_names`), and :func:`make_mapping_planner`
builds it with its factory. The built-in names win over a plugin's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.base import MappingPlan, team_position
from swarmsearch.planning.coordinated import PartitionPlanner, SweepPartitionPlanner
from swarmsearch.planning.frontier import FrontierParams, FrontierPlanner
from swarmsearch.planning.lawnmower import LawnmowerParams, LawnmowerPlanner
from swarmsearch.planning.plugins import load_plugin, plugin_entry_points, plugin_error
from swarmsearch.planning.plugins import strategy_names as _names
from swarmsearch.planning.voronoi_planner import MappingPlanner

__all__ = [
    "STRATEGIES",
    "MappingStrategy",
    "TeamAwareStrategy",
    "describe_choices",
    "make_mapping_planner",
    "strategy_names",
]

STRATEGIES: tuple[str, ...] = ("voronoi", "lawnmower", "frontier", "partition", "sweep")
"""The built-in strategies' names; the first is the paper's, the default. Installed
plugins add theirs (:func:`strategy_names`)."""


def strategy_names() -> tuple[str, ...]:
    """Every name :func:`make_mapping_planner` accepts now: :data:`STRATEGIES`, then the
    installed ``swarmsearch.strategies`` plugins' names (sorted; found afresh each call).

    >>> strategy_names()[:5]
    ('voronoi', 'lawnmower', 'frontier', 'partition', 'sweep')
    """
    return _names(STRATEGIES)


def describe_choices() -> str:
    """The accepted names for an error message: the built-ins, then any plugins.

    >>> describe_choices()  # with no plugin installed
    'voronoi, lawnmower, frontier, partition, sweep'
    """
    plugins = strategy_names()[len(STRATEGIES) :]
    text = ", ".join(STRATEGIES)
    return f"{text} or a plugin ({', '.join(plugins)})" if plugins else text


@runtime_checkable
class MappingStrategy(Protocol):
    """What the agent needs of a mapping planner (see the module docstring)."""

    def due(self, t: float) -> bool:
        """Whether a new plan is allowed at time ``t`` (s) under the plan rate limit."""
        ...

    @property
    def current_attempts(self) -> int:
        """How often the current target's place was set aside before (0: fresh)."""
        ...

    def abandon_set_aside(self, unviewable: Callable[[NDArray[np.float64]], bool]) -> int:
        """Abandon the places now set aside whose aimpoint ``unviewable(xy)`` says no
        stand-off can see; returns how many."""
        ...

    def plan(
        self,
        t: float,
        observed: ArrayLike,
        position_xy: ArrayLike,
        heading_rad: float,
        *,
        avoid_xy: ArrayLike = (),
    ) -> MappingPlan:
        """The next aimpoint from the aircraft's own observed mask (R, C) bool and state."""
        ...


@runtime_checkable
class TeamAwareStrategy(Protocol):
    """A mapping strategy that coordinates: it is told the mapping teammates before each plan."""

    def see_team(self, mates: Mapping[int, ArrayLike]) -> None:
        """The teammates still mapping and heard within the contact timeout: id -> their
        last reported (x, y), m. Replaces what the previous call said."""
        ...


def make_mapping_planner(
    strategy: str,
    area_grid: GridSpec,
    *,
    aimpoint_params: AimpointParams | None = None,
    aircraft_index: int = 0,
    n_aircraft: int = 1,
    swath_m: float | None = None,
) -> MappingStrategy:
    """Build the mapping planner of one aircraft for a named strategy.

    Parameters
    ----------
    strategy : str
        One of :data:`STRATEGIES` or an installed plugin's name (:func:`strategy_names`);
        a plugin's factory gets the other arguments as they are given here, with
        ``aimpoint_params`` defaulted.
    area_grid : GridSpec
        The search area's grid (the ``observed`` masks cover it).
    aimpoint_params : AimpointParams, optional, keyword-only
        The paper planner's parameters (default ``AimpointParams()``). The
        baselines take from it the fields every strategy shares, so that a sweep
        changes them for all at once: ``view_range_m``, ``give_up_s``,
        ``set_aside_s``, ``set_aside_radius_m``, ``max_attempts``,
        ``avoid_radius_m``, ``min_node_value_m``, ``coverage_goal`` and
        ``replan_interval_s`` (and the lawnmower's help phase its heading weight).
        One give-up rule for all keeps differences in mapping time down to the
        choice of goals; :class:`FrontierParams` alone would default to
        explore_lite's 30 s.
    aircraft_index, n_aircraft : int, keyword-only
        This aircraft's index in the team, ``0 <= aircraft_index < n_aircraft``; the
        lawnmower gives aircraft ``i`` strip ``i`` of ``n_aircraft``.
    swath_m : float, optional, keyword-only
        The sensor's effective swath on the ground, m (> 0): the lawnmower's lane
        spacing. Required for ``"lawnmower"``, ignored by the others.

    Returns
    -------
    MappingStrategy
        A :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner`,
        :class:`~swarmsearch.planning.lawnmower.LawnmowerPlanner`,
        :class:`~swarmsearch.planning.frontier.FrontierPlanner`, or what a plugin's
        factory made.

    Raises
    ------
    ValueError
        An unknown name (the message lists the built-ins and the installed plugins)
        or a bad argument.
    swarmsearch.errors.InputError
        A plugin that fails to load, whose factory fails, or whose factory returns
        something that is not a :class:`MappingStrategy` (one line naming the plugin).

    Examples
    --------
    >>> grid = GridSpec((0.0, 0.0), 3.048, (20, 20))
    >>> type(make_mapping_planner("frontier", grid)).__name__
    'FrontierPlanner'
    >>> make_mapping_planner("spiral", grid)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: strategy must be one of 'voronoi', ..., got 'spiral'
    """
    plugins = {} if strategy in STRATEGIES else plugin_entry_points(STRATEGIES)
    if strategy not in STRATEGIES and strategy not in plugins:
        choices = ", ".join(repr(s) for s in STRATEGIES)
        if plugins:
            choices += f" or a plugin ({', '.join(map(repr, plugins))})"
        raise ValueError(f"strategy must be one of {choices}, got {strategy!r}")
    if not isinstance(area_grid, GridSpec):
        raise ValueError(f"area_grid must be a GridSpec, got {type(area_grid).__name__}")
    params = AimpointParams() if aimpoint_params is None else aimpoint_params
    if not isinstance(params, AimpointParams):
        raise ValueError(f"aimpoint_params must be an AimpointParams, got {type(params).__name__}")
    index, count = team_position(aircraft_index, n_aircraft)
    if strategy in plugins:
        ep = plugins[strategy]
        factory = load_plugin(ep)
        try:
            planner = factory(
                area_grid,
                aimpoint_params=params,
                aircraft_index=index,
                n_aircraft=count,
                swath_m=swath_m,
            )
        except Exception as exc:  # the plugin's own code: its failure is named, on one line
            detail = f"failed to build a planner: {type(exc).__name__}: {exc}"
            raise plugin_error(ep, detail) from exc
        if not isinstance(planner, MappingStrategy):
            raise plugin_error(
                ep,
                f"returned a {type(planner).__name__}, not a MappingStrategy "
                "(due, current_attempts, abandon_set_aside, plan)",
            )
        return planner
    if strategy == "voronoi":
        return MappingPlanner(area_grid, params)
    if strategy == "partition":
        return PartitionPlanner(area_grid, params, aircraft_index=index)
    if strategy == "frontier":
        return FrontierPlanner(area_grid, FrontierParams.from_aimpoint(params))
    if swath_m is None:
        raise ValueError(f"swath_m (the sensor's effective swath, m) is required for {strategy!r}")
    kind = SweepPartitionPlanner if strategy == "sweep" else LawnmowerPlanner
    return kind(
        area_grid,
        LawnmowerParams.from_aimpoint(params, lane_spacing_m=swath_m),
        aircraft_index=index,
        n_aircraft=count,
    )
