"""AgentLink with signing: outgoing frames signed, incoming verified before the decoder."""

from __future__ import annotations

import numpy as np

from swarmsearch.agent import Agent, AgentConfig
from swarmsearch.agent.link import AgentLink, LinkSchedule
from swarmsearch.comms import signing as sg
from swarmsearch.comms.encoding import encode
from swarmsearch.comms.messages import (
    BuildingList,
    BuildingRecord,
    ModeReport,
    SearchResult,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.comms.signing import LinkSigning, Signer, SigningKey
from swarmsearch.comms.wire import MSG_ID, frame_info
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.vehicles.state import State

KEY = SigningKey(bytes(range(32)))
FORGER = SigningKey(bytes(range(100, 132)))


def _link(i: int, signing: LinkSigning | None) -> AgentLink:
    hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    return AgentLink(i, hm, LinkSchedule(), signing=signing)


def _send(link: AgentLink, t: float) -> list[bytes]:
    return link.frames(
        t, position=(1.0, 2.0, 22.9), velocity=(0.0, 0.0, 0.0), heading=0.0, mode="MAP",
        aimpoint=(5.0, 5.0), claim=None,
    )  # fmt: skip


def test_signed_links_talk_and_count_nothing_refused():
    a, b = _link(0, LinkSigning.for_team(KEY)), _link(1, LinkSigning.for_team(KEY))
    frames = _send(a, 0.0) + _send(a, 0.2)
    assert frames and all(f[2] == sg.SIGNED_FLAG for f in frames)
    assert a.counters.bytes_offered == sum(len(f) for f in frames)  # signatures included
    got = b.decode(frames)
    assert {type(m) for m in got} >= {StateReport, ModeReport}
    c = b.counters
    assert (c.refused_unsigned, c.refused_bad_signature, c.refused_replay) == (0, 0, 0)
    assert b.decoder.errors == {}


def test_unsigned_forged_and_replayed_frames_never_reach_the_decoder():
    a, b = _link(0, LinkSigning.for_team(KEY)), _link(1, LinkSigning.for_team(KEY))
    first = _send(a, 0.0)
    b.decode(first)
    seen = b.decoder.frames
    unsigned = _send(_link(0, None), 1.0)
    forged = Signer(FORGER).sign_frames(encode(ModeReport(0, 50, 1.0, "SEARCH")), 1.0)
    assert b.decode(unsigned) == [] and b.decode(forged) == [] and b.decode(first) == []
    c = b.counters
    assert c.refused_unsigned == len(unsigned)
    assert c.refused_bad_signature == len(forged)
    assert c.refused_replay == len(first)
    assert b.decoder.frames == seen and b.decoder.errors == {}  # the decoder saw none
    assert b.decode(_send(a, 1.0))  # the genuine sender is still heard


def test_an_unsigned_link_still_decodes_unsigned_and_signed_frames():
    b = _link(1, None)
    assert b.decode(_send(_link(0, None), 0.0))
    assert b.decode(_send(_link(2, LinkSigning.for_team(KEY)), 0.0))
    assert b.decoder.errors == {} and b.counters.refused_unsigned == 0


def test_refused_signed_terrain_frames_put_their_cells_back():
    a = _link(0, LinkSigning.for_team(KEY))
    hm = a.terrain._map
    pts = np.column_stack([np.linspace(1, 29, 60), np.linspace(1, 29, 60), np.full(60, 5.0)])
    a.terrain.mark(hm.insert_points(pts, np.full(60, 0.01), t=0.1))
    waiting = len(a.terrain)
    frames = _send(a, 0.5)
    terrain = [f for f in frames if frame_info(f).msg_id == MSG_ID[TerrainUpdate]]
    assert terrain and len(a.terrain) == 0 and all(f[2] == sg.SIGNED_FLAG for f in terrain)
    a.refused(terrain)  # what the network's queue hands back: the signed frames
    assert len(a.terrain) == waiting


# ---------------------------------------------------------------------------------------
# A forged building list or search result changes nothing the agent does
# ---------------------------------------------------------------------------------------
def _agent() -> Agent:
    cfg = AgentConfig(
        aircraft_id=0, team_size=2, area_min=(0.0, 0.0), area_max=(60.0, 60.0), speed_mps=5.0
    )
    return Agent(cfg, signing=LinkSigning.for_team(KEY))


def _lies(signer: Signer, t: float) -> list[bytes]:
    buildings = tuple(
        BuildingRecord(i, (10.0 + 15 * i, 30.0), 8.0, 6.0, 0.0, 7.0) for i in range(3)
    )
    messages = [
        StateReport(1, 1, t, (2.0, 2.0, 22.86), (0.0, 0.0, 0.0), 0.0),  # right beside us
        ModeReport(1, 2, t, "SEARCH"),
        BuildingList(1, 3, t, buildings),
        SearchResult(1, 4, t, 0, True, (10.0, 30.0, 1.0)),  # "found him"
    ]
    return signer.sign_frames([f for m in messages for f in encode(m)], t)


def _fly(agent: Agent, inject) -> list:
    out = []
    for k in range(40):
        t = 0.04 * k
        agent.sense(t, State(position=[1.0, 1.0, 22.86]))
        agent.receive(t, inject(t) if k % 10 == 5 else [])
        agent.plan(t)
        c = agent.command(t)
        out.append((agent.mode, tuple(np.round(c.velocity_xy, 9)), c.altitude))
        agent.outbox(t)
    return out


def test_forged_frames_change_nothing_the_agent_does():
    clean = _fly(_agent(), lambda t: [])
    forger = Signer(FORGER)
    attacked = _agent()
    assert _fly(attacked, lambda t: _lies(forger, t)) == clean
    assert attacked.counters.refused_bad_signature > 0
    assert attacked.counters.messages_received == 0
    assert attacked.mission.sighting is None and not attacked.mission.searched
    # the control: the same lies under the team key are believed
    genuine = Signer(KEY)
    fooled = _agent()
    assert _fly(fooled, lambda t: _lies(genuine, t)) != clean
    assert fooled.mission.sighting is not None


def test_arrays_for_position_and_velocity_give_the_same_frames():
    # The agent may hand its estimate's arrays as they are: they are read only when a
    # state report is due, into the same floats as a tuple of them.
    pos, vel = np.array([1.0, 2.0, 22.9]) / 3.0, np.array([0.1, -0.2, 0.3]) * 7.0
    a, b = _link(0, None), _link(0, None)
    for k in range(12):
        t = 0.1 * k
        kw = dict(heading=0.3, mode="MAP", aimpoint=(5.0, 5.0), claim=None)
        got = a.frames(t, position=pos * k, velocity=vel, **kw)
        want = b.frames(
            t, position=tuple(float(x) for x in pos * k), velocity=tuple(map(float, vel)), **kw
        )
        assert got == want
