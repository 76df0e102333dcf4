"""The aircraft's own terrain maps, built only from its readings and its navigation estimate.

* :mod:`~swarmsearch.mapping.height_map`: the paper's 2.5D map (height, variance as
  the confidence measure, time of observation); its fusion and merge rules are in
  :mod:`~swarmsearch.mapping.height_fusion`, its parameters in
  :mod:`~swarmsearch.mapping.height_layers`;
* :mod:`~swarmsearch.mapping.evidence_grid`: the 3D log-odds evidence grid;
* :mod:`~swarmsearch.mapping.scan_points`: a laser scan + navigation estimate -> map
  updates;
* :mod:`~swarmsearch.mapping.camera_mapping`: camera frames + navigation estimate ->
  map updates (the feature tracker; its records in
  :mod:`~swarmsearch.mapping.camera_records`, its kernels in
  :mod:`~swarmsearch.mapping.tracker_kernels`), over a batch of inverse-depth EKFs
  (:mod:`~swarmsearch.mapping.inverse_depth`, kernels in
  :mod:`~swarmsearch.mapping.inverse_depth_kernels`).

Nothing here reads the world or the simulator (import contract in pyproject.toml).
"""

from swarmsearch.mapping.evidence_grid import EvidenceGrid, EvidenceGridParams, logit
from swarmsearch.mapping.height_fusion import fuse_cells, fuse_points
from swarmsearch.mapping.height_layers import (
    HeightMapParams,
    confidence_of_variance,
    empty_height_map,
)
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.mapping.scan_points import (
    LaserHeightModel,
    ScanPoints,
    insert_scan,
    scan_to_world,
)

__all__ = [
    "EvidenceGrid",
    "EvidenceGridParams",
    "HeightMap",
    "HeightMapParams",
    "LaserHeightModel",
    "ScanPoints",
    "confidence_of_variance",
    "empty_height_map",
    "fuse_cells",
    "fuse_points",
    "insert_scan",
    "logit",
    "scan_to_world",
]
