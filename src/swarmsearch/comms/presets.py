"""Named network presets and the one function that turns user settings into LinkParams.

The paper's aircraft carried "an 11 Mbps Ethernet data link and an Ethernet switch"
and "a FreeWave 900 MHz serial data link" (GTMax avionics list). Neither link's
latency, loss or range is given; the values below are assumptions, said as such:

``ideal``
    No limits at all: infinite rate, no latency, no loss, any range.
``ethernet-11mbps`` (the default)
    The 11 Mbit/s wireless Ethernet bridge (802.11b's nominal rate; its real UDP
    throughput is about half, but swarmsearch's traffic is a few kB/s, far below
    either). Latency 5 ms (medium access plus bridge and switch), loss 1 % per frame
    (what is left after the 802.11 MAC's retries on a good short link), range 1 km
    (802.11b outdoors with small omni antennas; the 200 m site never reaches it),
    queue 256 KiB (about 0.2 s of channel time).
``serial-900mhz``
    A FreeWave-class frequency-hopping 900 MHz serial radio at 115.2 kbit/s (its RF
    data rate; framing and hopping make the real payload rate somewhat lower, so
    this is optimistic). Latency 30 ms (one hop slot of tens of ms), loss 2 % per
    frame, range 5 km (such radios claim tens of km line of sight with good
    antennas; 5 km is a conservative air-to-air figure), queue 16 KiB (about 1.1 s of
    channel time).
``none``
    Delivers nothing: every aircraft is alone (loss rate 1).

All presets share one channel among all aircraft and have no send-rate limit; see
:mod:`swarmsearch.comms.network` for the model.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import NoReturn

from swarmsearch.comms.network import LinkParams
from swarmsearch.errors import InputError

__all__ = ["DEFAULT_PRESET", "NETWORK_KEYS", "PRESETS", "network_params"]

PRESETS: Mapping[str, LinkParams] = MappingProxyType(
    {
        "ideal": LinkParams(),
        "ethernet-11mbps": LinkParams(
            bandwidth_bps=11e6,
            latency_s=0.005,
            loss_rate=0.01,
            range_m=1000.0,
            queue_limit_bytes=256 * 1024,
        ),
        "serial-900mhz": LinkParams(
            bandwidth_bps=115_200.0,
            latency_s=0.030,
            loss_rate=0.02,
            range_m=5000.0,
            queue_limit_bytes=16 * 1024,
        ),
        "none": LinkParams(loss_rate=1.0),
    }
)
"""The named presets (read-only)."""

DEFAULT_PRESET = "ethernet-11mbps"
"""The preset of a run that names none."""

NETWORK_KEYS = ("preset", "loss", "latency", "bandwidth")
"""Keys of a scenario's optional ``[network]`` table (the CLI's flags have the same names)."""


def _refuse(key: str, detail: str) -> NoReturn:
    """The one-line :class:`InputError` of the ``[network]`` key (or flag) ``key``."""
    raise InputError("", f"network.{key}", detail)


def _number(key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        _refuse(key, f"expected a finite number, got {value!r}")
    return float(value)


def network_params(
    preset: str | Mapping[str, object] = DEFAULT_PRESET,
    *,
    loss: float | None = None,
    latency: float | None = None,
    bandwidth: float | None = None,
) -> LinkParams:
    """LinkParams of a named preset, with optional overrides.

    Parameters
    ----------
    preset : str or mapping
        A name in :data:`PRESETS`, or a scenario's ``[network]`` table: a mapping with
        any of the keys :data:`NETWORK_KEYS` (``preset`` defaults to
        :data:`DEFAULT_PRESET`).
    loss : float, optional
        Frame loss probability in [0, 1], replacing the preset's.
    latency : float, optional
        Latency, seconds (>= 0).
    bandwidth : float, optional
        Channel rate, bits per second (> 0).

    Keyword overrides win over the mapping's values (the command line over the
    scenario file).

    Raises
    ------
    InputError
        An unknown preset or key, a value out of range, or an override of ``none``
        (which delivers nothing whatever the link); its field is ``network.<key>``.

    Examples
    --------
    >>> network_params("serial-900mhz", loss=0.1).loss_rate
    0.1
    >>> network_params({"preset": "ideal", "latency": 0.2}).latency_s
    0.2
    >>> network_params({"presets": "ideal"})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    swarmsearch.errors.InputError: network.presets: unknown key; expected one of preset, loss, ...
    """
    if isinstance(preset, Mapping):
        table = dict(preset)
        for key in table:
            if key not in NETWORK_KEYS:
                _refuse(key, f"unknown key; expected one of {', '.join(NETWORK_KEYS)}")
        name = table.get("preset", DEFAULT_PRESET)
        loss = table.get("loss") if loss is None else loss
        latency = table.get("latency") if latency is None else latency
        bandwidth = table.get("bandwidth") if bandwidth is None else bandwidth
    else:
        name = preset
    if not isinstance(name, str) or name not in PRESETS:
        _refuse("preset", f"expected one of {', '.join(PRESETS)}, got {name!r}")
    base = PRESETS[name]
    changes: dict[str, float] = {}
    if loss is not None:
        p = _number("loss", loss)
        if not 0.0 <= p <= 1.0:
            _refuse("loss", f"expected a probability in [0, 1], got {loss!r}")
        changes["loss_rate"] = p
    if latency is not None:
        lat = _number("latency", latency)
        if lat < 0:
            _refuse("latency", f"expected seconds >= 0, got {latency!r}")
        changes["latency_s"] = lat
    if bandwidth is not None:
        bw = _number("bandwidth", bandwidth)
        if bw <= 0:
            _refuse("bandwidth", f"expected bits per second > 0, got {bandwidth!r}")
        changes["bandwidth_bps"] = bw
    if changes and name == "none":
        _refuse("preset", "'none' delivers nothing; loss, latency and bandwidth do not apply")
    return dataclasses.replace(base, **changes)
