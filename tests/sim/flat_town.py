"""A scenario file of box buildings on flat ground, written for a test (metres, ENU)."""

from __future__ import annotations

from collections.abc import Sequence

Box = tuple[tuple[float, float], tuple[float, float], float]
"""A building: centre (x, y), size (along x, along y) and height, m."""

SEARCH_OPTIONS = {
    "search.loop": "cover",
    "search.straights": "mapping",
    "search.approach": "mapping",
    "guidance.give_way_m": 45.72,
}
"""The search options of the city runs (docs/city.md): a cover flown fast between its
corners and to its start, waiting aircraft giving way."""


def flat_town(
    name: str,
    area_max: tuple[float, float],
    buildings: Sequence[Box],
    starts: Sequence[tuple[float, float]] = ((-20.0, -20.0),),
) -> str:
    """The TOML of a town over ``[0, area_max]`` with ``buildings`` on ground at 0 m, a
    0.5 m truth raster, the fugitive in building 0 (15 m surrender radius) and one laser
    aircraft per start (x, y) at 75 ft, heading north-east."""
    lines = [
        f'name = "{name}"',
        'units = "m"',
        "[area]",
        "min = [0.0, 0.0]",
        f"max = [{area_max[0]!r}, {area_max[1]!r}]",
        "[terrain]",
        "resolution = 0.5",
        "margin = 70.0",
        "ground = 0.0",
    ]
    for (cx, cy), (sx, sy), h in buildings:
        lines += ["[[buildings]]", f"center = [{cx!r}, {cy!r}]", f"size = [{sx!r}, {sy!r}]",
                  f"height = {h!r}"]  # fmt: skip
    lines += ["[fugitive]", "building = 0", "radius = 15.0"]
    for x, y in starts:
        lines += ["[[aircraft]]", f"start = [{x!r}, {y!r}, 22.86]", "heading_deg = 45.0",
                  'sensor = "laser"']  # fmt: skip
    return "\n".join(lines) + "\n"
