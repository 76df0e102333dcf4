"""The vision demo end to end at a small scale, through its command."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from swarmsearch.cli import vision
from swarmsearch.experiments.vision_demo import (
    VisionDemoConfig,
    compare_height_maps,
    oval_path,
    run_vision_demo,
)

KEYS = {
    "features_initialised": int,
    "features_converged": int,
    "outliers_rejected": int,
    "position_error_m_median": float,
    "position_error_m_p95": float,
    "nees_mean": float,
    "obstacle_in_map": bool,
    "min_clearance_m": float,
}


def _parse(argv):
    ap = argparse.ArgumentParser(prog="swarmsearch")
    vision.add_parser(ap.add_subparsers(dest="command"))
    return ap.parse_args(argv)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("vision")
    code = vision.run(
        _parse(["vision-demo", "--small", "--out", str(out), "--seed", "3", "--quiet"])
    )
    return code, out


def test_the_demo_writes_its_figures_and_measures(small_run):
    code, out = small_run
    assert code == 0
    for name in ("vision_path.png", "vision_map.png", "vision_depth.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    doc = json.loads((out / "vision.json").read_text())
    for key, kind in KEYS.items():
        assert isinstance(doc[key], kind), (key, doc[key])
    assert doc["seed"] == 3
    assert doc["features_converged"] > 100
    assert doc["features_initialised"] >= doc["features_converged"]
    # What must hold (measured on the full demo; the small one must agree roughly).
    assert doc["position_error_m_median"] < 3.048 / 2
    assert 1.5 < doc["nees_mean"] < 6.0
    assert doc["obstacle_in_map"] is True
    assert doc["max_altitude_m"] > doc["obstacle_height_m"]  # the aircraft climbed over it
    assert doc["min_clearance_m"] > 3.0


def test_the_demo_is_deterministic():
    cfg = VisionDemoConfig.small(laps=0.15)
    a = run_vision_demo(cfg, seed=1, record_depths=False).summary()
    b = run_vision_demo(cfg, seed=1, record_depths=False).summary()
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b


def test_bad_arguments_are_refused():
    with pytest.raises(SystemExit):
        _parse(["vision-demo", "--seed", "-1"])
    with pytest.raises(SystemExit):
        _parse(["vision-demo", "--outlier-share", "1.5"])
    with pytest.raises(ValueError, match="laps"):
        VisionDemoConfig(laps=0.0)
    with pytest.raises(ValueError, match="seed"):
        run_vision_demo(VisionDemoConfig.small(), seed=-2)


def test_the_oval_is_closed_and_evenly_spaced():
    cfg = VisionDemoConfig()
    p = oval_path(cfg, spacing_m=0.5)
    steps = np.linalg.norm(np.diff(np.vstack([p, p[:1]]), axis=0), axis=1)
    assert len(p) == round(cfg.perimeter_m / 0.5)
    assert np.allclose(steps, steps.mean(), rtol=1e-3)
    assert steps.mean() == pytest.approx(cfg.perimeter_m / len(p), rel=1e-4)  # chords on the turns
    # Counterclockwise: positive signed area.
    x, y = p[:, 0], p[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(
        cfg.leg_length_m * 2 * cfg.turn_radius_m + math.pi * cfg.turn_radius_m**2, rel=1e-3
    )


def test_a_map_compared_with_itself_does_not_differ():
    r = run_vision_demo(VisionDemoConfig.small(laps=0.1), seed=0, record_depths=False)
    d = compare_height_maps(r.height_map, r.height_map)
    assert d["mean_abs_diff_m"] == 0.0 and d["tall_jaccard"] == 1.0
    assert d["cells_a"] == d["cells_b"] == d["cells_both"] > 0
