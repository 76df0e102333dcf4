"""The mission as a multi-agent reinforcement-learning environment (the ``rl`` extra).

:class:`~swarmsearch.rl.env.SwarmSearchEnv` is a PettingZoo ``ParallelEnv`` on the real
simulation: one agent per aircraft, each seeing only what its aircraft knows and
choosing its mapping aimpoints (docs/rl.md). Like :mod:`swarmsearch.experiments` it is a
harness around :mod:`swarmsearch.sim`; it needs ``pettingzoo`` and ``gymnasium``
(``pip install 'swarmsearch[rl]'``), imported only here.
"""

from swarmsearch.rl.external import ExternalStrategy

__all__ = ["ExternalStrategy"]
