"""Claim (s8): the whole mission with the best combination of options against the paper's."""

import pytest

from swarmsearch.experiments.report.claims import NOT_MEASURED
from swarmsearch.experiments.report.mission_claims import claim_whole_mission, combination
from swarmsearch.paper import FT_M

from .sweeps import analyse, write_csv

COLUMNS = [
    "key", "scenario", "strategy", "aircraft", "speed_mps", "speed_fts", "sensor", "network",
    "seed", "search", "search_while_mapping", "fugitive", "outcome", "stop_reason",
    "mapping_time_s", "mission_time_s", "found_time_s", "error",
]  # fmt: skip


def rows(combos, *, seeds=4, buildings=5, found=True):
    """``combos``: (strategy, search, early) -> scale of the paper's find times."""
    out = []
    for (strategy, search, early), scale in combos.items():
        for seed in range(seeds):
            for b in range(buildings):
                t = (100.0 + 30.0 * b + 7.0 * seed) * scale * (1 + 0.01 * ((seed + b) % 3))
                out.append({
                    "key": f"{strategy}-{search}-{early}-{seed}-{b}", "scenario": "mckenna",
                    "strategy": strategy, "aircraft": 2, "speed_mps": repr(20 * FT_M),
                    "speed_fts": 20, "sensor": "laser", "network": "ethernet-11mbps",
                    "seed": seed, "search": search, "search_while_mapping": str(early).lower(),
                    "fugitive": b, "outcome": "CORRAL" if found else "TIMEOUT",
                    "stop_reason": "mission_complete", "mapping_time_s": 80.0,
                    "mission_time_s": repr(t + 0.1),
                    "found_time_s": repr(t) if found else "", "error": "",
                })  # fmt: skip
    return out


def judge(tmp_path, table):
    return claim_whole_mission(analyse(write_csv(tmp_path, table, COLUMNS)))


PAPER = ("voronoi", "greedy", False)  # (the search path: the paper's loop, unnamed)


@pytest.mark.parametrize("scale, verdict", [(0.6, "shown"), (0.8, "not shown"), (0.69, "shown")])
def test_the_best_combination_is_judged_against_the_target(tmp_path, scale, verdict):
    c = judge(tmp_path, rows({PAPER: 1.0, ("partition", "allocated", True): scale,
                              ("voronoi", "greedy", True): 0.9}))  # fmt: skip
    assert c.verdict == verdict
    assert "best partition/allocated+early" in c.evidence
    assert f"{1 - scale:+.1%}" in c.evidence


def test_without_the_papers_rules_or_any_option_it_is_not_measured(tmp_path):
    assert judge(tmp_path / "a", rows({("partition", "allocated", True): 0.5})).verdict == (
        NOT_MEASURED
    )
    assert judge(tmp_path / "b", rows({PAPER: 1.0})).verdict == NOT_MEASURED
    # Runs without a building for the fugitive (drawn from the seed) do not count.
    table = [dict(r, fugitive="seed") for r in rows({PAPER: 1.0, ("sweep", "greedy", False): 0.5})]
    assert judge(tmp_path / "c", table).verdict == NOT_MEASURED


def test_runs_that_did_not_find_him_are_named(tmp_path):
    table = rows({PAPER: 1.0}) + rows({("sweep", "allocated", False): 0.5}, found=False)
    c = judge(tmp_path, table)
    assert "20 runs did not find him" in c.evidence


def test_the_combination_of_a_run_defaults_to_the_papers_search():
    an_row = type("R", (), {"strategy": "sweep", "param": lambda self, k: None})()
    assert combination(an_row) == ("sweep", "greedy", False, "rectangle")


def test_the_search_path_is_an_option_of_the_combination(tmp_path):
    cols = [*COLUMNS, "search.loop"]
    table = [dict(r, **{"search.loop": ""}) for r in rows({PAPER: 1.0})]
    cover = rows({("voronoi", "greedy", True): 0.6})
    table += [dict(r, key=r["key"] + "-c", **{"search.loop": "cover"}) for r in cover]
    table += [
        dict(r, **{"search.loop": "rectangle"}) for r in rows({("voronoi", "greedy", True): 0.9})
    ]
    c = claim_whole_mission(analyse(write_csv(tmp_path, table, cols)))
    assert c.verdict == "shown"
    assert "best voronoi/greedy+early+cover: saving +40.0%" in c.evidence
