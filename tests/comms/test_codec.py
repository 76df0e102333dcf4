"""The codec facade: every public name of the former codec module still imports from it.

The codec's behaviour is tested where it lives: ``test_terrain_cells.py``,
``test_encoding.py`` and ``test_decoder.py`` (the frame format of
:mod:`swarmsearch.comms.wire` in all three, and in its doctests); the generated dialect
is ``test_dialect.py``.
"""

from __future__ import annotations

import pytest

from swarmsearch.comms import codec, decoder, encoding, terrain_cells, wire

HOMES = {
    "AGE_STEP_S": terrain_cells,
    "BUILDINGS_PER_FRAME": wire,
    "COMPONENT_ID": wire,
    "DECODE_ERROR_REASONS": wire,
    "FRAME_OVERHEAD_BYTES": wire,
    "HEIGHT_STEP_M": terrain_cells,
    "MAX_FRAME_BYTES": wire,
    "MSG_ID": wire,
    "PROTOCOL_VERSION": wire,
    "SIGMA_MIN_M": terrain_cells,
    "TERRAIN_CELLS_PER_FRAME": terrain_cells,
    "DecodeError": wire,
    "Decoder": decoder,
    "FrameInfo": wire,
    "decode": decoder,
    "encode": encoding,
    "encode_terrain": encoding,
    "frame_info": wire,
    "grid_id": terrain_cells,
    "max_terrain_cells": terrain_cells,
    "sigma_codes": terrain_cells,
    "terrain_update_bytes": terrain_cells,
}


def test_every_name_of_the_facade_has_one_home():
    assert sorted(codec.__all__) == sorted(HOMES)


@pytest.mark.parametrize("name", sorted(HOMES))
def test_the_facade_re_exports_the_very_object(name):
    home = HOMES[name]
    assert name in home.__all__
    assert getattr(codec, name) is getattr(home, name)
