"""The crowd scenes: valid, symmetric, and every goal reachable."""

import numpy as np
import pytest

import abc_env
from abc_env.metrics import ideal_path_lengths
from abc_env.scenarios import crowds
from abc_env.scenarios.crowds import antipodal_circle, group_swap
from abc_env.scenarios.files import load_scenario


@pytest.mark.parametrize("n", [2, 16, 100])
def test_an_antipodal_circle_sends_each_robot_across_the_centre(n):
    scenario = antipodal_circle(n)
    centre = np.array([scenario.width, scenario.height]) / 2
    np.testing.assert_allclose(
        scenario.starts + scenario.goals, np.tile(2 * centre, (n, 1)), atol=1e-5
    )
    assert scenario.n_robots == n and not scenario.obstacles
    ideal = ideal_path_lengths(scenario)
    np.testing.assert_allclose(ideal, ideal[0], rtol=1e-6)  # every path a diameter (rounded)


@pytest.mark.parametrize("group", [1, 3, 5])
def test_group_swap_crosses_corners_past_four_blocks(group):
    scenario = group_swap(group)
    assert scenario.n_robots == 4 * group * group and len(scenario.obstacles) == 4
    centre = np.array([scenario.width, scenario.height]) / 2
    moves = (scenario.goals - scenario.starts).reshape(4, group * group, 2)
    np.testing.assert_allclose(moves, np.repeat(moves[:, :1], group * group, axis=1))
    np.testing.assert_allclose(moves.sum(axis=0), 0.0, atol=1e-9)  # to the opposite corner
    reflected = group_swap(group, assignment="reflect")
    np.testing.assert_allclose(
        reflected.starts + reflected.goals, np.tile(2 * centre, (scenario.n_robots, 1))
    )
    assert sorted(map(tuple, reflected.goals)) == sorted(map(tuple, scenario.goals))
    nearest = np.argmin(np.linalg.norm(scenario.starts - centre, axis=1))
    assert np.linalg.norm(scenario.goals[nearest] - centre) == pytest.approx(
        np.linalg.norm(scenario.goals - centre, axis=1).max()
    )  # the group's leader takes the deepest goal
    ideal = ideal_path_lengths(scenario)
    straight = np.linalg.norm(scenario.goals - scenario.starts, axis=1)
    assert np.isfinite(ideal).all()
    assert (ideal > straight + 1e-6).any()  # the blocks stand on some diagonals


def test_bad_crowd_sizes_name_the_field():
    with pytest.raises(ValueError, match="n_robots: an antipodal circle needs >= 2"):
        antipodal_circle(1)
    with pytest.raises(ValueError, match="spacing: must be >= 3"):
        group_swap(2, spacing=2.0)


@pytest.mark.parametrize("make", [crowds.corridor_swap, crowds.doorway])
@pytest.mark.parametrize("n", [2, 7, 8, 20])
def test_two_groups_trade_places_by_one_translation(make, n):
    scenario = make(n)
    assert scenario.n_robots == n
    moves = scenario.goals - scenario.starts
    left = (n + 1) // 2
    shift = moves[0, 0]
    assert shift > 0
    np.testing.assert_allclose(moves[:left], np.tile([shift, 0.0], (left, 1)))
    np.testing.assert_allclose(moves[left:], np.tile([-shift, 0.0], (n - left, 1)))
    np.testing.assert_allclose(scenario.starts[left:], scenario.goals[: n - left])  # a swap
    assert np.isfinite(ideal_path_lengths(scenario)).all()


def test_the_doorway_is_the_only_way_across():
    scenario = crowds.doorway(12)
    straight = np.linalg.norm(scenario.goals - scenario.starts, axis=1)
    ideal = ideal_path_lengths(scenario)
    low, high = (scenario.obstacles[0][:, 1].max(), scenario.obstacles[1][:, 1].min())
    a = scenario.robot_radius
    assert high - low == pytest.approx(6 * a)
    outside = (scenario.starts[:, 1] < low + a) | (scenario.starts[:, 1] > high - a)
    assert outside.sum() >= 4
    assert (ideal[outside] > straight[outside] + 1e-6).all()  # who starts beside a panel detours


def test_a_dense_crossing_is_as_dense_as_asked_and_seeded():
    first, again = crowds.dense_crossing(32, 3), crowds.dense_crossing(32, 3, density=0.05)
    assert first == again and first != crowds.dense_crossing(32, 4)
    area = 32 * np.pi * first.robot_radius**2
    assert area / (first.width * first.height) == pytest.approx(0.05)
    far = np.linalg.norm(first.goals - first.starts, axis=1)
    assert (far >= first.width / 2 - 1e-9).all()


@pytest.mark.parametrize(
    ("name", "robots"),
    [("circle_n24", 24), ("blocks_36", 36), ("corridor_n9", 9), ("doorway_n20", 20),
     ("dense_n16_s2", 16)],
)  # fmt: skip
def test_a_crowd_scene_is_a_built_in_name_everywhere(name, robots):
    scenario = load_scenario(name)
    assert scenario.name == name and scenario.n_robots == robots
    env = abc_env.parallel_env(scenario=name)
    env.reset(seed=0)
    assert env.num_agents == robots
    assert env.unwrapped.scenario == scenario


def test_a_crowd_name_of_an_impossible_size_names_the_scenario():
    with pytest.raises(ValueError, match="scenario: blocks_30: a group swap has 4 g"):
        load_scenario("blocks_30")
    with pytest.raises(ValueError, match="scenario: circle_n1: n_robots"):
        load_scenario("circle_n1")
    with pytest.raises(ValueError, match=r"a crowd scene \(circle_n\{N\}"):
        load_scenario("circle_64")


def test_bad_group_scene_options_name_the_field():
    with pytest.raises(ValueError, match="corridor_width: must be >= 6"):
        crowds.corridor_swap(8, corridor_width=4.0)
    with pytest.raises(ValueError, match="door: must be > 2"):
        crowds.doorway(8, door=2.0)
    with pytest.raises(ValueError, match="density: must be in"):
        crowds.dense_crossing(8, 0, density=0.5)
    with pytest.raises(ValueError, match="n_robots: a doorway needs >= 2"):
        crowds.doorway(1)
