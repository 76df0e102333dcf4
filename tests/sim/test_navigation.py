"""The navigation estimate: its error processes, and how the simulation uses it."""

import json
import math
from dataclasses import fields, replace

import numpy as np
import pytest

from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.sweep import run_point
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.navigation import (
    NAVIGATION_PRESETS,
    NavigationEstimator,
    NavigationParams,
    navigation_params,
    preset_name,
)
from swarmsearch.sim.runspec import RunSpec
from swarmsearch.sim.stop import Outcome
from swarmsearch.vehicles.state import Command, State
from swarmsearch.world import build_world, load_scenario

TRUTH = State(position=[0.0, 0.0, 0.0], velocity=[0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def tiny_world():
    return build_world(load_scenario("tiny"))


def _errors(params: NavigationParams, steps: int, dt: float, seed: int = 7) -> np.ndarray:
    """Errors (steps, 9) of one estimator of a motionless aircraft at the origin:
    position e, n, u; velocity e, n, u; roll, pitch, yaw."""
    est = NavigationEstimator(params, np.random.default_rng(seed))
    out = np.empty((steps, 9))
    for k in range(steps):
        e = est.estimate((k + 1) * dt, TRUTH)
        out[k, :3] = e.position
        out[k, 3:6] = e.velocity
        out[k, 6:] = (e.roll, e.pitch, e.yaw)
    return out


def _autocorrelation(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


# Distinct sigmas and correlation times per component, so that a mixed-up axis or
# group fails; no white noise, so the position error is the Gauss-Markov process alone.
GM = NavigationParams(
    horizontal_sigma_m=2.0,
    vertical_sigma_m=3.0,
    position_correlation_time_s=2.0,
    velocity_sigma_mps=0.5,
    velocity_correlation_time_s=1.0,
    tilt_sigma_rad=0.01,
    yaw_sigma_rad=0.02,
    attitude_correlation_time_s=4.0,
)
GM_SIGMA = np.array([2.0, 2.0, 3.0, 0.5, 0.5, 0.5, 0.01, 0.01, 0.02])
GM_TAU = np.array([2.0] * 3 + [1.0] * 3 + [4.0] * 3)


# -- no error -----------------------------------------------------------------------------


def test_zero_noise_estimate_is_the_truth_itself():
    rng = np.random.default_rng(1)
    before = rng.bit_generator.state
    est = NavigationEstimator(NavigationParams(), rng)
    s = State(position=[1.0, 2.0, 3.0], velocity=[0.5, -0.5, 0.1], roll=0.1, pitch=0.2, yaw=3.0)
    for k in range(5):
        assert est.estimate(0.04 * (k + 1), s) is s
    c = Command(velocity_xy=[1.0, 2.0], altitude=22.86, yaw=0.5)
    assert est.command_for_vehicle(c) is c
    assert np.array_equal(est.place([4.0, 5.0, 6.0]), [4.0, 5.0, 6.0])
    assert est.stats() == {"samples": 5, "rms_horizontal_m": 0.0, "rms_vertical_m": 0.0}
    assert rng.bit_generator.state == before  # no draws: the run's other streams as before
    assert NavigationParams().is_truth and NAVIGATION_PRESETS["truth"] == NavigationParams()


def test_a_default_simulation_is_unchanged_by_an_explicit_zero_error(tiny_world):
    def run(**kw):
        spec = RunSpec(speed_mps=6.096, seed=2, aircraft=2, max_time_s=40, **kw)
        sim = build_simulation(spec, world=tiny_world)
        d = sim.run().to_dict()
        # the description of the run differs (its preset and overrides); nothing else may
        d.pop("wall_time_s"), d.pop("run_spec"), d["parameters"].pop("overrides")
        return json.dumps(d, sort_keys=True)

    default = run()
    assert run(nav="truth") == default
    # every error switched off by hand is the truth preset, draw for draw
    assert run(nav="gps", overrides={f"navigation.{k}": 0.0 for k in SIGMA_FIELDS}) == default
    doc = json.loads(default)["navigation"]
    assert doc["preset"] == "truth" and doc["expected_rms_horizontal_m"] == 0.0
    assert [p["rms_horizontal_m"] for p in doc["per_aircraft"]] == [0.0, 0.0]


def test_navigation_streams_leave_the_other_streams_alone(tiny_world):
    def sim(nav):
        return build_simulation(RunSpec(speed_mps=6.096, seed=5, nav=nav), world=tiny_world)

    a, b = sim("truth"), sim("gps")
    assert a.fugitive_xy == b.fugitive_xy and a.fugitive_building == b.fugitive_building
    assert a.team[0].laser.rng.bit_generator.state == b.team[0].laser.rng.bit_generator.state
    assert a.network._rng.bit_generator.state == b.network._rng.bit_generator.state


# -- the Gauss-Markov processes -----------------------------------------------------------


@pytest.mark.parametrize("dt", [1.0, 4.0])
def test_stationary_sigma_is_the_parameter_at_any_step(dt):
    # 40,000 steps: >= 10,000 correlation times per component, so each sigma is
    # estimated to about 1 %; an Euler discretisation (q = 2 sigma^2 dt / tau) would be
    # 26 % to 60 % off at these steps, a non-stationary start or a swapped axis more.
    err = _errors(GM, 40_000, dt)
    np.testing.assert_allclose(err.std(axis=0), GM_SIGMA, rtol=0.03)
    np.testing.assert_allclose(err.mean(axis=0), 0.0, atol=0.05 * GM_SIGMA.max())
    assert np.all(np.abs(err.mean(axis=0)) < 0.05 * GM_SIGMA)


def test_correlation_time_is_the_parameter():
    dt = 1.0
    err = _errors(GM, 40_000, dt)
    for j in range(9):
        for lag in (1, 2, 4):
            expected = math.exp(-lag * dt / GM_TAU[j])
            got = _autocorrelation(err[:, j], lag)
            assert abs(got - expected) < 0.03, (j, lag, got, expected)
        # the correlation time read off the lag-1 autocorrelation (velocity: e^-1 at lag 1)
        tau_hat = -dt / math.log(_autocorrelation(err[:, j], 1))
        assert tau_hat == pytest.approx(GM_TAU[j], rel=0.06), j


def test_white_noise_is_uncorrelated_with_its_sigma():
    p = NavigationParams(horizontal_white_sigma_m=0.3, vertical_white_sigma_m=0.5)
    err = _errors(p, 20_000, 0.04)
    np.testing.assert_allclose(err[:, :3].std(axis=0), [0.3, 0.3, 0.5], rtol=0.03)
    assert all(abs(_autocorrelation(err[:, j], 1)) < 0.03 for j in range(3))
    assert np.all(err[:, 3:] == 0.0)  # nothing else moves


def test_the_process_starts_in_its_stationary_distribution():
    p = navigation_params("gps")
    first = np.array(
        [
            NavigationEstimator(p, np.random.default_rng(s)).estimate(0.0, TRUTH).position
            for s in range(3000)
        ]
    )
    sigma_h = math.hypot(p.horizontal_sigma_m, p.horizontal_white_sigma_m)
    sigma_v = math.hypot(p.vertical_sigma_m, p.vertical_white_sigma_m)
    np.testing.assert_allclose(first.std(axis=0), [sigma_h, sigma_h, sigma_v], rtol=0.05)


def test_same_seed_same_estimates_and_other_seeds_differ():
    p = navigation_params("gps")
    a, b, c = _errors(p, 200, 0.04, seed=3), _errors(p, 200, 0.04, seed=3), _errors(p, 200, 0.04, 4)
    assert np.array_equal(a, b)
    assert not np.any(a == c)


def test_one_sigma_does_not_change_the_other_components():
    # All draws are taken every step, so components are common random numbers.
    base = _errors(GM, 50, 0.5)
    more = _errors(replace(GM, vertical_sigma_m=9.0), 50, 0.5)
    assert np.array_equal(base[:, [0, 1, 3, 4, 5, 6, 7, 8]], more[:, [0, 1, 3, 4, 5, 6, 7, 8]])
    np.testing.assert_allclose(more[:, 2], 3.0 * base[:, 2])


def test_stats_measure_the_rms_error():
    p = NavigationParams(
        horizontal_sigma_m=1.0, vertical_sigma_m=2.0, position_correlation_time_s=1.0
    )
    est = NavigationEstimator(p, np.random.default_rng(0))
    err = np.array([est.estimate(k + 1.0, TRUTH).position for k in range(5000)])
    st = est.stats()
    assert st["samples"] == 5000
    horizontal = math.sqrt(np.mean(err[:, 0] ** 2 + err[:, 1] ** 2))
    assert st["rms_horizontal_m"] == pytest.approx(horizontal)
    assert st["rms_vertical_m"] == pytest.approx(math.sqrt(np.mean(err[:, 2] ** 2)))
    assert st["rms_horizontal_m"] == pytest.approx(p.expected_rms_horizontal_m, rel=0.05)


def test_the_controller_closes_its_loops_on_the_estimate():
    est = NavigationEstimator(navigation_params("gps"), np.random.default_rng(0))
    s = State(position=[5.0, 5.0, 22.86], yaw=0.3)
    e = est.estimate(0.04, s)
    c = est.command_for_vehicle(Command(velocity_xy=[2.0, 1.0], altitude=22.86, yaw=0.3))
    # the true vehicle's targets are the command minus the estimate's errors
    assert c.altitude == pytest.approx(22.86 - (e.position[2] - s.position[2]))
    np.testing.assert_allclose(c.velocity_xy, np.array([2.0, 1.0]) - (e.velocity[:2] - 0.0))
    assert c.yaw == pytest.approx(0.3 - (e.yaw - s.yaw))
    assert est.command_for_vehicle(Command(velocity_xy=[0, 0], altitude=1.0)).yaw is None
    placed = np.array([1.0, 2.0, 0.0]) + est.position_error
    np.testing.assert_allclose(est.place([1.0, 2.0, 0.0]), placed)


def test_estimated_yaw_stays_wrapped():
    p = NavigationParams(yaw_sigma_rad=0.5)
    est = NavigationEstimator(p, np.random.default_rng(0))
    yaws = [est.estimate(k + 1.0, State(position=[0, 0, 0], yaw=-math.pi)).yaw for k in range(200)]
    assert all(-math.pi <= y < math.pi for y in yaws)


# -- parameters -----------------------------------------------------------------------


SIGMA_FIELDS = [f.name for f in fields(NavigationParams) if not f.name.endswith("_time_s")]
TIME_FIELDS = [f.name for f in fields(NavigationParams) if f.name.endswith("_time_s")]


@pytest.mark.parametrize("name", SIGMA_FIELDS + TIME_FIELDS)
@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "2", True, None])
def test_bad_parameters_are_one_line_errors_naming_the_field(name, bad):
    with pytest.raises(ParameterError) as err:
        NavigationParams(**{name: bad})
    msg = str(err.value)
    want = "a non-negative number" if name in SIGMA_FIELDS else "a positive number"
    assert msg.startswith(f"NavigationParams.{name}: expected {want}, got ")
    assert "\n" not in msg


@pytest.mark.parametrize("name", TIME_FIELDS)
def test_correlation_times_must_be_positive(name):
    with pytest.raises(ParameterError, match=rf"NavigationParams\.{name}: .*positive.*, got 0"):
        NavigationParams(**{name: 0})


def test_presets_by_name():
    assert list(NAVIGATION_PRESETS) == ["truth", "dgps", "gps"]
    gps, dgps = navigation_params("gps"), navigation_params("dgps")
    assert 1.5 <= gps.expected_rms_horizontal_m <= 3.5 and gps.position_correlation_time_s == 60
    assert 0.02 <= dgps.expected_rms_horizontal_m <= 0.1
    assert [preset_name(p) for p in NAVIGATION_PRESETS.values()] == ["truth", "dgps", "gps"]
    assert preset_name(replace(gps, horizontal_sigma_m=1.0)) is None
    with pytest.raises(ParameterError, match="expected a navigation preset, one of truth, dgps"):
        navigation_params("rtk")


def test_times_must_increase():
    est = NavigationEstimator(navigation_params("gps"), np.random.default_rng(0))
    est.estimate(1.0, TRUTH)
    with pytest.raises(ValueError, match="times must increase"):
        est.estimate(1.0, TRUTH)


# -- in a mission --------------------------------------------------------------------------


def test_a_tiny_mission_on_gps_completes_and_records_its_error(tiny_world):
    nav = navigation_params("gps")
    sim = build_simulation(
        RunSpec(speed_mps=6.096, seed=0, max_time_s=600, nav="gps"), world=tiny_world
    )
    for _ in range(25):
        sim.step()
    # the agent holds the estimate, not the truth (as the vehicle link carries it:
    # float32, so to within a float32 step of a ~100 m coordinate)
    est = sim.agents[0].estimate
    np.testing.assert_allclose(
        est.position - sim.states[0].position, sim.navigators[0].position_error, atol=2e-5
    )
    assert np.linalg.norm(sim.navigators[0].position_error) > 0.1
    r = sim.run()
    assert r.outcome in (Outcome.CORRAL, Outcome.LOITER)
    doc = r.to_dict()["navigation"]
    assert doc["preset"] == "gps" and doc["params"]["horizontal_sigma_m"] == 2.0
    (aircraft,) = doc["per_aircraft"]
    assert aircraft["samples"] == round(r.sim_time_s / sim.config.dt_s)
    # A mission of one to three correlation times: the RMS is near, not at, the sigma.
    assert 0.5 < aircraft["rms_horizontal_m"] / nav.expected_rms_horizontal_m < 1.6
    assert 0.5 < aircraft["rms_vertical_m"] / nav.expected_rms_vertical_m < 1.6


def test_navigation_fields_by_dotted_name(tiny_world):
    sim = build_simulation(
        RunSpec(speed_mps=6.096, nav="gps", overrides={"navigation.horizontal_sigma_m": 1.0}),
        world=tiny_world,
    )
    assert sim.navigation_params == replace(navigation_params("gps"), horizontal_sigma_m=1.0)
    assert sim.navigation_dict()["preset"] is None  # no longer the preset
    with pytest.raises(InputError, match=r"navigation\.sigma: unknown parameter"):
        build_simulation(
            RunSpec(speed_mps=6.096, overrides={"navigation.sigma": 1.0}), world=tiny_world
        )
    with pytest.raises(ParameterError, match=r"NavigationParams\.vertical_sigma_m"):
        build_simulation(
            RunSpec(speed_mps=6.096, overrides={"navigation.vertical_sigma_m": -1}),
            world=tiny_world,
        )


def test_a_sweep_point_names_its_preset():
    row = run_point(
        {"scenario": "tiny", "speed_fts": 20, "seed": 0, "max_time": 10, "nav": "dgps"}, full=True
    )
    assert row["error"] == "" and row["nav"] == "dgps"
    assert row["result"]["navigation"]["preset"] == "dgps"
