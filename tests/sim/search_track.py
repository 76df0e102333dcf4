"""A simulation observer that keeps where the aircraft flew while in SEARCH."""

from __future__ import annotations

import numpy as np


class SearchTrack:
    """Every aircraft's true (x, y), metres, at each step it spent in SEARCH.

    ``points`` grows by one (2,) array per searching aircraft and step; :meth:`path`
    stacks them, shape (K, 2). Attach with ``sim.observers.append(track)``.
    """

    def __init__(self) -> None:
        self.points: list[np.ndarray] = []

    def start(self, sim) -> None:
        pass

    def finish(self, sim, result) -> None:
        pass

    def step(self, sim, planned) -> None:
        for s, a in zip(sim.states, sim.agents, strict=True):
            if a.mode.name == "SEARCH":
                self.points.append(np.array(s.position[:2]))

    def path(self) -> np.ndarray:
        return np.array(self.points).reshape(-1, 2)
