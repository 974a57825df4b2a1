import math

import numpy as np
import pytest
from scipy import stats

from abc_env import Scenario, metrics


def two_robot_runs():
    """Robot 0 walks a 10 x 10 square back to its start; robot 1 an L of legs 3 and 4."""
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], dtype=float)
    ell = np.array([[50, 50], [53, 50], [53, 54], [53, 54], [53, 54]], dtype=float)
    return np.stack([square, ell], axis=1)  # (5, 2, 2)


def test_path_lengths_of_a_square_and_an_l():
    assert metrics.path_lengths(two_robot_runs()) == pytest.approx([40.0, 7.0])


def test_path_length_of_a_diagonal_polyline_and_of_standing_still():
    trajectory = np.array([[[0.0, 0.0]], [[3.0, 4.0]], [[3.0, 4.0]], [[6.0, 8.0]]])
    assert metrics.path_lengths(trajectory) == pytest.approx([10.0])
    assert metrics.path_lengths(trajectory[:1]) == pytest.approx([0.0])


def test_apt_atpt_atpd_over_two_runs():
    lengths = np.array([[40.0, 7.0], [44.0, 9.0]])  # (k=2 runs, n=2 robots)
    ideal = np.array([38.0, 5.0])
    assert metrics.apt(lengths) == pytest.approx([42.0, 8.0])
    assert metrics.atpt(lengths) == pytest.approx(50.0)
    assert metrics.atpd(lengths, ideal) == pytest.approx(4.0 + 3.0)
    # |APT - ideal| is taken after averaging, so a robot below ideal is not cancelled
    assert metrics.atpd(lengths, np.array([46.0, 5.0])) == pytest.approx(4.0 + 3.0)


def test_utd_holds_zero_for_arrived_robots():
    trajectory = two_robot_runs()
    goals = np.array([[0.0, 0.0], [53.0, 55.0]])
    arrived = np.zeros((5, 2), dtype=bool)
    arrived[4, 0] = True
    curve = metrics.utd(trajectory, goals, arrived)
    # robot 0: 0, 10, sqrt(200), 10, (arrived) 0; robot 1: sqrt(9+25), 5, 1, 1, 1
    expected = [0 + math.sqrt(34), 10 + 5, math.sqrt(200) + 1, 10 + 1, 0 + 1]
    assert curve == pytest.approx(expected)
    # without flags robot 0 at its start counts its (zero) distance anyway
    assert metrics.utd(trajectory, goals)[0] == pytest.approx(math.sqrt(34))


def test_autd_pads_finished_runs_with_their_last_value():
    curves = [np.array([10.0, 4.0, 0.0]), np.array([20.0, 10.0, 6.0, 2.0, 1.0])]
    assert metrics.autd(curves) == pytest.approx([15.0, 7.0, 3.0, 1.0, 0.5])
    assert metrics.autd(curves, length=2) == pytest.approx([15.0, 7.0])
    with pytest.raises(ValueError, match="at least one"):
        metrics.autd([])


def test_steps_to_goal_and_arrival_steps():
    arrived = np.array([[0, 0], [0, 0], [1, 0], [1, 0], [1, 1], [1, 1]], dtype=bool)
    assert metrics.steps_to_goal(arrived) == 4
    assert metrics.arrival_steps(arrived).tolist() == [2, 4]
    assert metrics.steps_to_goal(arrived[:4]) is None
    assert metrics.arrival_steps(arrived[:4]).tolist() == [2, -1]


def test_e_rms_matches_its_definition():
    assert metrics.e_rms([10.0, 13.0, 9.0], [10.0, 10.0, 10.0]) == pytest.approx(
        math.sqrt((0 + 9 + 1) / 3)
    )
    assert metrics.e_rms([1.0, 2.0], [1.0, 2.0]) == 0.0


def test_min_clearances_by_kind():
    scenario = Scenario(
        width=100.0,
        height=100.0,
        starts=[[20.0, 20.0], [80.0, 80.0]],
        goals=[[20.0, 80.0], [80.0, 20.0]],
        obstacles=([[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]],),
        robot_radius=5.0,
    )
    trajectory = np.array(
        [
            [[20.0, 20.0], [80.0, 80.0]],
            [[30.0, 50.0], [44.0, 70.0]],  # 10 from the square's left edge; 10 above its top
            [[8.0, 50.0], [20.0, 50.0]],  # 8 from the left wall; robots 12 apart
        ]
    )
    gaps = metrics.min_clearances(trajectory, scenario)
    assert gaps["obstacle"] == pytest.approx(10.0 - 5.0)
    assert gaps["wall"] == pytest.approx(8.0 - 5.0)
    assert gaps["robot"] == pytest.approx(12.0 - 10.0)
    assert gaps["any"] == pytest.approx(2.0)


def test_mean_confidence_interval_is_the_student_t_interval():
    sample = np.array([3.0, 5.0, 4.0, 8.0, 6.0])
    mean, low, high = metrics.mean_confidence_interval(sample)
    ref_low, ref_high = stats.t.interval(0.95, 4, loc=sample.mean(), scale=stats.sem(sample))
    assert (mean, low, high) == pytest.approx((5.2, ref_low, ref_high))
    assert metrics.mean_confidence_interval([2.0, 2.0, 2.0]) == (2.0, 2.0, 2.0)
    single = metrics.mean_confidence_interval([7.0])
    assert single[0] == 7.0
    assert math.isnan(single[1])
    assert math.isnan(single[2])


def test_ideal_path_lengths_straight_and_around_an_obstacle():
    scenario = Scenario(
        width=100.0,
        height=100.0,
        starts=[[20.0, 70.0], [10.0, 10.0]],
        goals=[[70.0, 20.0], [90.0, 20.0]],
        obstacles=([[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]],),
        robot_radius=5.0,
    )
    arc = 2 * math.pi - math.acos(-12 / 13) - 2 * math.acos(5 / math.sqrt(1300))
    expected = [2 * math.sqrt(1275) + 5 * arc, math.hypot(80.0, 10.0)]
    assert metrics.ideal_path_lengths(scenario) == pytest.approx(expected, rel=1e-12)
