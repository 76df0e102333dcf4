"""Navigation-aware mapping: the estimate's uncertainty into the map, and scan-to-map
registration that corrects the estimate's drift (issue 14 item 4, docs/navigation.md).

A GPS/INS reports how good its solution is (a covariance beside every fix);
:class:`NavAccuracy` is that report as the agent reads it: 1-sigma position error per
horizontal axis and vertically, tilt and heading, and the correlation time of the slow
part. It is derived from the error model's parameters
(:attr:`swarmsearch.sim.navigation.NavigationParams.accuracy`), never from the error
itself.

With :attr:`NavMappingParams.nav_aware` the agent keeps a *mapping correction* ``c``
(world ENU m): every scan is placed with ``estimate.position + c``. Before the scan
goes into the map, :func:`register_scan` estimates how far it sits from the agent's own
map, ``delta = (dx, dy, dz)``, against a :class:`ReferenceMap` (per map cell the
plain mean and spread of the returns inserted so far; the top-surface height map
leans to the highest of its returns, so a registration against it walks downwards):

1. ``dz``: every return that falls in a well-seen reference cell whose own spread is
   small and whose 3 x 3 neighbourhood is known and flat (so a small horizontal error
   does not change the cell's height) gives a residual ``z - mean``; the offset is
   minus their median, refined by the mean of the residuals within 3 robust sigmas
   (1.4826 MAD);
2. ``dx, dy`` (optional, off by default: unreliable on 10 ft cells,
   docs/navigation.md): a grid search over ``(2 k + 1)^2`` horizontal shifts within
   3 sigma of the drift expected since the last registration, minimising the sum of
   truncated squared standardised height residuals ``min(r^2 / s2, cap^2) + log s2``
   (a truncated Gaussian negative log-likelihood, with ``s2`` the return's variance
   plus the spread of the reference cell's returns) over the reference cells seen
   often enough (roof edges carry the information) plus the prior
   ``dx^2 / s_dx^2 + dy^2 / s_dy^2``, so a scan over flat ground stays where it is;
3. ``dz`` again at the chosen shift.

Each step is bounded by 3 sigma of the drift expected since the last successful
registration. The agent follows the slow part of the error with a Kalman filter per
axis on ``c`` (``Agent._insert_scan_nav_aware``); vertically it places the scan where
its registration puts it. The correction is bounded by ``max_correction_sigmas``
times the standard deviation of a difference of two errors (``sqrt(2)`` sigma, the error now
against the error the map was made with). The map then stays consistent with itself:
its frame is the error of the first scans, a constant offset that building detection
does not see (it thresholds the height above its own ground estimate) but the truth
does (``mapping.height_rmse_m`` and ``mapping.height_bias_m`` in ``result.json``).

Each return's height variance then grows by the uncertainty of the scan's placement
relative to the map: the registration's standard error (or, without a registration,
the filter's sigma of the drift since the last one with this fix's jitter) squared, plus
the attitude term ``(range * tilt_sigma)^2`` through the beam model
(:class:`~swarmsearch.mapping.scan_points.LaserHeightModel`'s angular sigma). The
absolute error (the map frame's offset) is common to every cell and is left out on
purpose: added to every return it would widen the fusion gate until a roof and the
street beside it fuse into one average height.

Received terrain (:func:`received_offset`): on the cells both the sender and the own
sensors have seen, flat and confident, the median of ``other - own`` is the sender's
vertical offset, removed before the trust rule and the merge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from swarmsearch.validate import nonnegative, positive, refuse, whole

__all__ = [
    "NavAccuracy",
    "NavMappingParams",
    "ReferenceMap",
    "Registration",
    "received_offset",
    "register_scan",
]


@dataclass(frozen=True)
class NavAccuracy:
    """What the navigation system reports about its own accuracy (1-sigma).

    All zero (the default) is an exact estimate: nothing is corrected and no variance
    is added.

    Attributes
    ----------
    horizontal_sigma_m, vertical_sigma_m : float
        The slowly varying (correlated) position error, per horizontal axis and up, m.
    horizontal_white_sigma_m, vertical_white_sigma_m : float
        The fix-to-fix jitter, m.
    tilt_sigma_rad, yaw_sigma_rad : float
        Roll and pitch, and heading, rad.
    correlation_time_s : float
        Correlation time of the slow position error, s (> 0).
    """

    horizontal_sigma_m: float = 0.0
    vertical_sigma_m: float = 0.0
    horizontal_white_sigma_m: float = 0.0
    vertical_white_sigma_m: float = 0.0
    tilt_sigma_rad: float = 0.0
    yaw_sigma_rad: float = 0.0
    correlation_time_s: float = 60.0

    def __post_init__(self) -> None:
        nonnegative(
            self,
            "horizontal_sigma_m",
            "vertical_sigma_m",
            "horizontal_white_sigma_m",
            "vertical_white_sigma_m",
            "tilt_sigma_rad",
            "yaw_sigma_rad",
        )
        positive(self, "correlation_time_s")

    @property
    def exact(self) -> bool:
        """Whether every sigma is zero."""
        return (
            self.horizontal_sigma_m
            == self.vertical_sigma_m
            == self.horizontal_white_sigma_m
            == self.vertical_white_sigma_m
            == self.tilt_sigma_rad
            == self.yaw_sigma_rad
            == 0.0
        )

    def drift_sigma(self, dt_s: float) -> tuple[float, float]:
        """1-sigma change of the position error over ``dt_s`` seconds, (horizontal, up), m.

        ``sqrt(2 s^2 (1 - exp(-dt / tau)) + 2 w^2)`` for a first-order Gauss-Markov
        error ``s`` and white jitter ``w``; ``inf`` or no previous fix gives
        :meth:`offset_sigma`.
        """
        if not math.isfinite(dt_s):
            return self.offset_sigma()
        g = -math.expm1(-max(dt_s, 0.0) / self.correlation_time_s)
        h = math.sqrt(2.0 * (self.horizontal_sigma_m**2 * g + self.horizontal_white_sigma_m**2))
        v = math.sqrt(2.0 * (self.vertical_sigma_m**2 * g + self.vertical_white_sigma_m**2))
        return h, v

    def offset_sigma(self) -> tuple[float, float]:
        """1-sigma of the difference of two independent errors, (horizontal, up), m."""
        h = math.sqrt(2.0 * (self.horizontal_sigma_m**2 + self.horizontal_white_sigma_m**2))
        v = math.sqrt(2.0 * (self.vertical_sigma_m**2 + self.vertical_white_sigma_m**2))
        return h, v


@dataclass(frozen=True)
class NavMappingParams:
    """Navigation-aware mapping, the ``mapping`` block (``--set mapping.nav_aware=true``).

    Off by default: the paper's maps take the estimate as exact, and every result
    stays what it was.

    Attributes
    ----------
    nav_aware : bool
        Carry the navigation accuracy into the map and correct the drift.
    register : bool
        Align each scan against the own map before inserting it (with ``nav_aware``).
    horizontal : bool
        Estimate the horizontal offset too, not only the vertical one. Off by default:
        measured on ``mckenna`` it made the map frame wander more than the raw
        estimate's horizontal error does (docs/navigation.md).
    align_received : bool
        Remove a teammate's vertical offset from its terrain before merging it.
    max_correction_sigmas : float
        Bound of the mapping correction, in sigmas of the difference of two errors.
    step_sigmas : float
        Bound of one registration step, in sigmas of the drift since the last one.
    min_points : int
        Fewest usable returns for a registration (else the scan is not moved).
    max_cell_sigma_m : float
        Received terrain is compared with own cells of a height sigma up to this, m.
    min_cell_count : int
        Reference cells (:class:`ReferenceMap`) with fewer returns are not used.
    horizontal_measurement_sigma_m : float
        1-sigma of one scan's horizontal offset estimate, m: with the fix-to-fix
        jitter, the measurement noise of the filter that follows the slow drift.
    flat_tolerance_m : float
        A reference cell counts as flat for the vertical offset when its 8 neighbours
        are known and their means within this of its own, m.
    max_spread_m : float
        ... and the standard deviation of its own returns at most this, m (the
        returns' noise is 0.2-0.4 m at the scanner's range).
    search_steps : int
        Half-width of the horizontal grid search, in steps: ``(2 k + 1)^2`` shifts.
    residual_cap_sigmas : float
        Truncation of a standardised residual in the horizontal cost.
    min_step_m : float
        Smallest horizontal search step, m (the window is 3 drift sigmas wide).
    received_min_cells : int
        Fewest overlapping cells before a teammate's offset is estimated.
    all_into_reference : bool
        Every scan goes into the reference layer, registered or not. False: an
        unregistered scan only into cells seen fewer than ``min_cell_count`` times
        (new ground), so that it cannot drag the reference into its drifted frame;
        measured worse on ``mckenna`` (docs/navigation.md).
    terrain_relative : bool
        Hold the mapping height above the ground the own map shows round the aircraft
        (the low tenth of the observed heights within ``terrain_window_m``), as a laser
        altimeter would, instead of above the mission's ground reference in the
        estimate's frame: a vertical navigation error then shifts the map, not the
        height the aircraft flies at (with ``nav_aware``; measured in
        docs/navigation.md).
    terrain_window_m : float
        Half-width of that window, m (> 0).
    """

    nav_aware: bool = False
    register: bool = True
    horizontal: bool = False
    align_received: bool = True
    max_correction_sigmas: float = 3.0
    step_sigmas: float = 3.0
    min_points: int = 30
    max_cell_sigma_m: float = 0.5
    min_cell_count: int = 3
    horizontal_measurement_sigma_m: float = 0.5
    flat_tolerance_m: float = 0.5
    max_spread_m: float = 1.0
    search_steps: int = 6
    residual_cap_sigmas: float = 3.0
    min_step_m: float = 0.05
    received_min_cells: int = 20
    all_into_reference: bool = True
    terrain_relative: bool = True
    terrain_window_m: float = 30.0

    def __post_init__(self) -> None:
        for name in ("nav_aware", "register", "horizontal", "align_received",
                     "all_into_reference", "terrain_relative"):  # fmt: skip
            if not isinstance(getattr(self, name), bool):
                refuse(self, name, f"expected true or false, got {getattr(self, name)!r}")
        positive(
            self,
            "max_correction_sigmas",
            "step_sigmas",
            "max_cell_sigma_m",
            "flat_tolerance_m",
            "max_spread_m",
            "residual_cap_sigmas",
            "min_step_m",
        )
        whole(self, "min_points", minimum=1)
        whole(self, "min_cell_count", minimum=1)
        positive(self, "horizontal_measurement_sigma_m", "terrain_window_m")
        whole(self, "search_steps", minimum=0)
        whole(self, "received_min_cells", minimum=1)


@dataclass(frozen=True)
class Registration:
    """One scan's offset against the map.

    Attributes
    ----------
    offset : ndarray of shape (3,)
        ``(dx, dy, dz)`` to add to the scan's points, m (zeros if not ``ok``).
    sigma_z : float
        Standard error of ``dz``, m (``nan`` if not ``ok``).
    n_points : int
        Returns the vertical offset was estimated from.
    ok : bool
        Whether there were enough of them.
    """

    offset: NDArray[np.float64]
    sigma_z: float
    n_points: int
    ok: bool


@njit(cache=True)
def _reference_insert(mean, m2, count, px, py, pz, x0, y0, res, cap, below):
    # Welford's running mean and (population) variance per cell, the count capped at
    # ``cap`` so that the mean can still follow a slow change; only into cells seen
    # fewer than ``below`` times.
    n_rows, n_cols = mean.shape
    for i in range(px.size):
        c = int(math.floor((px[i] - x0) / res))
        r = int(math.floor((py[i] - y0) / res))
        if r < 0 or r >= n_rows or c < 0 or c >= n_cols or count[r, c] >= below:
            continue
        n = count[r, c] + 1.0
        if n > cap:
            n = cap
        d = pz[i] - mean[r, c] if count[r, c] > 0 else 0.0
        if count[r, c] == 0:
            mean[r, c] = pz[i]
            m2[r, c] = 0.0
        else:
            mean[r, c] += d / n
            m2[r, c] = (m2[r, c] * (n - 1.0) + d * (pz[i] - mean[r, c])) / n
            if m2[r, c] < 0.0:
                m2[r, c] = 0.0
        count[r, c] = n


class ReferenceMap:
    """The layer scans are registered against: per cell the plain mean of the returns'
    heights and their spread (``m2 / count`` is the variance within the cell).

    The top-surface height map is the wrong reference: a cell there leans towards the
    highest of its returns, so a fresh return lies below it on average, and a
    registration against it walks downwards scan after scan. A mean made from the same
    kind of returns has no such bias.

    Parameters
    ----------
    shape : tuple of int
        The map grid's (rows, cols).
    origin : tuple of float
        Its south-west corner, m.
    resolution : float
        Its cell side, m.
    count_cap : float
        The running mean's longest memory, returns.
    """

    def __init__(
        self,
        shape: tuple[int, int],
        origin: tuple[float, float],
        resolution: float,
        count_cap: float = 50.0,
    ) -> None:
        self.mean = np.zeros(shape)
        self.m2 = np.zeros(shape)
        self.count = np.zeros(shape)
        self.origin = (float(origin[0]), float(origin[1]))
        self.resolution = float(resolution)
        self.count_cap = float(count_cap)

    def insert(self, points: NDArray[np.float64], *, below: float = math.inf) -> None:
        """Add returns (world ENU m, shape (K, 3)) as the height map bins them.

        ``below``: only into cells seen fewer times than this. An unregistered scan
        may extend the reference over new ground but must not drag the cells already
        there into its own, unknown, frame.
        """
        pts = np.ascontiguousarray(points, dtype=np.float64)
        if pts.shape[0]:
            _reference_insert(
                self.mean, self.m2, self.count,
                np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                np.ascontiguousarray(pts[:, 2]),
                self.origin[0], self.origin[1], self.resolution, self.count_cap,
                float(below),
            )  # fmt: skip


@njit(cache=True)
def _flat_residuals(
    px, py, pz, mean, m2, count, x0, y0, res, min_count, flat_tol, max_spread, ox, oy
):
    # z - mean for returns (shifted by ox, oy) in cells seen min_count times whose
    # spread is within max_spread and whose 3 x 3 neighbours are all known with means
    # within flat_tol; nan elsewhere.
    n_rows, n_cols = mean.shape
    out = np.full(px.size, np.nan)
    tol2 = max_spread * max_spread
    for i in range(px.size):
        c = int(math.floor((px[i] + ox - x0) / res))
        r = int(math.floor((py[i] + oy - y0) / res))
        if r < 1 or r >= n_rows - 1 or c < 1 or c >= n_cols - 1:
            continue
        if count[r, c] < min_count or m2[r, c] > tol2:
            continue
        hc = mean[r, c]
        flat = True
        known = 0
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                if count[r + dr, c + dc] >= 1:
                    known += 1
                    if abs(mean[r + dr, c + dc] - hc) > flat_tol:
                        flat = False
        # All nine known: a cell at the frontier of the map is young and may hold
        # drifted returns (measured: admitting frontier cells with four known
        # neighbours lowered the 10-seed recall from 0.92 to 0.82).
        if flat and known == 9:
            out[i] = pz[i] - hc
    return out


@njit(cache=True)
def _shift_costs(px, py, pz, pvar, mean, m2, count, x0, y0, res, min_count, cap2, shifts, s2):
    # Truncated standardised squared height residuals summed per horizontal shift,
    # over the returns that fall in a known cell at every corner of the window (so
    # each shift sees the same returns), plus the Gaussian prior on the shift.
    n_rows, n_cols = mean.shape
    w = shifts.max() if shifts.size else 0.0
    use = np.zeros(px.size, np.bool_)
    for i in range(px.size):
        ok = True
        for cx in (-w, 0.0, w):
            for cy in (-w, 0.0, w):
                c = int(math.floor((px[i] + cx - x0) / res))
                r = int(math.floor((py[i] + cy - y0) / res))
                if r < 0 or r >= n_rows or c < 0 or c >= n_cols or count[r, c] < min_count:
                    ok = False
        use[i] = ok
    k = shifts.size
    cost = np.zeros((k, k))
    for a in range(k):
        for b in range(k):
            s = 0.0
            for i in range(px.size):
                if not use[i]:
                    continue
                c = int(math.floor((px[i] + shifts[a] - x0) / res))
                r = int(math.floor((py[i] + shifts[b] - y0) / res))
                if count[r, c] < min_count:
                    s += cap2 + math.log(100.0)
                    continue
                e = pz[i] - mean[r, c]
                var = pvar[i] + m2[r, c] + 0.01
                q = e * e / var
                # The Gaussian's negative log-likelihood: without the log term a
                # shift that puts returns into mixed cells (a roof edge's wide
                # spread) would look better than one that keeps them in pure cells.
                s += (q if q < cap2 else cap2) + math.log(var)
            cost[a, b] = s + (shifts[a] ** 2 + shifts[b] ** 2) / s2
    return cost, int(use.sum())


def _robust_offset(res: NDArray[np.float64]) -> tuple[float, float, int]:
    """Median, then the mean within 3 robust sigmas; (offset, standard error, count)."""
    r = res[np.isfinite(res)]
    if r.size == 0:
        return 0.0, math.nan, 0
    med = float(np.median(r))
    mad = 1.4826 * float(np.median(np.abs(r - med)))
    keep = r[np.abs(r - med) <= 3.0 * max(mad, 0.05)]
    mean = float(keep.mean())
    sd = float(keep.std()) if keep.size > 1 else max(mad, 0.05)
    return mean, max(sd, 0.01) / math.sqrt(keep.size), int(keep.size)


def register_scan(
    points: NDArray[np.float64],
    point_variance: NDArray[np.float64],
    reference: ReferenceMap,
    *,
    drift_sigma: tuple[float, float],
    params: NavMappingParams,
) -> Registration:
    """Estimate the offset that puts a scan on the map (see the module docstring).

    Parameters
    ----------
    points : ndarray of shape (K, 3)
        The scan's returns as placed (world ENU m).
    point_variance : ndarray of shape (K,)
        Their height variances, m^2.
    reference : ReferenceMap
        The layer to register against (the returns inserted so far).
    drift_sigma : tuple of float
        Expected 1-sigma drift since the last registration, (horizontal, up), m: the
        bound (``step_sigmas`` of it) and the prior of the horizontal search.
    params : NavMappingParams

    Returns
    -------
    Registration
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    none = Registration(np.zeros(3), math.nan, 0, False)
    if pts.shape[0] < params.min_points:
        return none
    px, py, pz = (np.ascontiguousarray(pts[:, i]) for i in range(3))
    ref = reference
    x0, y0 = ref.origin
    res = ref.resolution
    mc = float(params.min_cell_count)
    tol = params.flat_tolerance_m
    spread = params.max_spread_m
    sh, sv = drift_sigma
    bound_z = params.step_sigmas * max(sv, 1e-3)
    bound_h = params.step_sigmas * max(sh, 1e-3)

    def dz_at(ox: float, oy: float) -> tuple[float, float, int]:
        # The offset to add is minus the residual.
        r = _flat_residuals(
            px, py, pz, ref.mean, ref.m2, ref.count, x0, y0, res, mc, tol, spread, ox, oy
        )
        off, se, n = _robust_offset(r)
        return -off, se, n

    dz, se, n = dz_at(0.0, 0.0)
    if n < params.min_points:
        return none
    dz = float(np.clip(dz, -bound_z, bound_z))
    dx = dy = 0.0
    k = params.search_steps
    if params.horizontal and k > 0 and sh > 0:
        step = max(bound_h / k, params.min_step_m)
        shifts = step * np.arange(-k, k + 1, dtype=np.float64)
        pvar = np.ascontiguousarray(point_variance, dtype=np.float64)
        cost, used = _shift_costs(
            px, py, pz + dz, pvar, ref.mean, ref.m2, ref.count, x0, y0, res, mc,
            params.residual_cap_sigmas**2, shifts, sh * sh,
        )  # fmt: skip
        if used >= params.min_points:
            a, b = np.unravel_index(int(np.argmin(cost)), cost.shape)
            dx, dy = float(shifts[a]), float(shifts[b])
            if dx or dy:
                dz1, se1, n1 = dz_at(dx, dy)
                if n1 >= params.min_points:
                    dz, se, n = float(np.clip(dz1, -bound_z, bound_z)), se1, n1
    return Registration(np.array([dx, dy, dz]), se, n, True)


def received_offset(
    flat_idx: NDArray[np.int64],
    other_height: NDArray[np.float64],
    own_height: NDArray[np.float64],
    own_variance: NDArray[np.float64],
    own_time: NDArray[np.float64],
    *,
    params: NavMappingParams,
) -> NDArray[np.float64]:
    """The residuals ``other - own`` of received cells on confident own-sensor cells.

    Their median is the sender's vertical offset against the own map.

    Parameters
    ----------
    flat_idx : ndarray of int, shape (K,)
        Received cells (flat indices into the own map).
    other_height : ndarray of shape (K,)
        Their heights, m.
    own_height, own_variance, own_time : ndarray of shape (R, C)
        The own map and when the own sensors saw each cell (``nan`` never).
    params : NavMappingParams
        ``max_cell_sigma_m`` selects the confident own cells.

    Returns
    -------
    ndarray of shape (M,)
        ``other - own`` where both are known, the own cell is confident and the own
        sensors saw it, m.

    >>> h = np.array([[1.0, 2.0, np.nan]]); v = np.full((1, 3), 0.01)
    >>> received_offset(np.arange(3), np.array([1.5, 2.5, 9.0]), h, v, np.zeros((1, 3)),
    ...                 params=NavMappingParams())
    array([0.5, 0.5])
    """
    idx = np.asarray(flat_idx, dtype=np.int64)
    other = np.asarray(other_height, dtype=np.float64)
    own = own_height.ravel()[idx]
    ok = (
        np.isfinite(own)
        & np.isfinite(own_time.ravel()[idx])
        & (own_variance.ravel()[idx] <= params.max_cell_sigma_m**2)
        & np.isfinite(other)
    )
    return other[ok] - own[ok]
