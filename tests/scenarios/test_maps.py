"""The built-in maps: paper_o* calibrated to the paper's scale, long_o* the first release's."""

from __future__ import annotations

import hashlib
import json
import sys
from importlib import resources

import numpy as np
import pytest

import abc_env
from abc_env.metrics import ideal_path_lengths

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

OBSTACLE_COUNTS = (2, 4, 5, 6, 8, 10)
PAPER_MAPS = [f"paper_o{count}" for count in OBSTACLE_COUNTS]
LONG_MAPS = [f"long_o{count}" for count in OBSTACLE_COUNTS]
BAND = (165.0, 175.0)  # ideal path per robot implied by the paper's ATPT, world units
BAND_TOLERANCE = {"paper_o2": 0.095}  # docs/maps.md: one long crossing forces this
DEFAULT_TOLERANCE = 0.075

# sha256 of each first-release paper_oN.toml's table without its name (json, sorted keys)
FIRST_RELEASE = {
    2: "9d63691b850ecb52", 4: "8edf3f13a41aea18", 5: "6988232ed5eda1a3",
    6: "4bdaf12539f0e6cd", 8: "f17a7733b00eb22a", 10: "e1078c508882015f",
}  # fmt: skip


def test_builtin_names_list_both_families():
    assert set(PAPER_MAPS + LONG_MAPS) == set(abc_env.BUILTIN_SCENARIOS)


def test_paper_o4_longest_six_robot_path_is_the_papers_33_steps():
    ideal = ideal_path_lengths(abc_env.load_scenario("paper_o4"))
    assert 350.0 <= ideal[:6].max() <= 400.0


def test_paper_o2_longest_path_exceeds_paper_o4s():
    o2 = ideal_path_lengths(abc_env.load_scenario("paper_o2"))[:6].max()
    o4 = ideal_path_lengths(abc_env.load_scenario("paper_o4"))[:6].max()
    assert o2 > o4 + 12.0  # at least one more step at speed 12


@pytest.mark.parametrize("name", PAPER_MAPS)
def test_ideal_totals_follow_the_papers_band(name):
    ideal = ideal_path_lengths(abc_env.load_scenario(name))
    tolerance = BAND_TOLERANCE.get(name, DEFAULT_TOLERANCE)
    for n_robots in range(2, 11):
        total = ideal[:n_robots].sum()
        assert (1 - tolerance) * BAND[0] * n_robots <= total, (name, n_robots, total)
        assert total <= (1 + tolerance) * BAND[1] * n_robots, (name, n_robots, total)
    assert BAND[0] * 10 <= ideal.sum() <= BAND[1] * 10  # all ten robots: inside the band


def _segment_point_distance(start, goal, point):
    direction = goal - start
    t = np.clip(np.dot(point - start, direction) / np.dot(direction, direction), 0.0, 1.0)
    return float(np.linalg.norm(start + t * direction - point))


@pytest.mark.parametrize("name", PAPER_MAPS)
def test_straight_paths_cross_in_the_centre_and_meet_obstacles(name):
    import shapely

    scenario = abc_env.load_scenario(name)
    centre = np.array([scenario.width / 2, scenario.height / 2])
    for start, goal in zip(scenario.starts, scenario.goals, strict=True):
        assert _segment_point_distance(start, goal, centre) <= 15.0
    polygons = [shapely.Polygon(p) for p in scenario.obstacles]
    blocked = 0
    for start, goal in zip(scenario.starts, scenario.goals, strict=True):
        line = shapely.LineString([start, goal])
        blocked += min(p.distance(line) for p in polygons) < scenario.robot_radius
    assert blocked >= 6
    ideal = ideal_path_lengths(scenario)
    straight = np.linalg.norm(scenario.goals - scenario.starts, axis=1)
    assert np.sum(ideal > straight + 1.0) >= 6  # the obstacles bend several ideal paths


@pytest.mark.parametrize("name", PAPER_MAPS[2:])
def test_paper_maps_keep_the_u_off_the_straight_paths(name):
    """On a straight path the U traps the paper's one-step Euclidean objective (docs/maps.md)."""
    import shapely

    scenario = abc_env.load_scenario(name)
    (u_shape,) = [shapely.Polygon(p) for p in scenario.obstacles if len(p) == 8]  # the U
    for start, goal in zip(scenario.starts, scenario.goals, strict=True):
        assert u_shape.distance(shapely.LineString([start, goal])) > 4 * scenario.robot_radius


@pytest.mark.parametrize("count", OBSTACLE_COUNTS)
def test_long_maps_are_the_first_release_maps(count):
    text = resources.files("abc_env").joinpath("maps", f"long_o{count}.toml").read_text()
    table = tomllib.loads(text)
    assert table.pop("name") == f"long_o{count}"
    digest = hashlib.sha256(json.dumps(table, sort_keys=True).encode()).hexdigest()
    assert digest[:16] == FIRST_RELEASE[count]
    ideal = ideal_path_lengths(abc_env.load_scenario(f"long_o{count}"))
    assert ideal[:6].max() > 680.0  # ~3.7x the paper's scale, as the first release
