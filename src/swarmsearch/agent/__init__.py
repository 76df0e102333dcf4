"""The own-ship brain: finite-state machine, maps, planners, comms endpoint."""

from swarmsearch.agent.agent import Agent, map_grids
from swarmsearch.agent.config import AgentConfig
from swarmsearch.agent.modes import Mode, Transition

__all__ = ["Agent", "AgentConfig", "Mode", "Transition", "map_grids"]
