"""End to end: an aircraft flies past a box building; both maps must show the box.

The scene's ranges come from an analytic ray caster (ground plane + one box) written
here, so the test does not depend on the simulator's sensors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.geometry.frames import rot_y
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping import EvidenceGrid, HeightMap, insert_scan
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import State

RES = paper.MAP_RESOLUTION_M
ALT = paper.MAPPING_ALTITUDE_M
MAX_RANGE = 60.0
# Box edges on cell boundaries so that "inside" is well defined.
BOX_LO = np.array([10 * RES, -2 * RES, 0.0])
BOX_HI = np.array([14 * RES, 3 * RES, 9.0])
GRID = GridSpec((-20 * RES, -20 * RES), RES, (40, 50))


def fan() -> np.ndarray:
    el, az = np.meshgrid(np.radians([-1.2, -0.4, 0.4, 1.2]), np.radians(np.linspace(35, -50, 171)))
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1).reshape(-1, 3)
    return d @ rot_y(math.asin(ALT / MAX_RANGE)).T


def cast(origin: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Range to the ground z = 0 or the box along unit rays u (N, 3); nan beyond range."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(u[:, 2] < 0, -origin[2] / u[:, 2], np.inf)
        t0 = (BOX_LO - origin) / u
        t1 = (BOX_HI - origin) / u
    tn = np.nanmax(np.minimum(t0, t1), axis=1)
    tf = np.nanmin(np.maximum(t0, t1), axis=1)
    box = (tn <= tf) & (tn > 0)
    r = np.where(box & (tn < r), tn, r)
    return np.where(r <= MAX_RANGE, r, np.nan)


@pytest.fixture(scope="module")
def maps() -> tuple[HeightMap, EvidenceGrid]:
    rng = np.random.default_rng(20130521)
    hm, eg = HeightMap(GRID), EvidenceGrid(GRID, z_min=0.0)
    dirs = fan()
    for k, x in enumerate(np.arange(-45.0, 25.0, 0.5)):
        est = State(position=[x, 1.0, ALT], velocity=[6.0, 0.0, 0.0])
        u = dirs @ est.R_world_body.T
        r = cast(est.position, u)
        r = r + rng.normal(0.0, 0.05, r.size)
        insert_scan(hm, eg, LaserScan(k / 12.5, r, dirs, np.zeros(3), MAX_RANGE, 0.05), est)
    return hm, eg


def box_cells(shrink: int) -> np.ndarray:
    """Cells of the box footprint, less ``shrink`` rings at its edge; shape (R, C) bool."""
    lo = BOX_LO[:2] + shrink * RES
    hi = BOX_HI[:2] - shrink * RES
    return GRID.mask_of_box(lo, hi)


def test_height_map_shows_the_box_and_the_ground(maps) -> None:
    hm, _ = maps
    inner = box_cells(0) & hm.observed
    assert inner.sum() >= 12
    np.testing.assert_allclose(hm.height[inner], 9.0, atol=0.3)
    far = ~GRID.mask_of_box(BOX_LO[:2] - 2 * RES, BOX_HI[:2] + 2 * RES) & hm.observed
    assert far.sum() > 150
    np.testing.assert_allclose(hm.height[far], 0.0, atol=0.3)
    # The DSM never loses the box at its edges: no footprint cell reads below the roof.
    assert np.all(hm.height[box_cells(0) & hm.observed] > 8.5)


def test_evidence_grid_shows_the_box(maps) -> None:
    hm, eg = maps
    top = eg.occupied_top()
    inner = box_cells(0) & hm.observed
    k_roof = math.floor((9.0 - eg.z_bottom) / eg.z_resolution)
    roof_top = eg.z_bottom + (k_roof + 1) * eg.z_resolution
    assert np.all(top[inner] == pytest.approx(roof_top))
    ground = ~GRID.mask_of_box(BOX_LO[:2] - 2 * RES, BOX_HI[:2] + 2 * RES) & np.isfinite(top)
    assert ground.sum() > 150 and np.all(top[ground] < 2.0)
    assert eg.is_free([36.0, 1.0, 15.0])  # the air over the roof
    assert not eg.is_free([36.0, 1.0, 4.0])  # inside the building: never seen
    assert eg.max_occupied_height_near((25.0, 1.0), 6.0) == pytest.approx(roof_top)
    assert eg.max_occupied_height_near((0.0, 1.0), 6.0) < 2.0
