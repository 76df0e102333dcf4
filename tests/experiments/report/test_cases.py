"""A case parameter crossed with the seeds (the fugitive in each building in turn).

The whole-mission study puts him in each of the 15 buildings for every seed: the
report must pool those runs per seed (one replicate a seed), not draw a condition, a
table row and a claim per building.
"""

import numpy as np
import pytest

from swarmsearch.experiments.report import write_report
from swarmsearch.experiments.report.claims import claim_detection
from swarmsearch.experiments.report.stats import t_interval
from swarmsearch.experiments.report.strategy_claims import evaluate_strategy_claims

from .sweeps import analyse, write_csv
from .test_mission_claims import COLUMNS, rows

EXTRA = ["recall", "precision"]


def table(*, buildings=5, seeds=4, early_found=()):
    """Two mapping strategies, the paper's and partition (both with the paper's search),
    him in each building.

    Mapping times differ per building (an early search changes them); ``early_found``:
    (seed, building) pairs of the partition's runs that found him while mapping (no
    mapping time, no detection)."""
    out = rows({("voronoi", "greedy", False): 1.0, ("partition", "greedy", False): 0.7},
               seeds=seeds, buildings=buildings)  # fmt: skip
    for r in out:
        scale = 0.8 if r["strategy"] == "partition" else 1.0
        r["mapping_time_s"] = repr(scale * (80.0 + 3.0 * r["seed"] + 2.0 * r["fugitive"]))
        r["recall"] = r["precision"] = 1.0
        if r["strategy"] == "partition" and (r["seed"], r["fugitive"]) in early_found:
            r["mapping_time_s"] = r["recall"] = r["precision"] = ""
    return out


def test_the_building_is_a_replicate_not_a_condition(tmp_path):
    an = analyse(write_csv(tmp_path, table(), COLUMNS + EXTRA))
    # Two conditions (the combinations), not ten (combination x building).
    assert len(an.conditions) == 2
    assert all("fugitive" not in dict(c[4]) for c in an.conditions)
    s = an.series[(next(c for c in an.conditions if c[1] == "voronoi"), 2)]
    point = s.points[20.0]
    assert len(point.runs) == 20 and point.count("mapping_time_s") == 20
    # One value a seed: the mean over its five buildings.
    t = point.values("mapping_time_s")
    want = [np.mean([80.0 + 3.0 * seed + 2.0 * b for b in range(5)]) for seed in range(4)]
    assert t == pytest.approx(want)
    # The figures' points and the fits take the same per-seed values.
    v, y = s.xy("mapping_time_s")
    assert list(v) == [20.0] * 4 and y == pytest.approx(want)


def test_the_interval_is_over_the_seeds_not_the_runs(tmp_path):
    an = analyse(write_csv(tmp_path, table(), COLUMNS + EXTRA))
    point = an.series[(an.conditions[0], 2)].points[20.0]
    m, h = t_interval(point.values("found_time_s"))
    by_seed = {}
    for r in point.runs:
        by_seed.setdefault(r.seed, []).append(r.get("found_time_s"))
    # Every seed flies every building: the buildings are the design (him equally likely
    # in each), the seeds the random sample, so the interval is over 4 seed means, not
    # over 20 runs as if they were independent draws.
    want_m, want_h = t_interval(np.array([np.mean(v) for v in by_seed.values()]))
    _, h_runs = t_interval(np.array([r.get("found_time_s") for r in point.runs]))
    assert (m, h) == pytest.approx((want_m, want_h))
    assert h != pytest.approx(h_runs, rel=0.2)


def test_the_strategy_claim_pairs_the_seeds_means(tmp_path):
    an = analyse(write_csv(tmp_path, table(), COLUMNS + EXTRA))
    claims, _ = evaluate_strategy_claims(an)
    c = next(c for c in claims if c.name.startswith("(s1)"))
    # Partition maps in 0.8 of the paper's time in every run: a 20 % saving, one
    # context (not one a building), over 4 seeds.
    assert c.evidence.count("against voronoi") == 1
    assert "+20.0%" in c.evidence and "over 4 seeds" in c.evidence


def test_runs_that_found_him_while_mapping_are_not_detection_failures(tmp_path):
    folder = write_csv(tmp_path, table(early_found={(0, 1), (2, 3)}), COLUMNS + EXTRA)
    c = claim_detection(analyse(folder))
    assert c.verdict == "shown"
    assert "38 of 38 runs perfect" in c.evidence
    assert "2 found him while mapping" in c.evidence
    text = write_report(folder, n_boot=50).read_text()
    assert "2 run(s) found the fugitive before mapping was over" in text
    assert "never finished mapping" not in text
    assert "Cases crossed with the seeds: fugitive (5 values)" in text
    # A run with neither a mapping time nor a find time did not finish mapping.
    rows_ = table()
    rows_[0]["mapping_time_s"] = rows_[0]["found_time_s"] = rows_[0]["recall"] = ""
    folder = write_csv(tmp_path / "b", rows_, COLUMNS + EXTRA)
    assert claim_detection(analyse(folder)).verdict == "not shown"
    assert "1 run(s) never finished mapping" in write_report(folder, n_boot=50).read_text()


def test_a_fugitive_that_is_not_a_building_stays_part_of_the_condition(tmp_path):
    t = table(buildings=1)
    for r in t:
        r["fugitive"] = "random" if r["strategy"] == "partition" else "none"
    an = analyse(write_csv(tmp_path, t, COLUMNS + EXTRA))
    assert {dict(c[4]).get("fugitive") for c in an.conditions} == {"random", "none"}
