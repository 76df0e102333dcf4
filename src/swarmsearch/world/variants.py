"""A scenario varied for one run: its team size, its sensors, where the fugitive hides.

The records of :mod:`swarmsearch.world.scenario` are frozen; these functions return a
changed copy (``dataclasses.replace``, so every value is validated again), as a run's
specification asks (:func:`swarmsearch.sim.build.build_simulation`):
:func:`with_aircraft_count` (a line abreast beside the last listed aircraft),
:func:`with_sensors` (one kind per aircraft, the last repeated) and
:func:`with_fugitive` (a building index, ``"seed"`` or ``"none"``).
:func:`draw_fugitive_building` picks the fugitive's building for one run from its seed.
Like the scenario itself this is ground truth: only the simulator reads it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.world.scenario import SENSOR_KINDS, AircraftStart, Scenario

__all__ = [
    "FUGITIVE_CHOICES",
    "draw_fugitive_building",
    "with_aircraft_count",
    "with_fugitive",
    "with_sensors",
]


def with_aircraft_count(scenario: Scenario, n: int) -> Scenario:
    """The same scenario flown by ``n`` aircraft.

    Fewer than listed keeps the first ``n``. More adds aircraft beside the last listed
    one, on its LEFT (its heading turned 90 degrees counterclockwise), spaced by the
    paper's commanded separation (75 ft = 22.86 m, Table 1), at the same altitude,
    heading and sensor: a line abreast, like the paper's two-ship start.

    Parameters
    ----------
    scenario : Scenario
    n : int
        Number of aircraft, >= 1.

    Returns
    -------
    Scenario
        A new scenario; the input is unchanged.

    Raises
    ------
    ParameterError
        If ``n`` is not an integer >= 1.

    >>> s = Scenario(name="s", area_min=np.zeros(2), area_max=np.full(2, 50.0))
    >>> two = with_aircraft_count(s, 2)
    >>> np.round(two.aircraft[1].position - two.aircraft[0].position, 2).tolist()
    [16.16, -16.16, 0.0]
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ParameterError(f"aircraft count: expected an integer >= 1, got {n!r}")
    n = int(n)
    listed = scenario.aircraft
    if n <= len(listed):
        return replace(scenario, aircraft=listed[:n])
    last = listed[-1]
    left = np.array([-math.sin(last.heading_rad), math.cos(last.heading_rad), 0.0])
    extra = tuple(
        AircraftStart(last.position + k * paper.SEPARATION_M * left, last.heading_rad, last.sensor)
        for k in range(1, n - len(listed) + 1)
    )
    return replace(scenario, aircraft=listed + extra)


def with_sensors(scenario: Scenario, kinds: Sequence[str]) -> Scenario:
    """The scenario with each aircraft's sensor set, one entry per aircraft, the last repeated.

    >>> s = Scenario(name="s", area_min=np.zeros(2), area_max=np.full(2, 50.0))
    >>> [a.sensor for a in with_sensors(s, ["camera"]).aircraft]
    ['camera']
    """
    kinds = [str(k).strip() for k in kinds]
    if not kinds:
        raise ParameterError("sensors: expected at least one of " + ", ".join(SENSOR_KINDS))
    for k in kinds:
        if k not in SENSOR_KINDS:
            raise ParameterError(f"sensors: expected {', '.join(SENSOR_KINDS)}, got {k!r}")
    aircraft = tuple(
        replace(a, sensor=kinds[min(i, len(kinds) - 1)]) for i, a in enumerate(scenario.aircraft)
    )
    return replace(scenario, aircraft=aircraft)


FUGITIVE_CHOICES = ("seed", "none")
"""The fugitive settings that are not a building index: ``"seed"``, drawn from the run's
seed (a scenario without ``[fugitive] building``), and ``"none"``, nobody hides."""


def with_fugitive(scenario: Scenario, building: int | str) -> Scenario:
    """The scenario with the fugitive hidden in ``building``, its surrender radius kept.

    ``building`` is an index into ``scenario.buildings``, ``"none"`` (nobody hides: the
    mission ends in LOITER with every place searched) or ``"seed"`` (drawn from the
    run's seed, :func:`draw_fugitive_building`).

    Raises
    ------
    ParameterError
        One line naming the value: not an index >= 0 or one of :data:`FUGITIVE_CHOICES`,
        or an index past the scenario's buildings.

    >>> from swarmsearch.world.scenario import Building
    >>> s = Scenario(name="s", area_min=np.zeros(2), area_max=np.full(2, 50.0),
    ...              buildings=(Building.rectangle([10, 10], [5, 5], 0.0, height_m=4),))
    >>> with_fugitive(s, 0).fugitive.building, with_fugitive(s, "seed").fugitive.building
    (0, None)
    >>> with_fugitive(s, 1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    swarmsearch.errors.ParameterError: fugitive: expected a building index from 0 to 0 (...), got 1
    """
    index = isinstance(building, int | np.integer) and not isinstance(building, bool)
    if isinstance(building, str) and building in FUGITIVE_CHOICES:
        b: int | str | None = None if building == "seed" else "none"
    elif index and building >= 0:
        b = int(building)
        n = len(scenario.buildings)
        if b >= n and n == 0:
            raise ParameterError(
                f'fugitive: expected "seed" or "none" (the scenario has no buildings), got {b}'
            )
        if b >= n:
            has = f"{n} building{'' if n == 1 else 's'}"
            raise ParameterError(
                f"fugitive: expected a building index from 0 to {n - 1} (the scenario has "
                f"{has}), got {b}"
            )
    else:
        raise ParameterError(
            f'fugitive: expected a building index >= 0, "seed" or "none", got {building!r}'
        )
    return replace(scenario, fugitive=replace(scenario.fugitive, building=b))


def draw_fugitive_building(scenario: Scenario, rng: np.random.Generator) -> int | None:
    """The index of the building the fugitive hides in for one run, or None if nobody hides.

    A fixed index in the scenario is returned as is (``rng`` untouched); an unset one
    is drawn uniformly from the buildings with ``rng``; ``"none"`` or a scenario
    without buildings gives None.

    >>> from swarmsearch.world.scenario import Building, FugitiveSpec
    >>> s = Scenario(name="s", area_min=np.zeros(2), area_max=np.full(2, 50.0),
    ...              buildings=(Building.rectangle([10, 10], [5, 5], 0.0, height_m=4),),
    ...              fugitive=FugitiveSpec(building=0))
    >>> draw_fugitive_building(s, np.random.default_rng(0))
    0
    """
    b = scenario.fugitive.building
    if b == "none" or not scenario.buildings:
        return None
    if b is None:
        return int(rng.integers(len(scenario.buildings)))
    return int(b)
