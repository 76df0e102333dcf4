"""The separation rule's inputs: dead-reckoned positions and the stopping clearance.

(The climb rule and :func:`separation_velocity` itself are tested with the guidance,
in ``test_guidance.py``.)
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.planning.separation import (
    DEAD_RECKONING_HORIZON_S,
    dead_reckon,
    stopping_clearance,
)


def test_dead_reckon_moves_reports_on_up_to_the_horizon():
    p = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]
    w = [[1.0, 0.0], [0.0, -1.0], [2.0, 2.0]]
    # 0.5 s old, 5 s old (held at the horizon), and from the future (not moved back)
    got = dead_reckon(p, w, [9.5, 5.0, 11.0], 10.0)
    h = DEAD_RECKONING_HORIZON_S
    np.testing.assert_allclose(got, [[0.5, 0.0], [10.0, -h], [0.0, 10.0]])
    np.testing.assert_allclose(dead_reckon(p, w, [0.0] * 3, 10.0, horizon_s=0.0), p)


def test_dead_reckon_of_nobody_and_of_mismatched_inputs():
    assert dead_reckon(np.zeros((0, 2)), np.zeros((0, 2)), [], 3.0).shape == (0, 2)
    with pytest.raises(ValueError, match="as many"):
        dead_reckon([[0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]], [0.0], 1.0)


def test_clearance_uses_the_closing_speed_or_the_own_speed_whichever_is_larger():
    kw = {"separation_m": 20.0, "response_time_s": 1.0, "braking_accel_mps2": 1.0}
    others = [[30.0, 0.0], [-30.0, 0.0], [0.0, 30.0]]
    # Own 2 m/s east; the first comes head-on at 2 m/s (closing 4), the second follows
    # at 1 m/s (receding from it: own speed counts), the third is abeam and still.
    got = stopping_clearance([0, 0], [2.0, 0.0], others, [[-2, 0], [1, 0], [0, 0]], **kw)
    np.testing.assert_allclose(got, [20 + 4 + 8, 20 + 2 + 2, 20 + 2 + 2])
    # Hovering among still aircraft: the commanded separation itself.
    got = stopping_clearance([0, 0], [0, 0], others, np.zeros((3, 2)), **kw)
    np.testing.assert_allclose(got, [20.0, 20.0, 20.0])


def test_a_closing_clearance_takes_the_closing_speed_plus_the_margin():
    kw = {"separation_m": 20.0, "response_time_s": 1.0, "braking_accel_mps2": 1.0}
    others = [[30.0, 0.0], [-30.0, 0.0], [0.0, 30.0]]
    vel = [[-2, 0], [1, 0], [0, 0]]
    # Head-on (closing 4), followed (receding: closing 0), abeam (closing 0): the own
    # speed no longer counts, the margin does.
    got = stopping_clearance([0, 0], [2.0, 0.0], others, vel, **kw, closing_margin_mps=1.0)
    np.testing.assert_allclose(got, [20 + 5 + 12.5, 20 + 1 + 0.5, 20 + 1 + 0.5])
    # A zero margin: the closing speed alone (hovering among still aircraft: the
    # separation itself), never more than the own-speed clearance when closing.
    got = stopping_clearance([0, 0], [2.0, 0.0], others, vel, **kw, closing_margin_mps=0.0)
    np.testing.assert_allclose(got, [32.0, 20.0, 20.0])
    with pytest.raises(ValueError, match="closing_margin_mps"):
        stopping_clearance([0, 0], [0, 0], others, vel, **kw, closing_margin_mps=-1.0)
    with pytest.raises(ValueError, match="closing_margin_mps"):
        stopping_clearance([0, 0], [0, 0], others, vel, **kw, closing_margin_mps=float("nan"))


@pytest.mark.parametrize("clearance", ["speed", "closing"])
def test_a_pair_under_the_rule_never_comes_inside_the_separation(clearance):
    # Two aircraft on the real vehicle model (1 s velocity lag, 1.524 m/s^2), each flying
    # at up to 30 ft/s to a goal on the far side of the other (head-on, crossing at any
    # angle, overtaking), each command filtered by the rule as the agent filters it, on
    # fresh reports (25 Hz). With either clearance they never close inside the
    # separation (the studies allow 1 m; the own-speed clearance keeps more).
    from swarmsearch.planning.guidance import GuidanceParams, approach_velocity
    from swarmsearch.vehicles.rotorcraft import RotorcraftParams, step
    from swarmsearch.vehicles.state import Command, State

    sp = SeparationParams(clearance=clearance)
    g = GuidanceParams()
    v_max = 30 * 0.3048
    vehicle = RotorcraftParams(max_speed_mps=v_max)
    margin = sp.closing_margin_mps(g.response_time_s)
    rng = np.random.default_rng(5)
    sep, dt, closest = 22.86, 0.04, np.inf
    for _ in range(24):
        a0 = rng.uniform(0, 2 * np.pi)
        start = [np.array([0.0, 0.0]), 80.0 * np.array([np.cos(a0), np.sin(a0)])]
        # Goals beyond the other aircraft, spread so both head-on and crossing occur.
        goals = [start[1] * 1.8 + rng.normal(0, 15, 2), start[0] - start[1] * 0.8]
        speeds = rng.uniform(0.3, 1.0, 2) * v_max
        states = [State(np.array([*p, 20.0]), np.zeros(3)) for p in start]
        for _k in range(int(50 / dt)):
            cmds = []
            for i in (0, 1):
                j = 1 - i
                p, w = states[i].position[:2], states[i].velocity[:2]
                want = approach_velocity(
                    p, goals[i], speeds[i], braking_accel_mps2=g.braking_accel_mps2,
                    arrive_radius_m=2.0,
                )  # fmt: skip
                other, w_other = states[j].position[:2][None], states[j].velocity[:2][None]
                clear = stopping_clearance(
                    p, w, other, w_other, separation_m=sep, response_time_s=g.response_time_s,
                    braking_accel_mps2=g.braking_accel_mps2, closing_margin_mps=margin,
                )  # fmt: skip
                v = separation_velocity(p, want, other, separation_m=clear, own_velocity_xy=w)
                cmds.append(Command(v, 20.0))
            states = [step(s, c, vehicle, dt) for s, c in zip(states, cmds, strict=True)]
            d = float(np.hypot(*(states[0].position[:2] - states[1].position[:2])))
            closest = min(closest, d)
    assert closest >= sep - 1.0, closest
    assert closest < sep + 10.0  # the pairs did meet: the rule was exercised


@given(v=st.floats(0.0, 15.0), lag=st.floats(0.0, 1.5), a=st.floats(0.5, 3.0))
def test_braking_from_the_clearance_stops_outside_the_separation(v, lag, a):
    # Toward a still aircraft: keep speed for the lag, then brake at ``a``: the distance
    # flown is exactly what the clearance adds to the separation.
    sep = 22.86
    (clear,) = stopping_clearance(
        [0, 0],
        [v, 0.0],
        [[1e3, 0.0]],
        [[0.0, 0.0]],
        separation_m=sep,
        response_time_s=lag,
        braking_accel_mps2=a,
    )
    flown = v * lag + v * v / (2 * a)
    assert clear - flown == pytest.approx(sep, abs=1e-9)
    assert clear >= sep


# -- separation that survives a bad link -----------------------------------------------
from swarmsearch.errors import ParameterError  # noqa: E402
from swarmsearch.planning.separation import separation_velocity  # noqa: E402
from swarmsearch.planning.stale_reports import (  # noqa: E402
    SeparationParams,
    layer_altitude,
    layer_index,
    report_region,
    vertically_separated,
)

V, A = 6.096, 1.524  # the paper's 20 ft/s and 5 ft/s^2


def test_region_grows_with_age_from_zero_and_is_bounded_by_the_speed_limit():
    ages = np.linspace(0.0, 30.0, 301)
    _, r = report_region(
        np.zeros((len(ages), 2)), np.tile([V, 0.0], (len(ages), 1)), -ages, 0.0,
        max_speed_mps=V, max_accel_mps2=A,
    )  # fmt: skip
    assert r[0] == 0.0 and np.all(np.diff(r) > 0)
    # Never more than flying straight at full speed from the report, never less than
    # what the acceleration allows in the first seconds.
    assert np.all(r <= V * ages + 1e-9)
    early = ages <= V / A
    np.testing.assert_allclose(r[early], 0.5 * A * ages[early] ** 2)
    # Past v/a it grows at the speed limit, metre for metre.
    np.testing.assert_allclose(np.diff(r[~early]), V * np.diff(ages[~early]))


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-V, V), st.floats(-V, V), st.floats(0.0, 20.0),
    st.lists(st.tuples(st.floats(-A, A), st.floats(-A, A)), min_size=1, max_size=40),
)  # fmt: skip
def test_any_motion_within_the_limits_stays_in_the_region(vx, vy, age, accels):
    # A point mass flown by arbitrary piecewise-constant accelerations (capped at A,
    # speed capped at V) from the report ends inside the disc.
    w = np.array([vx, vy])
    if np.hypot(*w) > V:
        w *= V / np.hypot(*w)
    dt = age / len(accels) if age > 0 else 0.0
    p, v = np.zeros(2), w.copy()
    for ax, ay in accels:
        a = np.array([ax, ay])
        if np.hypot(*a) > A:
            a *= A / np.hypot(*a)
        v_new = v + a * dt
        if np.hypot(*v_new) > V:
            v_new *= V / np.hypot(*v_new)
        p = p + 0.5 * (v + v_new) * dt
        v = v_new
    c, r = report_region([[0.0, 0.0]], [w], [0.0], age, max_speed_mps=V, max_accel_mps2=A)
    assert np.hypot(*(p - c[0])) <= r[0] + 1e-6


def test_region_of_a_future_report_and_bad_inputs():
    c, r = report_region([[1.0, 2.0]], [[3.0, 0.0]], [5.0], 4.0, max_speed_mps=V, max_accel_mps2=A)
    assert c.tolist() == [[1.0, 2.0]] and r.tolist() == [0.0]
    limits = {"max_speed_mps": V, "max_accel_mps2": A}
    with pytest.raises(ValueError, match="as many"):
        report_region([[0.0, 0.0]], [[0.0, 0.0]], [0.0, 1.0], 1.0, **limits)
    with pytest.raises(ValueError, match="positive"):
        report_region([[0.0, 0.0]], [[0.0, 0.0]], [0.0], 1.0, max_speed_mps=0.0, max_accel_mps2=A)


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-8.0, 8.0), st.floats(-8.0, 8.0), st.floats(0.0, 19.9),
    st.floats(0.0, 1.0), st.floats(0.0, 6.28),
)  # fmt: skip
def test_the_rule_leaves_no_component_toward_any_point_of_a_close_region(vx, vy, r, f, phi):
    # The other aircraft may be anywhere in its disc: the commanded velocity must not
    # close on any point of it (the cancelled centre direction alone let a pair close).
    centre = np.array([20.0, 0.0])
    v = separation_velocity([0.0, 0.0], [vx, vy], [centre], separation_m=60.0, region_radius_m=[r])
    q = centre + f * r * np.array([np.cos(phi), np.sin(phi)])  # a point of the disc
    d = np.hypot(*q)
    if d > 1e-6:
        assert float(v @ q) / d <= 1e-6


def test_inside_the_region_only_straight_away_is_left():
    v = separation_velocity([0, 0], [3.0, 4.0], [[10.0, 0.0]], separation_m=40.0,
                            region_radius_m=[15.0], sidestep=False)  # fmt: skip
    np.testing.assert_allclose(v, [0.0, 0.0], atol=1e-12)
    v = separation_velocity([0, 0], [-3.0, 4.0], [[10.0, 0.0]], separation_m=40.0,
                            region_radius_m=[15.0], sidestep=False)  # fmt: skip
    np.testing.assert_allclose(v, [-3.0, 0.0], atol=1e-12)


def test_a_zero_radius_region_is_the_paper_rule():
    for cmd in ([3.0, 4.0], [3.0, 0.0], [-1.0, 2.0]):
        plain = separation_velocity([0, 0], cmd, [[10.0, 0.0]], separation_m=22.86)
        region = separation_velocity([0, 0], cmd, [[10.0, 0.0]], separation_m=22.86,
                                     region_radius_m=[0.0])  # fmt: skip
        np.testing.assert_array_equal(plain, region)


def test_slide_turns_away_from_a_region():
    # Head-on into a wide region: the slide goes right *and* away, never toward it.
    v = separation_velocity([0, 0], [3.0, 0.0], [[20.0, 0.0]], separation_m=60.0,
                            region_radius_m=[10.0])  # fmt: skip
    assert v[1] < 0.0 and v[0] < 0.0


def test_a_stale_neighbour_is_left_out_only_once_both_are_layered():
    p = SeparationParams()
    base = 22.86
    assert layer_altitude(0, base_z=base, spacing_m=p.layer_spacing_m) == base
    assert layer_altitude(1, base_z=base, spacing_m=p.layer_spacing_m) == base + p.layer_spacing_m
    waited = p.stale_after_s + p.layer_transit_s
    up = base + p.layer_spacing_m
    assert vertically_separated(up, up, waited, params=p)
    assert not vertically_separated(up, up, waited - 0.1, params=p)  # it may still climb
    assert not vertically_separated(up, base + 5.0, waited, params=p)  # we still climb
    assert vertically_separated(base, base + 1.0, waited, params=p)


def _groups_layers(groups, n, age=30.0):
    """Each aircraft's layer when the team is cut into ``groups`` (symmetric links)."""
    out = {}
    for g in groups:
        for a in g:
            silent = {j: age for j in range(n) if j not in g}
            out[a] = layer_index(a, n, silent, params=SeparationParams())
    return out


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_no_two_mutually_silent_aircraft_share_a_layer_in_any_partition(n):
    """Every way to cut a team of n into groups: aircraft of different groups differ."""

    def partitions(items):
        if not items:
            yield []
            return
        first, rest = items[0], items[1:]
        for part in partitions(rest):
            for k in range(len(part)):
                yield [*part[:k], [first, *part[k]], *part[k + 1 :]]
            yield [[first], *part]

    for groups in partitions(list(range(n))):
        layers = _groups_layers(groups, n)
        for g in groups:
            for h in groups:
                if g is not h:
                    assert all(layers[a] != layers[b] for a in g for b in h), (groups, layers)
        assert sum(1 for g in groups if layers[g[0]] == 0) <= 1


def test_a_dead_aircraft_leaves_the_others_mapping_and_a_last_one_comes_down():
    p = SeparationParams()
    # Aircraft 0 (or 1) of three dies: the two others are the heard majority: layer 0.
    assert layer_index(1, 3, {0: 30.0}, params=p) == layer_index(2, 3, {0: 30.0}, params=p) == 0
    assert layer_index(0, 3, {1: 30.0}, params=p) == 0
    # Aircraft 0 alone: a minority climbs to a layer of its own, until the higher ids
    # have been silent for presume_lost_s.
    assert layer_index(0, 3, {1: 30.0, 2: 30.0}, params=p) == 3
    assert layer_index(0, 3, {1: p.presume_lost_s, 2: p.presume_lost_s}, params=p) == 0
    # A pair cut apart: aircraft 0 maps, aircraft 1 stays in layer 1 however long.
    assert layer_index(0, 2, {1: 1e4}, params=p) == 0
    assert layer_index(1, 2, {0: 1e4}, params=p) == 1
    assert layer_index(1, 2, {}, params=p) == 0


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"stale_after_s": 0.0}, "stale_after_s"),
        ({"rejoin_after_s": 7.0}, "rejoin_after_s"),
        ({"layer_spacing_m": -1.0}, "layer_spacing_m"),
        ({"neighbour_speed_mps": 0.0}, "neighbour_speed_mps"),
        ({"layer_transit_s": -1.0}, "layer_transit_s"),
        ({"presume_lost_s": 0.0}, "presume_lost_s"),
    ],
)
def test_separation_params_are_validated(kw, match):
    with pytest.raises(ParameterError, match=match):
        SeparationParams(**kw)


@pytest.mark.parametrize("closing_margin_mps", [None, 3.048])
def test_the_near_filter_never_drops_an_aircraft_the_rule_acts_on(closing_margin_mps):
    # The agent passes only may_be_close's aircraft through the rule; the command must
    # be the same bits as with all of them, and every aircraft within its clearance kept
    # (with either clearance: SeparationParams.clearance).
    from swarmsearch.planning.separation import separation_velocity, stopping_clearance
    from swarmsearch.planning.stale_reports import may_be_close, report_region

    rng = np.random.default_rng(11)
    kw = dict(max_speed_mps=6.1, max_accel_mps2=1.5)
    stop = dict(separation_m=22.86, response_time_s=1.0, braking_accel_mps2=1.5,
                closing_margin_mps=closing_margin_mps)  # fmt: skip
    kept_some = dropped_some = 0
    t = 100.0
    for _ in range(400):
        m = int(rng.integers(1, 12))
        p, w = rng.uniform(-60, 60, 2), rng.normal(0, 3, 2)
        pos, vel = rng.uniform(-120, 120, (m, 2)), rng.normal(0, 3, (m, 2))
        rt = t - rng.exponential(3.0, m)
        cmd = rng.normal(0, 4, 2)

        def rule(idx, pos=pos, vel=vel, rt=rt, p=p, w=w, cmd=cmd):
            c, r = report_region(pos[idx], vel[idx], rt[idx], t, **kw)
            clear = r + stopping_clearance(p, w, c, vel[idx], **stop)
            d = np.hypot(*(c - p).T)
            out = separation_velocity(p, cmd, c, separation_m=clear, own_velocity_xy=w,
                                      region_radius_m=r)  # fmt: skip
            return out, d < clear

        keep = may_be_close(
            tuple(p), float(np.hypot(*w)), [(*pos[k], *vel[k], rt[k]) for k in range(m)], t,
            **kw, **stop,
        )  # fmt: skip
        keep = np.array(keep)
        full, close = rule(np.arange(m))
        assert np.all(keep[close])
        sub = np.flatnonzero(keep)
        got = rule(sub)[0] if len(sub) else np.array(cmd, dtype=float)
        assert got.tobytes() == full.tobytes()
        kept_some += int(keep.any())
        dropped_some += int((~keep).any())
    assert kept_some > 50 and dropped_some > 50  # both branches exercised
