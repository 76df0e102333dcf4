<?xml version="1.0"?>
<!--
  swarmsearch MAVLink 2 dialect: what the aircraft of Johnson et al. (2013, "Data
  Sharing") share, and no more. Message ids 43000-43099: not allocated in the
  all.xml of pymavlink 2.4.50 (icarous.xml holds 42000-42999, cubepilot 50000-50099).
  Every frame comes from component 25 (MAV_COMP_ID_USER1, "a component on a
  privately managed MAVLink network"); the system id is the aircraft id + 1.
  Every message starts with the same three fields: protocol_version (bump it when a
  message's meaning changes; receivers drop other versions), msg_seq (the sender's
  message sequence number, one counter for all message types, wrapping at 65536)
  and time_ms (the sender's mission time).
  After any change, regenerate swarmsearch_mavlink.py with the command written in
  __init__.py beside this file (and in docs/comms.md).
-->
<mavlink>
  <version>1</version>
  <dialect>0</dialect>
  <enums>
    <enum name="SWARMSEARCH_MODE">
      <description>Flight mode of one aircraft (the paper's Fig. 1 state machine).</description>
      <entry value="0" name="SWARMSEARCH_MODE_MAP"><description>Scan the search area and build the terrain model.</description></entry>
      <entry value="1" name="SWARMSEARCH_MODE_FIND_BLDGS"><description>Analyse the terrain model for likely hiding places.</description></entry>
      <entry value="2" name="SWARMSEARCH_MODE_SELECT_NEXT"><description>Choose the next hiding place to search.</description></entry>
      <entry value="3" name="SWARMSEARCH_MODE_SEARCH"><description>Fly around the chosen hiding place.</description></entry>
      <entry value="4" name="SWARMSEARCH_MODE_CORRAL"><description>The fugitive is found: hold over him.</description></entry>
      <entry value="5" name="SWARMSEARCH_MODE_LOITER"><description>Nothing is left to do: orbit.</description></entry>
    </enum>
  </enums>
  <messages>
    <message id="43000" name="SWARMSEARCH_STATE">
      <description>Own-ship position and velocity, for collision avoidance and search sequencing.</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number.</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="float" name="x" units="m">Position, local ENU east.</field>
      <field type="float" name="y" units="m">Position, local ENU north.</field>
      <field type="float" name="z" units="m">Position, local ENU up.</field>
      <field type="float" name="vx" units="m/s">Velocity, east.</field>
      <field type="float" name="vy" units="m/s">Velocity, north.</field>
      <field type="float" name="vz" units="m/s">Velocity, up.</field>
      <field type="float" name="heading" units="rad">Heading, counterclockwise from east.</field>
    </message>
    <message id="43001" name="SWARMSEARCH_MODE">
      <description>Current flight mode; sent on every change (and may be repeated).</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number.</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="uint8_t" name="mode" enum="SWARMSEARCH_MODE">Current mode.</field>
    </message>
    <message id="43002" name="SWARMSEARCH_TERRAIN">
      <description>One fragment of a terrain update: changed cells of the 2.5D height map. Each fragment can be merged on its own. The cells are packed records, 9 bytes each, little-endian: flat cell index (uint32, row * cols + col), height code (uint16: height = height_ref + 0.02 m * code), age code (uint16: time of observation = time_ms / 1000 - 0.1 s * code), sigma code (uint8: standard deviation = 0.01 m * 10^(code / 64); 255 = unknown). Records fill the array from the front, so MAVLink 2 payload truncation drops the unused tail.</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number (the same in every fragment).</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="uint8_t" name="part">Index of this fragment, 0 .. parts - 1.</field>
      <field type="uint8_t" name="parts">Number of fragments of the message, 1 .. 255.</field>
      <field type="uint8_t" name="count">Number of cell records in this fragment, 0 .. 26.</field>
      <field type="uint16_t" name="grid_id">Checksum of the map grid the cell indices refer to (0: unspecified).</field>
      <field type="int16_t" name="height_ref" units="m">Reference height of this fragment.</field>
      <field type="uint8_t[234]" name="cells">count packed 9-byte cell records.</field>
    </message>
    <message id="43003" name="SWARMSEARCH_BUILDINGS">
      <description>One fragment of the list of detected buildings (rectangles fitted to the height map), sent by the aircraft that ran detection. Fragment k holds buildings 9k .. 9k + count - 1.</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number (the same in every fragment).</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="uint8_t" name="part">Index of this fragment, 0 .. parts - 1.</field>
      <field type="uint8_t" name="parts">Number of fragments of the message, 1 .. 255.</field>
      <field type="uint8_t" name="count">Number of buildings in this fragment, 0 .. 9.</field>
      <field type="uint16_t" name="total">Number of buildings in the whole list.</field>
      <field type="uint16_t[9]" name="building_id">Building id.</field>
      <field type="float[9]" name="x" units="m">Centre, local ENU east.</field>
      <field type="float[9]" name="y" units="m">Centre, local ENU north.</field>
      <field type="float[9]" name="length" units="m">Side along the heading.</field>
      <field type="float[9]" name="width" units="m">Side across the heading.</field>
      <field type="float[9]" name="heading" units="rad">Direction of the length side, counterclockwise from east.</field>
      <field type="float[9]" name="height" units="m">Roof height.</field>
    </message>
    <message id="43004" name="SWARMSEARCH_CLAIM">
      <description>The building the sender will search next (65535: it withdraws its claim).</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number.</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="uint16_t" name="building_id">Claimed building id, or 65535 for none.</field>
    </message>
    <message id="43005" name="SWARMSEARCH_RESULT">
      <description>A building has been searched; whether the fugitive was found there, and where.</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number.</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="uint16_t" name="building_id">Searched building id.</field>
      <field type="uint8_t" name="found">1 if the fugitive was found, else 0.</field>
      <field type="float" name="x" units="m">Fugitive position, east (NaN if not found).</field>
      <field type="float" name="y" units="m">Fugitive position, north (NaN if not found).</field>
      <field type="float" name="z" units="m">Fugitive position, up (NaN if not found).</field>
    </message>
    <message id="43006" name="SWARMSEARCH_AIMPOINT">
      <description>The aimpoint the sender is mapping towards, so that the others choose elsewhere.</description>
      <field type="uint8_t" name="protocol_version">swarmsearch protocol version (1).</field>
      <field type="uint16_t" name="msg_seq">Sender's message sequence number.</field>
      <field type="uint32_t" name="time_ms" units="ms">Sender's mission time.</field>
      <field type="float" name="x" units="m">Aimpoint, local ENU east.</field>
      <field type="float" name="y" units="m">Aimpoint, local ENU north.</field>
    </message>
  </messages>
</mavlink>
