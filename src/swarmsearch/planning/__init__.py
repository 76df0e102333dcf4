"""Planning: where to fly next from the aircraft's own maps (paper: Mapping Strategy, ...).

Pure array functions with stateful wrappers; nothing here reads the world or the
simulator (import contract in pyproject.toml). The mapping planners stand on
:mod:`~swarmsearch.planning.base` (inputs, end rule, the plan record) and
:mod:`~swarmsearch.planning.places` (give-up bookkeeping); imports run one way,
``strategies -> planners -> base``, never back (tests/contracts/test_no_import_cycles.py).
"""

from swarmsearch.planning.aimpoint import AimpointParams, score_nodes, viewing_pose
from swarmsearch.planning.base import MappingPlan
from swarmsearch.planning.places import PlaceStatus
from swarmsearch.planning.voronoi import ridge_mask, unobserved_distance, voronoi_nodes
from swarmsearch.planning.voronoi_planner import MappingPlanner

__all__ = [
    "AimpointParams",
    "MappingPlan",
    "MappingPlanner",
    "PlaceStatus",
    "ridge_mask",
    "score_nodes",
    "unobserved_distance",
    "viewing_pose",
    "voronoi_nodes",
]
