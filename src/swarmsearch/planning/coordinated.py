"""Coordinated mapping: the paper's aimpoints, each aircraft in its own share of the area.

:class:`PartitionPlanner` (strategy ``"partition"``) is the paper's
:class:`~swarmsearch.planning.voronoi_planner.MappingPlanner` with one rule added. At
every plan the aircraft divides the unobserved cells of its *own* map between itself
and the teammates it heard are still mapping, at the positions they last reported
(:func:`~swarmsearch.planning.partition.balanced_partition`: nearest aircraft, the
boundaries moved until every share holds as many unobserved cells), and chooses its
aimpoint by the paper's rule among the Voronoi nodes *of its own share*: the distance
transform of the unobserved space with the other shares counted as observed, so that
from the first plan each aircraft heads for the centre of what is left to it. The
partition is redrawn at every plan, so it follows the merged maps and the aircraft's
motion.

How it degrades:

- When its own share holds no open node (mapped, or every node there claimed or set
  aside) it helps: it chooses among all the map's nodes as the paper's rule does
  (:attr:`PartitionPlanner.helping`).
- A teammate not heard within the contact timeout, or reported out of MAP, drops out
  of the partition and its share is redrawn among the others; with no teammate heard
  at all the planner *is* the paper's rule. So a lossy link costs coordination, not
  completion.
- The announced aimpoints are still avoided as in the paper's rule, and the end rule
  is the shared one (:func:`~swarmsearch.planning.base.end_rule`), so the mapping
  times compare with every other strategy's.

It reads only the aircraft's own map, its own state and what it heard (the
decentralization rule): the positions come from the teammates' state reports.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.base import EndCheck, MappingPlan, PlanInputs, as_xy, end_rule
from swarmsearch.planning.lawnmower import LawnmowerParams, LawnmowerPlanner
from swarmsearch.planning.partition import balanced_partition
from swarmsearch.planning.voronoi_planner import MappingPlanner

__all__ = ["PartitionPlanner", "SweepPartitionPlanner"]


class PartitionPlanner(MappingPlanner):
    """The paper's mapping planner restricted, while it has one, to the own territory.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid.
    params : AimpointParams, optional
        The paper planner's parameters (shared with it).
    aircraft_index : int, keyword-only
        This aircraft's id: its place in the id order every aircraft partitions by.

    Attributes
    ----------
    territory : ndarray of shape (R, C), int64, or None
        The latest partition (owner's aircraft id at each unobserved cell, -1 where
        observed); None before the first plan that had a teammate in it.
    helping : bool
        Whether the latest plan chose among all nodes because the own share had
        none open.

    Examples
    --------
    Two aircraft at the south edge of an empty area, this one (id 0) in the west and
    its teammate (id 1) in the east: it maps the west half first.

    >>> grid = GridSpec((0.0, 0.0), 3.048, (20, 20))
    >>> planner = PartitionPlanner(grid, aircraft_index=0)
    >>> planner.see_team({1: (50.0, 0.0)})
    >>> plan = planner.plan(0.0, np.zeros((20, 20), bool), (10.0, 0.0), 0.0)
    >>> bool(plan.aimpoint_xy[0] < 30.48), sorted(np.unique(planner.territory).tolist())
    (True, [0, 1])
    """

    def __init__(
        self,
        area_grid: GridSpec,
        params: AimpointParams | None = None,
        *,
        aircraft_index: int = 0,
    ) -> None:
        super().__init__(area_grid, params)
        self.aircraft_index = int(aircraft_index)
        self._mates: dict[int, NDArray[np.float64]] = {}
        self.territory: NDArray[np.int64] | None = None
        self.helping = False

    def see_team(self, mates: Mapping[int, ArrayLike]) -> None:
        """The teammates to share the area with: id -> last reported (x, y), m.

        Called before each :meth:`plan` with the aircraft still mapping and heard
        within the contact timeout; it replaces what the last call gave (an aircraft
        left out has dropped out of the partition). The own id is ignored.
        """
        self._mates = {
            int(i): as_xy(f"position of aircraft {i}", xy)
            for i, xy in mates.items()
            if int(i) != self.aircraft_index
        }

    def _choose(self, query: PlanInputs, dt: float, end: EndCheck) -> MappingPlan:
        """The paper's rules on the Voronoi nodes of the own share, or of the whole map
        when the own share has none open (see the module docstring)."""
        self.helping = False
        if end.reason is not None or not self._mates:
            return super()._choose(query, dt, end)
        ids = sorted([self.aircraft_index, *self._mates])
        anchors = np.array(
            [query.position if i == self.aircraft_index else self._mates[i] for i in ids]
        )
        slot = balanced_partition(self.grid, ~query.mask, anchors)
        owner = np.where(slot >= 0, np.asarray(ids)[np.maximum(slot, 0)], -1)
        self.territory = owner
        # The own share's nodes: the paper's distance transform with every other
        # share counted as observed, so its nodes are the centres of what is left to
        # this aircraft (a share boundary is a front like any observed edge).
        share = end_rule(
            self.grid,
            query.mask | (owner != self.aircraft_index),
            min_node_value_cells=self.min_node_value_cells,
            coverage_goal=math.inf,
        )
        if share.rows.size == 0 or not np.any(self._blocked_by(share.nodes_xy) < 0):
            self.helping = True
            return super()._choose(query, dt, end)
        # With an infinite coverage goal and nodes left the share's own reason is None;
        # the coverage reported is the whole map's.
        return super()._choose(query, dt, dataclasses.replace(share, coverage=end.coverage))


class SweepPartitionPlanner(LawnmowerPlanner):
    """The lawnmower's strips, then the coordinated clean-up: strategy ``"sweep"``.

    Each aircraft first sweeps its own strip in lanes one swath apart
    (:class:`~swarmsearch.planning.lawnmower.LawnmowerPlanner`); what the sweep
    leaves (shadows behind walls, lane ends, strips of aircraft that fell behind) is
    then shared out by the partition: its help phase is a :class:`PartitionPlanner`
    with the lawnmower's nearest-first tuning, told the team as the partition
    strategy is. Without teammates heard it is the lawnmower.

    Parameters
    ----------
    area_grid : GridSpec
    params : LawnmowerParams
    aircraft_index, n_aircraft : int, keyword-only
        As for :class:`~swarmsearch.planning.lawnmower.LawnmowerPlanner`.
    """

    def _help_planner(self, area_grid: GridSpec, params: LawnmowerParams) -> PartitionPlanner:
        """The help phase: a :class:`PartitionPlanner` with the lawnmower's tuning."""
        return PartitionPlanner(area_grid, params.help_params(), aircraft_index=self.aircraft_index)

    @property
    def territory(self) -> NDArray[np.int64] | None:
        """The help phase's latest partition (:attr:`PartitionPlanner.territory`)."""
        return self._helper.territory

    def see_team(self, mates: Mapping[int, ArrayLike]) -> None:
        """The teammates still mapping (:meth:`PartitionPlanner.see_team`)."""
        self._helper.see_team(mates)
