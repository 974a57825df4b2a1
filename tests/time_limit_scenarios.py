"""Scenarios shared by the time-limit tests (test_conventions and the MARL wrapper tests)."""

from abc_env import Scenario

K = 4  # robot_0 is exactly speed * K from its goal: it arrives on step K


def last_step_arrival(max_steps=K):
    """robot_0 is exactly speed * K from its goal (arrives on step K); robot_1 never arrives."""
    return Scenario(
        width=200.0,
        height=120.0,
        starts=[[20.0, 30.0], [20.0, 90.0]],
        goals=[[20.0 + 12.0 * K, 30.0], [180.0, 90.0]],
        speed=12.0,
        max_steps=max_steps,
    )
