"""Observers: what watches a mission without taking part in it (recordings, exports).

An observer is handed the :class:`~swarmsearch.sim.simulation.Simulation` at the start,
after every dynamics step and at the end. It may read anything there (the truth, the
agents' maps and plans, the readings of the step, the radio's counters) and must change
nothing: a run with observers gives the same ``result.json`` as one without (a test
checks it for the Rerun recording). With no observer the loop pays one empty ``for``
per step.

The readings of the step are kept for observers only: ``Simulation.step_readings[i]``
is the list the sensors of aircraft ``i`` produced this step (laser scans, camera
frames, sightings), in the order the agent sensed them; it is empty when there is no
observer.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

# The simulation and its result are typed Any here: the loop imports this module, and
# the package keeps no import circle (not even one for type checkers).
Simulation = Any
RunResult = Any

__all__ = ["Observer"]


@runtime_checkable
class Observer(Protocol):
    """The three calls a mission makes to each observer, in this order."""

    def start(self, sim: Simulation) -> None:
        """Before the first step (t = 0): the world, the team and the initial states."""

    def step(self, sim: Simulation, planned: bool) -> None:
        """After each dynamics step; ``planned``: some agent planned in it (<= 1 Hz each)."""

    def finish(self, sim: Simulation, result: RunResult) -> None:
        """After the last step, with the result the run returns (called once)."""
