"""The greedy-with-exceptions rule, one test per exception (paper, Search Sequencing)."""

from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.planning.sequencing import OtherAircraft, legitimate_claims, select_next

PLACES = {0: (0.0, 0.0), 1: (100.0, 0.0), 2: (50.0, 80.0), 3: (200.0, 200.0)}


def test_alone_it_is_nearest_unsearched_first():
    order, searched = [], set()
    pos = (90.0, 5.0)
    while (p := select_next(0, pos, PLACES, searched)) is not None:
        order.append(p)
        searched.add(p)
        pos = PLACES[p]
    assert order == [1, 2, 0, 3]


def test_nothing_left_gives_none():
    assert select_next(0, (0, 0), PLACES, set(PLACES)) is None
    assert select_next(0, (0, 0), {}, set()) is None


def test_exception_1_a_legitimate_claim_is_respected():
    other = OtherAircraft(1, (300.0, 300.0), report_t=10.0, claim=1)
    assert select_next(0, (95.0, 0.0), PLACES, set(), {1: other}, t=12.0) == 2


def test_exception_1_a_stale_claim_lapses():
    other = OtherAircraft(1, (300.0, 300.0), report_t=0.0, claim=1)
    assert (
        select_next(0, (95.0, 0.0), PLACES, set(), {1: other}, t=100.0, claim_timeout_s=30.0) == 1
    )


def test_exception_1_conflicting_claims_go_to_the_nearer_aircraft():
    # Both claim place 1; the other is nearer, so its claim is the legitimate one...
    near = OtherAircraft(1, (101.0, 0.0), report_t=0.0, claim=1)
    held = legitimate_claims(
        0, (90.0, 0.0), PLACES, {1: near}, t=0.0, claim_timeout_s=30.0, own_claim=1
    )
    assert held == {1: 1}
    # ...and when we are nearer it is ours: no other aircraft holds it.
    far = OtherAircraft(1, (150.0, 0.0), report_t=0.0, claim=1)
    assert (
        legitimate_claims(
            0, (99.0, 0.0), PLACES, {1: far}, t=0.0, claim_timeout_s=30.0, own_claim=1
        )
        == {}
    )


def test_exception_2_a_closer_free_aircraft_that_would_choose_it_takes_it():
    other = OtherAircraft(1, (98.0, 0.0), report_t=0.0)
    assert select_next(0, (90.0, 0.0), PLACES, set(), {1: other}) == 2


def test_exception_2_does_not_apply_if_the_closer_aircraft_prefers_another_place():
    # The other is closer to place 1 than we are, but closer still to place 3.
    other = OtherAircraft(1, (190.0, 190.0), report_t=0.0)
    places = {1: (100.0, 0.0), 3: (200.0, 200.0)}
    own = (-150.0, 0.0)  # 250 m from place 1; the other is 210 m from it, 14 m from place 3
    assert select_next(0, own, places, set(), {1: other}) == 1
    # control: with place 3 gone the other would take place 1, and we are left nothing
    assert select_next(0, own, {1: places[1]}, set(), {1: other}) is None


def test_exception_2_ignores_busy_and_mapping_aircraft():
    busy = OtherAircraft(1, (98.0, 0.0), report_t=0.0, claim=3)  # searching elsewhere
    mapping = OtherAircraft(2, (99.0, 0.0), report_t=0.0, choosing=False)
    assert select_next(0, (90.0, 0.0), PLACES, set(), {1: busy, 2: mapping}) == 1


def test_everything_rejected_gives_none():
    other = OtherAircraft(1, (1.0, 0.0), report_t=0.0)
    assert select_next(0, (50.0, 0.0), {0: (0.0, 0.0)}, set(), {1: other}) is None


@given(
    xs=st.lists(st.tuples(st.floats(-500, 500), st.floats(-500, 500)), min_size=1, max_size=8),
    a=st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
    b=st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
)
def test_two_free_aircraft_never_pick_the_same_place(xs, a, b):
    places = dict(enumerate(xs))
    pa = select_next(0, a, places, set(), {1: OtherAircraft(1, b, 0.0)})
    pb = select_next(1, b, places, set(), {0: OtherAircraft(0, a, 0.0)})
    if len(places) >= 2:
        assert pa is not None or pb is not None
    if pa is not None and pb is not None:
        assert pa != pb


def test_deterministic_tie_break():
    places = {5: (10.0, 0.0), 2: (-10.0, 0.0)}
    assert select_next(0, (0.0, 0.0), places, set()) == 2


# --- the tail first (``service_s`` given: SearchParams.tail_first) ---------------------
# Own-ship at the origin, a short loop next to it and a long one 100 m off; a teammate
# searching a third place (its 20 s loop counted at half) makes a team of two.
TAIL_PLACES = {0: (10.0, 0.0), 1: (100.0, 0.0), 2: (0.0, 200.0)}
TAIL_SERVICE = {0: 10.0, 1: 100.0, 2: 20.0}
BUSY = OtherAircraft(1, (0.0, 190.0), report_t=0.0, claim=2, choosing=False)


def test_the_tail_first_takes_the_long_place_before_a_nearer_short_one():
    kw = {"t": 1.0, "claim_timeout_s": 30.0}
    # The paper's rule: the nearest.
    assert select_next(0, (0.0, 0.0), TAIL_PLACES, set(), {1: BUSY}, **kw) == 0
    # 110 s of open work and 10 s held, over two aircraft: 60 s each; the 100 s loop
    # cannot end with the rest unless it starts now.
    assert select_next(0, (0.0, 0.0), TAIL_PLACES, set(), {1: BUSY}, **kw,
                       service_s=TAIL_SERVICE) == 1  # fmt: skip
    # Alone, the long loop is no tail while the short one is left: the nearest.
    assert select_next(0, (0.0, 0.0), TAIL_PLACES, {2}, {}, **kw, service_s=TAIL_SERVICE) == 0


def test_the_tail_is_left_to_a_nearer_free_aircraft_and_the_rest_is_taken():
    # A free teammate beside the long place takes it (exception 2, judged with the tail
    # first), so own-ship takes the nearest of the rest, not nothing.
    near = OtherAircraft(2, (95.0, 0.0), report_t=0.0)
    others = {1: BUSY, 2: near}
    kw = {"t": 1.0, "claim_timeout_s": 30.0, "service_s": TAIL_SERVICE}
    # Three aircraft: 110 / 3 = 37 s each; only the 100 s loop is the tail.
    assert select_next(0, (0.0, 0.0), TAIL_PLACES, set(), others, **kw) == 0
    assert select_next(2, (95.0, 0.0), TAIL_PLACES, set(), {1: BUSY}, **kw) == 1
    # A claim on the long place takes it out of the tail: the others choose as before.
    claimed = OtherAircraft(2, (95.0, 0.0), report_t=0.0, claim=1, choosing=False)
    assert select_next(0, (0.0, 0.0), TAIL_PLACES, set(), {1: BUSY, 2: claimed}, **kw) == 0


@given(
    xs=st.lists(
        st.tuples(st.floats(-500, 500), st.floats(-500, 500), st.floats(1.0, 400.0)),
        min_size=1,
        max_size=8,
    ),
    a=st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
    b=st.tuples(st.floats(-500, 500), st.floats(-500, 500)),
)
def test_two_free_aircraft_never_pick_the_same_place_with_the_tail_first(xs, a, b):
    places = {k: (x, y) for k, (x, y, _) in enumerate(xs)}
    service = {k: s for k, (_, _, s) in enumerate(xs)}
    pa = select_next(0, a, places, set(), {1: OtherAircraft(1, b, 0.0)}, service_s=service)
    pb = select_next(1, b, places, set(), {0: OtherAircraft(0, a, 0.0)}, service_s=service)
    if len(places) >= 2:
        assert pa is not None or pb is not None
    if pa is not None and pb is not None:
        assert pa != pb


def test_the_tail_is_left_to_a_busy_aircraft_that_will_start_it_sooner():
    # A teammate finishing a short loop beside the long place will be free and there in
    # under 10 s (at 4 m/s); own-ship would need 25 s: it takes the nearest of the rest.
    places = {**TAIL_PLACES, 3: (100.0, 20.0)}
    service = {**TAIL_SERVICE, 3: 4.0}
    beside = OtherAircraft(2, (100.0, 10.0), report_t=0.0, claim=3, choosing=False)
    kw = {"t": 1.0, "claim_timeout_s": 30.0, "service_s": service, "speed_mps": 4.0}
    others = {1: BUSY, 2: beside}
    assert select_next(0, (0.0, 0.0), places, set(), others, **kw) == 0
    # Once it is free there, the long place is its choice (still the tail).
    assert select_next(2, (100.0, 20.0), places, {0, 3}, {1: BUSY}, **kw) == 1


def test_a_tail_place_left_to_a_busy_aircraft_is_taken_when_nothing_else_is_open():
    places = {1: (100.0, 0.0), 3: (100.0, 20.0)}
    service = {1: 100.0, 3: 4.0}
    beside = OtherAircraft(2, (100.0, 10.0), report_t=0.0, claim=3, choosing=False)
    kw = {"t": 1.0, "claim_timeout_s": 30.0, "service_s": service, "speed_mps": 4.0}
    # Waiting for the busy one would leave own-ship idle: it takes the place itself.
    assert select_next(0, (0.0, 0.0), places, set(), {2: beside}, **kw) == 1
