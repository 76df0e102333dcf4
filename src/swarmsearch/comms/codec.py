"""Binary codec: messages to MAVLink 2 frames and back, with quantised terrain.

The codec lives in four modules; this one re-exports their public names, so
``from swarmsearch.comms.codec import encode, Decoder`` keeps working:

* :mod:`~swarmsearch.comms.wire`: the frame format (header, message ids, sizes),
  the reasons a frame is refused (:class:`DecodeError`) and :func:`frame_info`;
* :mod:`~swarmsearch.comms.terrain_cells`: the quantised 9-byte terrain cell record
  (its round-trip errors), the byte budget of a terrain update and :func:`grid_id`;
* :mod:`~swarmsearch.comms.encoding`: :func:`encode` and :func:`encode_terrain`;
* :mod:`~swarmsearch.comms.decoder`: the stream parser :class:`Decoder` and the
  strict :func:`decode`.

See ``docs/comms.md`` for the wire format, byte sizes and the network model.
"""

from __future__ import annotations

# Re-exported from the codec's modules (issue #10 split the former 900-line codec);
# new code imports from the module that holds the name.
from swarmsearch.comms.decoder import Decoder, decode
from swarmsearch.comms.encoding import encode, encode_terrain
from swarmsearch.comms.terrain_cells import (
    AGE_STEP_S,
    HEIGHT_STEP_M,
    SIGMA_MIN_M,
    TERRAIN_CELLS_PER_FRAME,
    grid_id,
    max_terrain_cells,
    sigma_codes,
    terrain_update_bytes,
)
from swarmsearch.comms.wire import (
    BUILDINGS_PER_FRAME,
    COMPONENT_ID,
    DECODE_ERROR_REASONS,
    FRAME_OVERHEAD_BYTES,
    MAX_FRAME_BYTES,
    MSG_ID,
    PROTOCOL_VERSION,
    DecodeError,
    FrameInfo,
    frame_info,
)

__all__ = [
    "AGE_STEP_S",
    "BUILDINGS_PER_FRAME",
    "COMPONENT_ID",
    "DECODE_ERROR_REASONS",
    "FRAME_OVERHEAD_BYTES",
    "HEIGHT_STEP_M",
    "MAX_FRAME_BYTES",
    "MSG_ID",
    "PROTOCOL_VERSION",
    "SIGMA_MIN_M",
    "TERRAIN_CELLS_PER_FRAME",
    "DecodeError",
    "Decoder",
    "FrameInfo",
    "decode",
    "encode",
    "encode_terrain",
    "frame_info",
    "grid_id",
    "max_terrain_cells",
    "sigma_codes",
    "terrain_update_bytes",
]
