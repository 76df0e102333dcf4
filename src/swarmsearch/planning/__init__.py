"""Planning: where to fly next from the aircraft's own maps (paper: Mapping Strategy, ...).

Pure array functions with stateful wrappers; nothing here reads the world or the
simulator (import contract in pyproject.toml).
"""

from swarmsearch.planning.aimpoint import (
    AimpointParams,
    MappingPlan,
    MappingPlanner,
    PlaceStatus,
    score_nodes,
    viewing_pose,
)
from swarmsearch.planning.voronoi import ridge_mask, unobserved_distance, voronoi_nodes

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
