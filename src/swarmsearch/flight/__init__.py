"""Flying apart: the world and each aircraft's brain as separate OS processes.

The layout (DESIGN.md, "Running apart"): one *world* process plays what a SITL
simulator plays (dynamics, sensors, the fugitive, the truth and the scoring) and one
*agent* process per aircraft runs the same :class:`~swarmsearch.agent.Agent` as the
in-process loop. Between them:

- the vehicle link, MAVLink common over UDP (:mod:`swarmsearch.flight.autopilot`,
  :mod:`swarmsearch.flight.vehicle_link`): the world plays each aircraft's autopilot;
- the radio between aircraft, our MAVLink 2 dialect on Zenoh topics
  ``swarmsearch/<team>/radio/<id>``;
- sensor readings on ``swarmsearch/<team>/sensor/<id>/...``.
"""
