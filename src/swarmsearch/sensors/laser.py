"""A Sick LD-MRS-like multi-layer laser scanner, rigidly nose-mounted, over a DSM.

The paper's second aircraft carries a Sick LD-MRS on its nose (Johnson et al. 2013,
Fig. 9). This model fires the scanner's beam pattern (4 layers x N azimuths) from the
mount on the airframe, turns it with the aircraft's full attitude, casts it against the
truth height raster (:func:`swarmsearch.sensors.raycast.cast_rays`) and reports what
the device would: ranges along known body-frame beams, with Gaussian range noise and
the device's range quantisation, nan where a beam returned nothing.

A scan is treated as instantaneous at its time stamp: at 12.5 Hz a beam sweep lasts
80 ms, in which the aircraft moves under 1 m at the paper's speeds, well inside the
3.048 m map cells the agents build.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch import paper
from swarmsearch.geometry.frames import rot_y
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.canopy import CanopyBounds, canopy_bounds, cast_canopy
from swarmsearch.sensors.dsm_bounds import SurfaceBounds, surface_bounds
from swarmsearch.sensors.raycast import cast_rays
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.validate import fail, refuse
from swarmsearch.vehicles.state import State

__all__ = ["LaserParams", "LaserScanner"]

_MAX_FOV_DEG = 110.0  # the LD-MRS's widest horizontal field of view (2 layers, +50..-60 deg)


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


@dataclass(frozen=True)
class LaserParams:
    """Beam pattern, noise and mounting of an LD-MRS-like scanner.

    Defaults are the Sick LD-MRS datasheet values (REFERENCE.md) and the paper's
    Table 1 sensor range. Azimuth is measured in the scanner's scan plane,
    counterclockwise seen from above (positive = left, as body FLU yaw), 0 on the
    nose; layer elevation is measured from the scan plane, positive up.

    Attributes
    ----------
    layers_deg : tuple of float
        Elevation of each layer about the scan plane, degrees. The LD-MRS has 4
        layers 0.8 deg apart (3.2 deg vertical aperture): -1.2, -0.4, +0.4, +1.2.
    azimuth_min_deg, azimuth_max_deg : float
        The horizontal field of view, degrees. The datasheet's 4-layer window is
        +35..-50 deg: 85 deg, offset to the right (SICK's ROS driver uses the same
        REP 103 sense as here; its 2-layer window runs from +50 deg on the left to
        -60 deg on the right, sick_ldmrs_driver/cfg/SickLDMRSDriver.cfg). The default
        centres the same 85 deg on the nose (-42.5..+42.5) so that the swath is
        symmetric about the track, which the search planners assume;
        ``azimuth_min_deg=-50, azimuth_max_deg=35`` restores the datasheet's window.
        At most 110 deg wide (the 2-layer field of view), within +-90 deg of the nose.
    angular_step_deg : float
        Azimuth step, degrees (datasheet: 0.125, 0.25, 0.5 or 1.0); the field of view
        must be a whole number of steps. Beams sit at the centres of the steps, so the
        default gives 340 azimuths from -42.375 to +42.375 deg.
    scan_rate_hz : float
        Scans per second (datasheet: 12.5, 25 or 50 Hz).
    max_range_m : float
        Working range, metres: the paper's "~200 ft" (Table 1), 60.96 m.
    range_sigma_m : float
        1-sigma Gaussian range noise, metres (datasheet accuracy about 10 cm).
    range_resolution_m : float
        Range quantisation step, metres (datasheet 4 cm); 0 disables quantisation.
    mount_offset_m : tuple of 3 float
        Scanner position in the body FLU frame, metres: on the nose, below the
        fuselage datum (the GTMax's nose mount, Fig. 9; the exact figures are ours).
    mount_pitch_deg : float
        Downward tilt of the scan plane on its rigid mount, degrees (positive = beams
        down, the FLU nose-down sense). A beam at azimuth ``az`` in the scan plane has
        depression ``asin(cos(az) sin(pitch))``, so the edges of the fan look down less
        than its centre. The default maximises the flat-ground swath in level flight
        at the paper's 22.86 m mapping altitude (scanner 22.56 m up). Swath width by
        pitch, scanned over 20..40 deg in 0.01 deg steps: 22 deg: 42 m (20% of beams
        return: the centre hits at 61 m, the edges miss the ground within range);
        26 deg: 73 m (76%); 28.5-32 deg: a plateau of 80.5-82.2 m, peak 82.2 m at
        30.6 deg; 32 deg: 81.4 m (100%); 35 deg: 74.8 m (100%, all returns short).
        The width peaks where the scan plane's edge beams just reach the ground at
        maximum range, ``asin(h / (R cos 42.4 deg)) = 30.1`` deg in closed form (the
        discrete peak wanders with the beam sampling). We take 30 deg: a swath 81.0 m
        wide and 38.1-43.1 m ahead of the aircraft, 97% of beams returning, centre
        slant range 45 m. A 9 deg nose-up flare leaves 21 deg, where only 7% of the
        beams reach the ground (a real effect, REFERENCE.md).
    """

    layers_deg: tuple[float, ...] = (-1.2, -0.4, 0.4, 1.2)
    azimuth_min_deg: float = -42.5
    azimuth_max_deg: float = 42.5
    angular_step_deg: float = 0.25
    scan_rate_hz: float = 12.5
    max_range_m: float = paper.SENSOR_RANGE_M
    range_sigma_m: float = 0.1
    range_resolution_m: float = 0.04
    mount_offset_m: tuple[float, float, float] = (1.5, 0.0, -0.3)
    mount_pitch_deg: float = 30.0

    def __post_init__(self) -> None:
        layers = tuple(float(v) for v in self.layers_deg)
        object.__setattr__(self, "layers_deg", layers)
        offset = tuple(float(v) for v in self.mount_offset_m)
        object.__setattr__(self, "mount_offset_m", offset)
        if len(layers) == 0 or not all(math.isfinite(v) and abs(v) < 90.0 for v in layers):
            fail(self, "layers_deg", "one or more angles in (-90, 90)", layers)
        lo, hi = self.azimuth_min_deg, self.azimuth_max_deg
        if not (_finite(lo, hi) and -90.0 <= lo < hi <= 90.0):
            fail(self, "azimuth_min_deg, azimuth_max_deg", "min < max within [-90, 90]", (lo, hi))
        if hi - lo > _MAX_FOV_DEG + 1e-9:
            refuse(
                self,
                "azimuth_min_deg, azimuth_max_deg",
                f"expected a field of view of at most the LD-MRS's {_MAX_FOV_DEG} deg, "
                f"got {hi - lo} deg",
            )
        step = self.angular_step_deg
        if not (_finite(step) and step > 0):
            fail(self, "angular_step_deg", "a positive number", step)
        steps = (hi - lo) / step
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            fail(
                self,
                "angular_step_deg",
                f"a step dividing the field of view {hi - lo} deg into a whole number of steps",
                step,
            )
        if not (_finite(self.scan_rate_hz) and self.scan_rate_hz > 0):
            fail(self, "scan_rate_hz", "a positive number", self.scan_rate_hz)
        if not (_finite(self.max_range_m) and self.max_range_m > 0):
            fail(self, "max_range_m", "a positive number", self.max_range_m)
        if not (_finite(self.range_sigma_m) and self.range_sigma_m >= 0):
            fail(self, "range_sigma_m", "a non-negative number", self.range_sigma_m)
        if not (_finite(self.range_resolution_m) and self.range_resolution_m >= 0):
            fail(self, "range_resolution_m", "a non-negative number", self.range_resolution_m)
        if len(offset) != 3 or not _finite(*offset):
            fail(self, "mount_offset_m", "3 finite numbers", offset)
        if not (_finite(self.mount_pitch_deg) and -90.0 < self.mount_pitch_deg < 90.0):
            fail(self, "mount_pitch_deg", "an angle in (-90, 90)", self.mount_pitch_deg)

    @property
    def fov_deg(self) -> float:
        """Horizontal field of view, degrees."""
        return self.azimuth_max_deg - self.azimuth_min_deg

    @property
    def n_azimuths(self) -> int:
        """Beams per layer."""
        return round(self.fov_deg / self.angular_step_deg)

    @property
    def n_layers(self) -> int:
        return len(self.layers_deg)

    @property
    def n_rays(self) -> int:
        """Beams per scan.

        >>> LaserParams().n_rays
        1360
        """
        return self.n_layers * self.n_azimuths

    @property
    def rays_per_second(self) -> float:
        """Beams fired per second.

        >>> LaserParams().rays_per_second
        17000.0
        """
        return self.n_rays * self.scan_rate_hz

    @property
    def scan_period_s(self) -> float:
        return 1.0 / self.scan_rate_hz


class LaserScanner:
    """A rigidly mounted LD-MRS-like scanner: the beam pattern and its scan of a DSM.

    A :class:`~swarmsearch.sensors.base.Sensor` (``kind = "laser"``): :meth:`read` is
    :meth:`scan`; :meth:`view_range_m` and :meth:`swath_m` come from
    :meth:`ground_footprint`.

    Parameters
    ----------
    params : LaserParams
        Beam pattern, noise and mounting.

    Attributes
    ----------
    directions_body : ndarray of shape (n_rays, 3), float64, read-only
        Unit beam directions in body FLU, mount rotation applied: a forward-pointing
        fan pitched down by ``mount_pitch_deg``. Layer-major: ray
        ``k = layer * n_azimuths + i`` so ``ranges.reshape(n_layers, n_azimuths)`` is
        a range image, azimuth increasing (right to left) along each row.
    origin_body : ndarray of shape (3,), float64, read-only
        Scanner position in body FLU, metres.
    azimuths_rad, elevations_rad : ndarray of shape (n_rays,), float64, read-only
        Each beam's azimuth and layer elevation in the scanner's own frame.

    Examples
    --------
    >>> scanner = LaserScanner()
    >>> scanner.directions_body.shape
    (1360, 3)
    >>> near, far, width = scanner.ground_footprint(paper.MAPPING_ALTITUDE_M)
    >>> round(near, 1), round(far, 1), round(width, 1)
    (38.1, 43.1, 81.0)
    """

    kind = "laser"

    def __init__(self, params: LaserParams | None = None) -> None:
        self.params = LaserParams() if params is None else params
        p = self.params
        step = math.radians(p.angular_step_deg)
        az = math.radians(p.azimuth_min_deg) + (np.arange(p.n_azimuths) + 0.5) * step
        el = np.radians(np.asarray(p.layers_deg))
        el_grid, az_grid = np.meshgrid(el, az, indexing="ij")  # (layers, azimuths)
        self.azimuths_rad = _frozen(az_grid.ravel())
        self.elevations_rad = _frozen(el_grid.ravel())
        ce = np.cos(self.elevations_rad)
        in_sensor = np.stack(
            [
                ce * np.cos(self.azimuths_rad),
                ce * np.sin(self.azimuths_rad),
                np.sin(self.elevations_rad),
            ],
            axis=-1,
        )
        # rot_y with a positive angle turns +x towards -z: the FLU "nose down" sense.
        r_body_sensor = rot_y(math.radians(p.mount_pitch_deg))
        self.directions_body = _frozen(in_sensor @ r_body_sensor.T)
        self.origin_body = _frozen(np.array(p.mount_offset_m, dtype=float))
        # The bounds of the last read-only DSM scanned (see scan()); weak, so a
        # scanner never keeps a world's raster alive.
        self._bounds_cache: tuple[weakref.ref, SurfaceBounds] | None = None
        self._canopy_cache: tuple[weakref.ref, CanopyBounds] | None = None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_bounds_cache"] = None  # weak references do not pickle
        state["_canopy_cache"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        state.setdefault("_canopy_cache", None)
        self.__dict__.update(state)

    def __repr__(self) -> str:
        return f"LaserScanner({self.params!r})"

    @property
    def n_rays(self) -> int:
        return self.params.n_rays

    def world_rays(self, state: State) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The beams in the world frame for an aircraft state.

        Returns
        -------
        origin : ndarray of shape (3,)
            The scanner's world ENU position, metres.
        directions : ndarray of shape (n_rays, 3)
            World unit beam directions (full attitude: roll, pitch and yaw).
        """
        r_world_body = state.R_world_body
        origin = state.position + r_world_body @ self.origin_body
        return origin, self.directions_body @ r_world_body.T

    def scan(
        self,
        dsm: ArrayLike,
        grid: GridSpec,
        state: State,
        t: float,
        rng: np.random.Generator,
        *,
        outside_height: float = 0.0,
        bounds: SurfaceBounds | None = None,
        canopy: Any = None,
    ) -> LaserScan:
        """One scan of the truth surface from the aircraft's true state.

        Parameters
        ----------
        dsm : array_like of shape (R, C), float64
            Truth surface heights on ``grid``, metres.
        grid : GridSpec
            The DSM's grid.
        state : State
            The aircraft's true state; the mount is rigid, so the beams turn with the
            full attitude (a nose-up flare lifts the fan off the ground).
        t : float
            Scan time stamp, s.
        rng : numpy.random.Generator
            Source of the range noise. Exactly ``n_rays`` standard normals are drawn
            per scan, whatever the scene, so a run's stream does not depend on hits.
        outside_height : float, keyword-only
            Ground height beyond the raster, metres.
        bounds : SurfaceBounds or None, keyword-only
            ``surface_bounds(dsm)`` (:func:`~swarmsearch.sensors.raycast.surface_bounds`),
            computed once by the caller for a static DSM. ``None``: a read-only
            ``dsm`` array (as :class:`swarmsearch.world` hands out) is taken to be
            immutable, and its bounds are computed on its first scan and reused; a
            writable one has them recomputed every scan, which costs more than the
            scan itself (0.4 ms against 0.2 ms on the McKenna DSM).
        canopy : object or None, keyword-only
            Porous crowns (:class:`swarmsearch.world.Canopy`: ``solid_dsm``,
            ``crown_top``, ``extinction``, read-only arrays on ``grid``). Given, the
            beams are cast against ``canopy.solid_dsm`` instead of ``dsm`` and may
            return from a crown (:func:`~swarmsearch.sensors.canopy.cast_canopy`); the
            scan then carries each crowned beam's last echo too. Per scan it draws
            ``n_rays`` uniforms and ``n_rays`` more normals after the range noise.
            None (default): the solid surface, the stream and the scan as before.

        Returns
        -------
        LaserScan
            Noisy, quantised ranges in ``[0, max_range_m]`` (nan: no return) along
            :attr:`directions_body`.
        """
        p = self.params
        origin, directions = self.world_rays(state)
        if canopy is not None:
            dsm = canopy.solid_dsm
            bounds = None  # those of the solid surface, cached below
        if bounds is None:
            bounds = self._cached_bounds(dsm)
        true_ranges = cast_rays(
            dsm,
            grid,
            origin,
            directions,
            p.max_range_m,
            outside_height=outside_height,
            bounds=bounds,
        )
        noise = rng.standard_normal(self.n_rays)
        last = None
        if canopy is not None:
            u = rng.random(self.n_rays)
            last_noise = rng.standard_normal(self.n_rays)
            first, crowned = cast_canopy(
                canopy.solid_dsm,
                canopy.crown_top,
                canopy.extinction,
                grid,
                origin,
                directions,
                true_ranges,
                u,
                p.max_range_m,
                bounds=self._cached_canopy_bounds(canopy),
            )
            last = self._noisy(np.where(crowned, true_ranges, np.nan), last_noise)
            true_ranges = first
        return LaserScan(
            t=float(t),
            ranges=self._noisy(true_ranges, noise),
            directions_body=self.directions_body,
            origin_body=self.origin_body,
            max_range=p.max_range_m,
            range_sigma=p.range_sigma_m,
            last_ranges=last,
        )

    def _noisy(self, true_ranges: NDArray[np.float64], noise: NDArray[np.float64]) -> NDArray:
        """Ranges as the device reports them: noise, quantisation, its span."""
        p = self.params
        ranges = p.range_sigma_m * noise
        ranges += true_ranges  # nan stays nan
        # In place (one array a scan instead of five; the same operations).
        if p.range_resolution_m > 0:
            ranges /= p.range_resolution_m
            np.round(ranges, out=ranges)
            ranges *= p.range_resolution_m
        # Detection is decided by the true range; the reported value stays in the
        # device's span so a "return" never claims more than max_range.
        return np.clip(ranges, 0.0, p.max_range_m, out=ranges)

    def _cached_canopy_bounds(self, canopy: Any) -> CanopyBounds | None:
        top = canopy.crown_top
        if not isinstance(top, np.ndarray) or top.flags.writeable:
            return None
        if self._canopy_cache is not None and self._canopy_cache[0]() is top:
            return self._canopy_cache[1]
        b = canopy_bounds(canopy.solid_dsm, top, canopy.extinction)
        self._canopy_cache = (weakref.ref(top), b)
        return b

    def _cached_bounds(self, dsm: ArrayLike) -> SurfaceBounds | None:
        if not isinstance(dsm, np.ndarray) or dsm.flags.writeable:
            return None
        if self._bounds_cache is not None and self._bounds_cache[0]() is dsm:
            return self._bounds_cache[1]
        bounds = surface_bounds(dsm)
        self._bounds_cache = (weakref.ref(dsm), bounds)
        return bounds

    def read(self, *args: Any, **kwargs: Any) -> LaserScan:
        """The :class:`~swarmsearch.sensors.base.Sensor` reading: :meth:`scan`."""
        return self.scan(*args, **kwargs)

    def view_range_m(self, altitude_m: float) -> float:
        """Horizontal distance to the middle of the fan's flat-ground footprint, m.

        The stand-off from which the pitched-down fan sees a ground aimpoint in level
        flight at ``altitude_m``: halfway between the nearest and farthest ground hit.

        >>> round(LaserScanner().view_range_m(paper.MAPPING_ALTITUDE_M), 1)
        40.6
        """
        near, far, _ = self.ground_footprint(altitude_m)
        return float(0.5 * (near + far))

    def swath_m(self, altitude_m: float) -> float:
        """Across-track width of the fan's flat-ground footprint in level flight, m.

        >>> round(LaserScanner().swath_m(paper.MAPPING_ALTITUDE_M), 1)
        81.0
        """
        return float(self.ground_footprint(altitude_m)[2])

    def ground_ranges(self, altitude_m: float) -> NDArray[np.float64]:
        """Each beam's range to flat ground in level flight, m, shape (n_rays,).

        The aircraft as in :meth:`ground_footprint`; ``inf`` for a beam that does not
        point down. A beam returns from the ground where its range is at most
        ``max_range_m``.

        >>> r = LaserScanner().ground_ranges(paper.MAPPING_ALTITUDE_M)
        >>> round(float((r <= LaserScanner().params.max_range_m).mean()), 2)
        0.97
        """
        if not math.isfinite(altitude_m):
            raise ValueError(f"altitude_m must be finite, got {altitude_m}")
        height = altitude_m + self.origin_body[2]
        if height <= 0:
            raise ValueError(
                f"altitude_m {altitude_m} puts the scanner at or below the ground "
                f"(mount z offset {self.origin_body[2]} m)"
            )
        dz = self.directions_body[:, 2]
        down = dz < 0
        ranges = np.full(self.n_rays, np.inf)
        ranges[down] = height / -dz[down]
        return ranges

    def ground_footprint(self, altitude_m: float) -> tuple[float, float, float]:
        """Where the beams meet flat ground in level flight: the effective swath.

        The aircraft flies level (roll = pitch = 0) with its body origin
        ``altitude_m`` above flat ground, heading along +x. Beams that reach the
        ground within ``max_range_m`` form the footprint.

        Parameters
        ----------
        altitude_m : float
            Height of the body origin above the ground, metres; the scanner itself
            must be above the ground.

        Returns
        -------
        near_m, far_m : float
            Along-track distance from the aircraft to the nearest and farthest ground
            hit, metres (nan when no beam reaches the ground).
        width_m : float
            Across-track extent of the ground hits, metres (0 when none): the swath
            ``w`` of the sweep bound ``T >= A / (N w v)``.
        """
        ranges = self.ground_ranges(altitude_m)
        hit = ranges <= self.params.max_range_m
        if not hit.any():
            return math.nan, math.nan, 0.0
        points = self.origin_body[:2] + ranges[hit, None] * self.directions_body[hit, :2]
        return (
            float(points[:, 0].min()),
            float(points[:, 0].max()),
            float(points[:, 1].max() - points[:, 1].min()),
        )


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a
