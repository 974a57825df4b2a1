"""The shared geometry of moving discs and headings (abc_env.world.geometry)."""

import numpy as np

from abc_env.world import geometry


def test_swept_distance_matches_dense_time_sampling():
    rng = np.random.default_rng(0)
    gap = rng.normal(0.0, 20.0, size=(600, 2))
    move = rng.normal(0.0, 15.0, size=(600, 2))
    move[:50] = 0.0  # robots with no relative motion
    move[50:100] = -gap[50:100] * rng.uniform(0.2, 1.5, size=(50, 1))  # head-on passes
    t = np.linspace(0.0, 1.0, 5001)
    path = gap[:, None, :] + t[None, :, None] * move[:, None, :]  # (N, T, 2)
    brute = np.linalg.norm(path, axis=-1).min(axis=1)
    exact = geometry.swept_distance(gap[:, 0], gap[:, 1], move[:, 0], move[:, 1])
    # The exact minimum is never above a sampled one, and within the sampling error.
    speed = np.linalg.norm(move, axis=1)
    assert np.all(exact <= brute + 1e-12)
    assert np.all(brute - exact <= speed * (0.5 / 5000) + 1e-9)
    # Crossing through each other reaches 0 (up to rounding).
    crossing = np.flatnonzero(
        np.linalg.norm(move[50:100], axis=1) >= np.linalg.norm(gap[50:100], axis=1)
    )
    assert np.all(exact[50 + crossing] < 1e-9)


def test_swept_violation_is_the_shortfall_from_reach():
    gap_x, gap_y = np.array([20.0, 20.0, 20.0]), np.zeros(3)
    move_x, move_y = np.array([0.0, -10.0, -30.0]), np.zeros(3)
    violation = geometry.swept_violation(gap_x, gap_y, move_x, move_y, 12.1)
    np.testing.assert_allclose(violation, [0.0, 2.1, 12.1])


def test_wrap_angle_and_turn_order():
    angles = np.array([-np.pi, np.pi, 3 * np.pi / 2, -7.0, 0.25])
    wrapped = geometry.wrap_angle(angles)
    assert np.all((wrapped >= -np.pi) & (wrapped < np.pi))
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), atol=1e-12)
    d = 2 * np.pi / 6
    np.testing.assert_allclose(geometry.turn_offsets(6), [0, d, -d, 2 * d, -2 * d, 3 * d])
    np.testing.assert_allclose(geometry.turn_offsets(5), [0, d * 1.2, -d * 1.2, d * 2.4, -d * 2.4])
