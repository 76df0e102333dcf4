"""``search.straights = "mapping"``: a search path flown fast between its corners."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

from .flat_town import flat_town
from .search_track import SearchTrack

# One long hall, as a city block is: 90 m of wall between corners.
HALL = flat_town("hall", (120.0, 60.0), [((60.0, 30.0), (90.0, 12.0), 8.0)])


@pytest.fixture(scope="module")
def flights(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("hall") / "hall.toml"
    path.write_text(HALL)
    out = {}
    for straights in ("loop", "mapping"):
        spec = RunSpec(scenario=str(path), seed=0, fugitive="none", max_time_s=600)
        sim = build_simulation(spec.with_overrides({"search.straights": straights}))
        track = SearchTrack()
        sim.observers.append(track)
        out[straights] = (sim.run().to_dict(), track.path(), sim)
    return out


def test_the_search_is_shorter_and_the_mapping_the_same(flights):
    (fast, _, _), (paper, _, _) = flights["mapping"], flights["loop"]
    assert fast["outcome"] == paper["outcome"] == "LOITER"
    assert fast["mapping_time_s"] == paper["mapping_time_s"]
    search = {k: r["mission_time_s"] - r["mapping_time_s"] for k, (r, _, _) in flights.items()}
    assert search["mapping"] < 0.9 * search["loop"], search
    assert fast["parameters"]["agent"]["search"]["straights"] == "mapping"


def test_faster_than_the_loop_speed_on_the_straights_and_never_far_off_the_path(flights):
    _, track, sim = flights["mapping"]
    dt = sim.config.dt_s
    speed = np.linalg.norm(np.diff(track, axis=0), axis=1) / dt
    speed = speed[speed < 20.0]  # (a jump between two searches is not a speed)
    assert speed.max() > 5.5 > 4.0  # 20 ft/s is 6.1 m/s; the loop's cap 4 m/s
    # Every point of the hall came within the surrender radius (15 m) of the track:
    # the corners were not cut so wide that a part of the building went unsearched.
    xs, ys = np.meshgrid(np.linspace(15.5, 104.5, 90), np.linspace(24.5, 35.5, 12))
    cells = np.column_stack([xs.ravel(), ys.ravel()])
    d = np.min(np.linalg.norm(cells[:, None, :] - track[None, ::5, :], axis=2), axis=1)
    assert d.max() < 15.0
