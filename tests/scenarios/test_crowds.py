"""The crowd scenes: valid, symmetric, and every goal reachable."""

import numpy as np
import pytest

from abc_env.metrics import ideal_path_lengths
from abc_env.scenarios.crowds import antipodal_circle, group_swap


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
    np.testing.assert_allclose(
        scenario.starts + scenario.goals, np.tile(2 * centre, (scenario.n_robots, 1))
    )
    ideal = ideal_path_lengths(scenario)
    straight = np.linalg.norm(scenario.goals - scenario.starts, axis=1)
    assert np.isfinite(ideal).all()
    assert (ideal > straight + 1e-6).any()  # the blocks stand on some diagonals


def test_bad_crowd_sizes_name_the_field():
    with pytest.raises(ValueError, match="n_robots: an antipodal circle needs >= 2"):
        antipodal_circle(1)
    with pytest.raises(ValueError, match="spacing: must be >= 3"):
        group_swap(2, spacing=2.0)
