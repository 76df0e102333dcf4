"""The simulation's fixed-step settings: :class:`SimConfig`."""

from __future__ import annotations

from dataclasses import dataclass

from swarmsearch.errors import ParameterError
from swarmsearch.sim.runspec import FUGITIVE_EMERGES, UNTIL
from swarmsearch.validate import one_of, positive

__all__ = ["SimConfig", "steps_per"]


@dataclass(frozen=True)
class SimConfig:
    """Fixed-step simulation settings.

    Attributes
    ----------
    dt_s : float
        Dynamics step, seconds (25 Hz by default: well inside the vehicle's 0.5-1 s
        time constants, and a whole divisor of the 12.5 Hz scan period).
    max_time_s : float
        Simulated time limit, seconds.
    record_rate_hz : float
        Trajectory sampling rate for ``trajectory.csv``, Hz.
    fugitive_emerges : {"search", "any"}
        When the fugitive gives himself up. ``"search"`` (default): to an aircraft in
        SEARCH mode within his surrender radius, i.e. one circling a hiding place; he
        stays hidden while aircraft map overhead, so every run maps and detects first,
        as the paper's runs did. ``"any"``: to any aircraft within the radius, whatever
        it is doing (a mapping pass can flush him out and end the mission early).
    until : {"mission", "mapped"}
        ``"mission"`` (default): run to CORRAL, LOITER or the time limit.
        ``"mapped"``: stop once every aircraft has left FIND_BLDGS (mapped and made its
        building list), for a study of mapping that needs no search.
    """

    dt_s: float = 0.04
    max_time_s: float = 1800.0
    record_rate_hz: float = 5.0
    fugitive_emerges: str = "search"
    until: str = "mission"

    def __post_init__(self) -> None:
        positive(self, "dt_s", "max_time_s", "record_rate_hz")
        one_of(self, "fugitive_emerges", FUGITIVE_EMERGES)
        one_of(self, "until", UNTIL)


def steps_per(period_s: float, dt_s: float, what: str) -> int:
    """Dynamics steps in one sensor period; the period must be a whole number of them.

    >>> steps_per(0.08, 0.04, "laser scan")
    2
    """
    n = round(period_s / dt_s)
    if n < 1 or abs(n * dt_s - period_s) > 1e-9 * max(1.0, period_s):
        raise ParameterError(
            f"{what} period {period_s:g} s is not a whole number of dynamics steps of {dt_s:g} s"
        )
    return n
