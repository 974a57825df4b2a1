import numpy as np
import pytest

import abc_env
from abc_env.scenarios.crossing import CROSSING_LAYOUTS, crossing_scenario
from abc_env.scenarios.random_maps import random_scenario
from abc_env.train.envs.curriculum import Curriculum


@pytest.mark.parametrize("layout", CROSSING_LAYOUTS)
def test_crossing_scenarios_are_valid_seeded_and_playable(layout):
    first = crossing_scenario(layout, 10, 6, seed=11)
    again = crossing_scenario(layout, 10, 6, seed=11)
    other = crossing_scenario(layout, 10, 6, seed=12)
    assert np.array_equal(first.starts, again.starts) and np.array_equal(first.goals, again.goals)
    assert not np.array_equal(first.starts, other.starts)
    assert len(first.obstacles) == 6 and first.name == f"{layout}_n10_o6_s11"
    env = abc_env.parallel_env(scenario=first)
    env.reset(seed=0)  # the env validates the placements again


def test_antipodal_paths_cross_the_centre_and_swaps_change_sides():
    scenario = crossing_scenario("antipodal", 8, 0, seed=4)
    centre = np.array([scenario.width, scenario.height]) / 2
    start_angle = np.arctan2(*(scenario.starts - centre).T[::-1])
    goal_angle = np.arctan2(*(scenario.goals - centre).T[::-1])
    turn = np.abs(np.angle(np.exp(1j * (goal_angle - start_angle))))
    assert np.all(turn > np.pi * (1 - 2 * 0.25 / 8) - 1e-9)  # within the jitter of opposite
    swap = crossing_scenario("swap", 8, 4, seed=4)
    left = swap.starts[:, 0] < swap.width / 2
    assert 0 < left.sum() < 8
    assert np.all((swap.goals[:, 0] < swap.width / 2) != left)


def test_crossing_scenario_rejects_bad_input():
    with pytest.raises(ValueError, match="layout"):
        crossing_scenario("spiral", 4, 0, seed=0)
    with pytest.raises(ValueError, match="n_robots"):
        crossing_scenario("swap", 0, 0, seed=0)
    with pytest.raises(ValueError, match="n_robots: could not place"):
        crossing_scenario("antipodal", 400, 0, seed=0)


def test_curriculum_crossing_share():
    with pytest.raises(ValueError, match="crossing_share"):
        Curriculum(crossing_share=1.5)
    names = [Curriculum(crossing_share=1.0)(np.random.default_rng(s), 1.0).name for s in range(20)]
    assert {name.split("_")[0] for name in names} == set(CROSSING_LAYOUTS)
    # share 0 draws from the generator exactly as the curriculum did before the option
    curriculum, rng = Curriculum(), np.random.default_rng(5)
    drawn = curriculum(rng, 0.0)
    rng = np.random.default_rng(5)
    n, k = int(rng.integers(2, 5)), int(rng.integers(0, 4))
    expected = random_scenario(n, k, curriculum.seed_offset + int(rng.integers(2**30)))
    assert drawn.name == expected.name and np.array_equal(drawn.goals, expected.goals)
