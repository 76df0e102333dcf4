"""How an agent puts its sensor readings into its own maps (a part of :class:`~swarmsearch.
agent.agent.Agent`, moved out of it as a mixin).

Laser scans go into the height map and the evidence grid (with the navigation-aware
correction when ``config.mapping.nav_aware``), camera frames through the camera mapper;
every changed cell is stamped with the time the own sensors saw it, marked for
sending, and the climb rule's clearance is recomputed.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.registration import register_scan
from swarmsearch.mapping.scan_points import (
    insert_scan,
    insert_scan_points,
    scan_to_world,
    shift_scan,
    surface_points,
)
from swarmsearch.planning.avoidance import required_altitude
from swarmsearch.sensors.readings import CameraFrame, LaserScan
from swarmsearch.vehicles.state import State

__all__ = ["ScanInsertion"]


class ScanInsertion:
    """The sensing half of :class:`~swarmsearch.agent.agent.Agent` (it holds the state:
    ``config``, the maps, ``own_time``, ``counters``, ``link``, ``mission`` and the
    navigation-aware correction's filter)."""

    def _insert_frame(self, frame: CameraFrame, estimate: State) -> None:
        if self.camera_mapper is None:
            raise TypeError(f"aircraft {self.id} has no camera but received a CameraFrame")
        changed = self.camera_mapper.insert_frame(frame, estimate)
        self.counters.frames_inserted += 1
        self._map_changed(changed, frame.t, estimate)

    @property
    def _laser_evidence_grid(self) -> EvidenceGrid | None:
        """The evidence grid laser beams go into: None with ``evidence_beam_stride`` 0."""
        return self.evidence_grid if self.config.evidence_beam_stride else None

    def _insert_scan(self, scan: LaserScan, estimate: State) -> None:
        if self.config.mapping.nav_aware:
            self._insert_scan_nav_aware(scan, estimate)
            return
        changed = insert_scan(
            self.height_map,
            self._laser_evidence_grid,
            scan,
            estimate,
            evidence_stride=max(1, self.config.evidence_beam_stride),
        )
        self.echo_counts.insert_scan(scan, estimate)  # nothing without last echoes
        self.counters.scans_inserted += 1
        self._map_changed(changed, scan.t, estimate)

    def _insert_scan_nav_aware(self, scan: LaserScan, estimate: State) -> None:
        """Place the scan with the corrected estimate, register it, insert it.

        The mapping correction ``c`` (:mod:`swarmsearch.mapping.registration`) follows
        the slow part of the navigation error with a Kalman filter per axis: between
        scans its variance grows by the Gauss-Markov drift, a registration is a
        measurement of it whose noise is the registration's own plus this fix's white
        jitter. Vertically the scan is placed where its registration puts it (the
        jitter too is measured well); horizontally with the filtered correction.
        """
        p = self.config.mapping
        acc = self.config.nav_accuracy
        if math.isnan(self._last_registered_t):
            # The first scan defines the map's frame.
            self._last_registered_t = scan.t
            self._kf_t = scan.t
            self._kf_p = np.zeros(3)
        dt = scan.t - self._kf_t
        self._kf_t = scan.t
        g = -math.expm1(-2.0 * max(dt, 0.0) / acc.correlation_time_s)
        qh, qv = acc.horizontal_sigma_m**2 * g, acc.vertical_sigma_m**2 * g
        # At most the variance of a difference of two errors: the drift saturates.
        sigma = np.array([acc.horizontal_sigma_m, acc.horizontal_sigma_m, acc.vertical_sigma_m])
        self._kf_p = np.minimum(self._kf_p + np.array([qh, qh, qv]), 2.0 * sigma**2)
        wh, wv = acc.horizontal_white_sigma_m, acc.vertical_white_sigma_m
        sh = math.sqrt(self._kf_p[0] + wh * wh)
        sv = math.sqrt(self._kf_p[2] + wv * wv)
        placed = replace(estimate, position=estimate.position + self.map_correction)
        sp = scan_to_world(scan, placed, model=self._laser_model)
        applied = np.zeros(3)
        rel_v = sv
        registered = False
        if p.register and not acc.exact:
            reg = register_scan(
                sp.points, sp.point_variance, self._reference, drift_sigma=(sh, sv), params=p
            )
            if reg.ok:
                d = reg.offset
                r_h = p.horizontal_measurement_sigma_m**2 + wh * wh
                r_v = reg.sigma_z**2 + wv * wv
                gain = self._kf_p / (self._kf_p + np.array([r_h, r_h, r_v]))
                oh, ov = acc.offset_sigma()
                lim = p.max_correction_sigmas * np.array([oh, oh, ov])
                old = self.map_correction
                new = np.clip(old + gain * d, -lim, lim)
                self._kf_p = (1.0 - gain) * self._kf_p
                applied = new - old
                applied[2] = float(np.clip(old[2] + d[2], -lim[2], lim[2]) - old[2])
                self.map_correction = new
                self.mission.map_frame_z = float(new[2])
                self._last_registered_t = scan.t
                rel_v = reg.sigma_z
                registered = True
                self.registration_log.append((scan.t, *(float(x) for x in new), reg.n_points))
        sp = shift_scan(sp, applied)
        changed = insert_scan_points(
            self.height_map,
            self._laser_evidence_grid,
            sp,
            scan.range_sigma,
            extra_variance=rel_v * rel_v,
            evidence_stride=max(1, self.config.evidence_beam_stride),
        )
        # Without all_into_reference an unregistered scan only extends the reference
        # over new ground (it would drag the cells already there into its own,
        # drifted, frame).
        keep_all = registered or acc.exact or p.all_into_reference
        self._reference.insert(
            surface_points(sp, scan.range_sigma),
            below=math.inf if keep_all else p.min_cell_count,
        )
        self.counters.scans_inserted += 1
        self._map_changed(changed, scan.t, estimate)

    def _local_ground(self, estimate: State) -> None:
        """``mapping.terrain_relative``: the ground round the aircraft from the own map
        (the low tenth of the observed heights within the window, so roofs do not
        count), in the estimate's frame, bounded like the mapping correction."""
        p, acc = self.config.mapping, self.config.nav_accuracy
        grid, hm = self.map_grid, self.height_map
        r, c = grid.world_to_cell(np.asarray(estimate.position[:2], dtype=float))
        w = max(1, int(p.terrain_window_m / grid.resolution))
        win = (slice(max(int(r) - w, 0), int(r) + w + 1), slice(max(int(c) - w, 0), int(c) + w + 1))
        seen = hm.observed[win]
        if np.count_nonzero(seen) < p.min_points:
            return
        ground = float(np.percentile(hm.height[win][seen], 10.0)) - self.mission.map_frame_z
        lim = p.max_correction_sigmas * acc.offset_sigma()[1]
        ref = self.config.ground_reference_m
        self._ground_z = float(np.clip(ground, ref - lim, ref + lim))

    def _map_changed(self, changed: NDArray[np.int64], t: float, estimate: State) -> None:
        p = self.config.mapping
        if p.nav_aware and p.terrain_relative and not self.config.nav_accuracy.exact:
            self._local_ground(estimate)
        if changed.size:
            self.own_time.ravel()[changed] = t
            if self.config.team_size > 1:  # alone, nothing is ever sent
                self.link.terrain.mark(changed)
        # The climb rule looks at the own map; recomputed at the sensor rate.
        # (in the map's frame, converted to the estimate's: they differ by the
        # mapping correction when navigation-aware)
        self._clearance_z = (
            required_altitude(
                self.map_grid,
                self.height_map.height,
                estimate.position[:2],
                estimate.velocity[:2],
                params=self.config.avoidance,
            )
            - self.mission.map_frame_z
        )
