"""Data sharing between aircraft: messages, a MAVLink 2 codec, a simulated network.

* :mod:`~swarmsearch.comms.messages`: what the aircraft share (paper, "Data Sharing");
* the codec, messages to MAVLink 2 frames and back (all re-exported by
  :mod:`~swarmsearch.comms.codec`): :mod:`~swarmsearch.comms.wire` (the frame format,
  :class:`DecodeError`), :mod:`~swarmsearch.comms.terrain_cells` (the quantised terrain
  cells, :func:`grid_id`), :mod:`~swarmsearch.comms.encoding` (:func:`encode`) and
  :mod:`~swarmsearch.comms.decoder` (:class:`Decoder`);
* :mod:`~swarmsearch.comms.network` and :mod:`~swarmsearch.comms.presets`: the
  simulated radio channel (:class:`SimulatedNetwork`, :class:`LinkParams`,
  :func:`network_params`).

The radio knows frames and messages, not maps: the sender's changed-cell bookkeeping
is the agent's (:class:`swarmsearch.agent.terrain_outbox.TerrainOutbox`).

See ``docs/comms.md`` for the wire format, byte sizes and the network model.
"""

from swarmsearch.comms import messages as _messages
from swarmsearch.comms.decoder import Decoder, decode
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import *  # noqa: F403  (the records, as messages.__all__ lists them)
from swarmsearch.comms.network import LinkParams, NodeCounters, SimulatedNetwork
from swarmsearch.comms.presets import DEFAULT_PRESET, PRESETS, network_params
from swarmsearch.comms.terrain_cells import grid_id, max_terrain_cells, terrain_update_bytes
from swarmsearch.comms.wire import DecodeError

__all__ = [
    *_messages.__all__,
    "DEFAULT_PRESET",
    "PRESETS",
    "DecodeError",
    "Decoder",
    "LinkParams",
    "NodeCounters",
    "SimulatedNetwork",
    "decode",
    "encode",
    "grid_id",
    "max_terrain_cells",
    "network_params",
    "terrain_update_bytes",
]
