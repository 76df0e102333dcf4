"""The swarmsearch MAVLink 2 dialect: the XML definition and its generated Python module.

``swarmsearch.xml`` (beside this file) defines the messages; ``swarmsearch_mavlink.py``
is generated from it by pymavlink's mavgen and committed, so that running needs only
pymavlink's runtime dependencies, not the generator. Do not edit the generated file;
change the XML and regenerate it, from this directory, with exactly::

    python -m pymavlink.tools.mavgen --lang=Python3 --wire-protocol=2.0 \\
        -o swarmsearch_mavlink.py swarmsearch.xml

(pymavlink 2.4.50; the output is byte-for-byte reproducible). The generated module
imports nothing from swarmsearch or numpy, only the standard library and, if present,
``fastcrc`` for a faster CRC.
"""

from __future__ import annotations

from swarmsearch.comms.dialect import swarmsearch_mavlink as mavlink

# The generated module reads the environment variable MAV_IGNORE_CRC at import and
# then accepts frames with any checksum. A receiver that drops corrupted frames must
# not be switched off by the environment, so the switch is forced off here.
mavlink.MAVLINK_IGNORE_CRC = 0

__all__ = ["mavlink"]
