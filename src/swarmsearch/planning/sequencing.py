"""Search sequencing: the paper's "greedy-with-exceptions" choice of the next hiding place.

Paper, Search Sequencing: "The aircraft considers the nearest unsearched hide
location, and checks if that location is legitimately claimed by another aircraft. If
another aircraft is closer and would also select the location as its next
destination, then the candidate is rejected and a new candidate is considered.
Otherwise the candidate is selected and the aircraft transitions to search mode."

:func:`select_next` is that rule as a pure function. Everything about the other
aircraft arrives as plain inputs (their last reported positions and claims), so the
same function serves one aircraft (nearest-unsearched-first) and a team whose claims
travel over the network. The rule's two exceptions:

1. **Legitimately claimed.** A claim by another aircraft is legitimate when it is
   fresh (its report is younger than ``claim_timeout_s``: a silent aircraft's claims
   lapse, so a lost aircraft does not keep its buildings forever) and it does not lose
   a conflict. Two aircraft may claim the same place before hearing of each other; the
   conflict goes to the one nearer the place (ties to the lower id), a rule both
   apply to the same data and so agree on.
2. **Closer and would choose it too.** An aircraft that is free to choose (no claim of
   its own) and closer to the candidate than we are, and whose own nearest unclaimed
   candidate *is* this one, will take it; we leave it and consider the next.

If every candidate is rejected the function returns ``None`` and the aircraft waits
for the situation to change (an aircraft finishing its search, a claim lapsing).
Exception 2 is a prediction from the own picture: a teammate whose picture has the
place searched (the result reached it, not us) never takes it. The agent lets such a
deferral lapse after ``claim_timeout_s`` (``defer_to_free=False``; see
:class:`~swarmsearch.agent.behaviours.SelectNext`), as a claim not heard again does.
Distances are straight-line ground distances to the place's centre, metres.

Beyond the paper, two options of the search (both off by default): :func:`claim_lost`,
a claim given up in SEARCH to a teammate that wins it (``SearchParams.yield_claims``),
and the tail first (``select_next(service_s=...)``, :func:`tail_places`,
``SearchParams.tail_first``): a place that would outlast the team's share of the work
left is chosen before nearer ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class OtherAircraft:
    """What own-ship knows of another aircraft, from its messages.

    Attributes
    ----------
    aircraft_id : int
    position_xy : tuple of float
        Last reported ground position, metres.
    report_t : float
        Time of that report, seconds.
    claim : int or None
        Place the aircraft announced it will search (or is searching), if any.
    choosing : bool
        Whether it is in the search phase and free to pick a place (True in
        SELECT_NEXT or SEARCH without a claim); a mapping or corralling aircraft is not.
    detecting : bool
        Whether it was last heard in FIND_BLDGS: done mapping, about to choose once
        the building list is made or has reached it.
    """

    aircraft_id: int
    position_xy: tuple[float, float]
    report_t: float
    claim: int | None = None
    choosing: bool = True
    detecting: bool = False


def _dist(a: ArrayLike, b: ArrayLike) -> float:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return math.hypot(a[0] - b[0], a[1] - b[1])


def legitimate_claims(
    own_id: int,
    own_xy: ArrayLike,
    places: Mapping[int, ArrayLike],
    others: Mapping[int, OtherAircraft],
    *,
    t: float,
    claim_timeout_s: float,
    own_claim: int | None = None,
) -> dict[int, int]:
    """Which place is legitimately held by which other aircraft: {place: aircraft id}.

    A fresh claim on a known place, that wins against every other claimant of that
    place, including own-ship's ``own_claim`` (nearer wins, ties to the lower id).
    """
    claimants: dict[int, list[tuple[float, int]]] = {}
    for o in others.values():
        if o.claim is None or o.claim not in places or t - o.report_t > claim_timeout_s:
            continue
        claimants.setdefault(o.claim, []).append(
            (_dist(o.position_xy, places[o.claim]), o.aircraft_id)
        )
    if own_claim is not None and own_claim in claimants:
        claimants[own_claim].append((_dist(own_xy, places[own_claim]), own_id))
    held = {}
    for place, contenders in claimants.items():
        _, winner = min(contenders)
        if winner != own_id:
            held[place] = winner
    return held


YIELD_MARGIN_M = 10.0
"""How much nearer its place another claimant must be for :func:`claim_lost` to give it
the place by distance, m; closer than that, the lower id keeps it. Each aircraft
weighs its own present position against the other's last report (up to a second or
two old, some metres flown), so a plain "nearer wins" could make both give up."""


def claim_lost(
    own_id: int,
    own_xy: ArrayLike,
    claim: int,
    places: Mapping[int, ArrayLike],
    others: Mapping[int, OtherAircraft],
    *,
    t: float,
    claim_timeout_s: float,
    margin_m: float = YIELD_MARGIN_M,
) -> int | None:
    """Which other aircraft wins own-ship's ``claim``, or None while own-ship keeps it.

    Two aircraft that choose the same place in the same moment (the building list
    arriving at once, say) each claim it before hearing the other; the selection
    rule's exceptions only look ahead. The place goes to the claimant with a fresh
    claim nearest its centre by more than ``margin_m``; among those within the
    margin of the nearest, to the lowest id: both sides apply the same rule to the
    same claims and come to the same answer unless their position estimates differ by
    about the margin.

    >>> places = {3: (0.0, 0.0)}
    >>> near = OtherAircraft(1, (20.0, 0.0), report_t=9.0, claim=3)
    >>> claim_lost(0, (60.0, 0.0), 3, places, {1: near}, t=10.0, claim_timeout_s=30.0)
    1
    >>> claim_lost(0, (25.0, 0.0), 3, places, {1: near}, t=10.0, claim_timeout_s=30.0)
    >>> claim_lost(2, (25.0, 0.0), 3, places, {1: near}, t=10.0, claim_timeout_s=30.0)
    1
    """
    if claim not in places:
        return None
    own = _dist(own_xy, places[claim])
    rivals = [
        (_dist(o.position_xy, places[claim]), o.aircraft_id)
        for o in others.values()
        if o.claim == claim and t - o.report_t <= claim_timeout_s and o.aircraft_id != own_id
    ]
    if not rivals:
        return None
    contenders = [*rivals, (own, own_id)]
    nearest = min(d for d, _ in contenders)
    winner = min(i for d, i in contenders if d <= nearest + margin_m)
    return None if winner == own_id else winner


def select_next(
    own_id: int,
    own_xy: ArrayLike,
    places: Mapping[int, ArrayLike],
    searched: set[int] | frozenset[int],
    others: Mapping[int, OtherAircraft] | None = None,
    *,
    t: float = 0.0,
    claim_timeout_s: float = 30.0,
    service_s: Mapping[int, float] | None = None,
    speed_mps: float = 4.0,
    defer_to_free: bool = True,
) -> int | None:
    """The next place to search, by the greedy-with-exceptions rule, or None.

    Parameters
    ----------
    own_id : int
        Own-ship aircraft id.
    own_xy : array_like of shape (2,)
        Own-ship ground position, metres.
    places : mapping of int to array_like of shape (2,)
        Candidate hiding places by id: their centres, metres.
    searched : set of int
        Places already searched (by anyone, as far as own-ship knows).
    others : mapping of int to OtherAircraft, optional
        The other aircraft own-ship has heard from.
    t : float
        Now, seconds (for claim freshness).
    claim_timeout_s : float
        A claim whose report is older than this has lapsed, seconds.
    service_s : mapping of int to float, optional
        Each place's search time (its loop or cover), s. Given, the rule puts the
        team's tail first (:func:`tail_places`): while an open place would outlast
        the team's share of the work left, the nearest such place is the candidate
        (with the same two exceptions; another aircraft's choice is judged the same
        way), and only when every one of them is rejected the nearest of the rest.
        A tail place is also left to a busy aircraft that would start it sooner (its
        claimed place's distance and half that place's search, then the flight on,
        against own-ship's flight to it, at ``speed_mps``) while own-ship has another
        place to take. None (default): the paper's rule.
    speed_mps : float
        The flight speed between places, m/s (with ``service_s`` only).
    defer_to_free : bool
        Whether exception 2 applies (default: the paper's rule). False: a place no
        claim holds is taken even where a free aircraft is closer. For the caller
        whose deferral has come to nothing: exception 2 is a prediction from the
        own picture, and a teammate that believes the place searched (its result
        lost on the way here) never takes it, so the own-ship would wait for ever
        (:class:`~swarmsearch.agent.behaviours.SelectNext` lets it lapse as a
        claim does).

    Returns
    -------
    int or None
        The chosen place id, or None when nothing is left or every candidate is
        legitimately someone else's.

    Examples
    --------
    >>> places = {0: (0.0, 0.0), 1: (100.0, 0.0), 2: (50.0, 80.0)}
    >>> select_next(0, (90.0, 0.0), places, set())          # alone: the nearest
    1
    >>> select_next(0, (90.0, 0.0), places, {1})
    2
    >>> other = OtherAircraft(1, (95.0, 5.0), report_t=0.0, claim=None)
    >>> select_next(0, (90.0, 0.0), places, set(), {1: other})   # it is closer to 1
    2
    >>> select_next(0, (90.0, 0.0), places, set(), {1: other}, defer_to_free=False)
    1
    """
    others = dict(others or {})
    own = np.asarray(own_xy, dtype=float)
    held = legitimate_claims(own_id, own, places, others, t=t, claim_timeout_s=claim_timeout_s)
    open_places = {p: xy for p, xy in places.items() if p not in searched}
    # Candidates in order of distance (ties to the lower id: deterministic).
    order = sorted(open_places, key=lambda p: (_dist(own, open_places[p]), p))
    free_others = [
        o
        for o in others.values()
        if defer_to_free and o.choosing and o.claim is None and t - o.report_t <= claim_timeout_s
    ]
    tail = (
        set()
        if service_s is None
        else tail_places(open_places, held, service_s, others, t=t, claim_timeout_s=claim_timeout_s)
    )
    if tail:
        # The tail first, in order of distance, then the rest (the order of each kept).
        order = [p for p in order if p in tail] + [p for p in order if p not in tail]
    busy = (
        _busy_others(others, places, service_s or {}, t, claim_timeout_s, speed_mps) if tail else []
    )
    deferred = None  # the first tail place left to a busy aircraft
    for place in order:
        if place in held:
            continue  # exception 1: legitimately claimed by another aircraft
        mine = _dist(own, open_places[place])
        if any(_would_choose(o, place, open_places, held, mine, own_id, tail) for o in free_others):
            continue  # exception 2: another is closer and would choose it too
        if place in tail and any(
            ready + _dist(xy, open_places[place]) / speed_mps < mine / speed_mps
            for xy, ready in busy
        ):
            # A busy aircraft will start it sooner: leave it to that one, if there is
            # anything else to do (else waiting for it gains nothing).
            if deferred is None:
                deferred = place
            continue
        return place
    return deferred


def free_in_s(
    position_xy: ArrayLike, claim_xy: ArrayLike, service_s: float, speed_mps: float
) -> float:
    """When an aircraft at ``position_xy`` searching the place at ``claim_xy`` will be
    free, s from its report: its flight to the place at ``speed_mps`` and half the
    place's ``service_s`` (how far round it is is not reported).

    >>> free_in_s((0.0, 0.0), (8.0, 0.0), 10.0, 4.0)
    7.0
    """
    return float(_dist(position_xy, claim_xy) / speed_mps + 0.5 * float(service_s))


def _busy_others(
    others: Mapping[int, OtherAircraft],
    places: Mapping[int, ArrayLike],
    service_s: Mapping[int, float],
    t: float,
    claim_timeout_s: float,
    speed_mps: float,
) -> list[tuple[ArrayLike, float]]:
    """Each busy aircraft as (where it will be free, in how many seconds): a fresh
    claim's place, at :func:`free_in_s`."""
    out = []
    for o in others.values():
        c = o.claim
        if c is None or c not in places or t - o.report_t > claim_timeout_s:
            continue
        out.append(
            (places[c], free_in_s(o.position_xy, places[c], service_s.get(c, 0.0), speed_mps))
        )
    return out


def tail_places(
    open_places: Mapping[int, ArrayLike],
    held: Mapping[int, int],
    service_s: Mapping[int, float],
    others: Mapping[int, OtherAircraft],
    *,
    t: float,
    claim_timeout_s: float,
) -> set[int]:
    """The open, unheld places that would outlast the team's share of the work left.

    The work left is the search time of every open place, those held by another
    aircraft at half theirs (being searched; how far round is not reported), s. The
    team is own-ship and every aircraft heard within ``claim_timeout_s`` that is in
    the search phase (free to choose, or holding a claim). A place whose own search
    takes at least the work left over the team's size cannot end with the rest
    unless it starts now: started later, it is the mission's tail (a city's largest
    block, begun when the team is nearly done, is searched by one aircraft while the
    others loiter). Longest processing time first, the scheduling rule for the
    makespan, applied only where it matters; alone, a place is the tail only when it
    is the last.

    >>> places = {0: (0.0, 0.0), 1: (50.0, 0.0), 2: (90.0, 0.0)}
    >>> mate = OtherAircraft(1, (10.0, 0.0), report_t=0.0)
    >>> sorted(tail_places(places, {}, {0: 20.0, 1: 30.0, 2: 90.0}, {1: mate},
    ...                    t=0.0, claim_timeout_s=30.0))     # 90 s >= 140 s / 2
    [2]
    >>> tail_places(places, {}, {0: 40.0, 1: 40.0, 2: 40.0}, {1: mate},
    ...             t=0.0, claim_timeout_s=30.0)
    set()
    """
    team = 1 + sum(
        1
        for o in others.values()
        if t - o.report_t <= claim_timeout_s and (o.choosing or o.claim is not None)
    )
    work = sum(float(service_s.get(p, 0.0)) * (0.5 if p in held else 1.0) for p in open_places)
    share = work / team
    return {p for p in open_places if p not in held and float(service_s.get(p, 0.0)) >= share > 0.0}


def _would_choose(
    other: OtherAircraft,
    place: int,
    open_places: Mapping[int, ArrayLike],
    held: Mapping[int, int],
    own_distance: float,
    own_id: int,
    tail: set[int] | frozenset[int] = frozenset(),
) -> bool:
    d = _dist(other.position_xy, open_places[place])
    closer = d < own_distance or (d == own_distance and other.aircraft_id < own_id)
    if not closer:
        return False
    # Its own greedy choice: the nearest open place not held by a third aircraft (the
    # nearest of the tail's, while there is a tail).
    candidates = [p for p in open_places if held.get(p, other.aircraft_id) == other.aircraft_id]
    candidates = [p for p in candidates if p in tail] or candidates
    nearest = min(candidates, key=lambda p: (_dist(other.position_xy, open_places[p]), p))
    return nearest == place
