"""The compiled prioritized choice against its numpy reference: the same headings bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba_cache import second_process_cache_counts
from prioritized_oracle import numpy_choice

import abc_env
from abc_env.agents import arithmetic
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.agents.planning.warm_start import prioritized_headings
from abc_env.world.view import WorldView

SCAN = 64
SCENARIO = abc_env.load_scenario("paper_o8", n_robots=10)  # its obstacles and bounds


def random_view(
    rng: np.random.Generator, n_robots: int, crowded: bool, side: float = 50.0
) -> WorldView:
    """n robots anywhere (inside obstacles too); crowded: all within a ``side`` square, the
    first and last on one spot (every heading of the last violates: the least-depth pick)."""
    if crowded:
        positions = rng.uniform(300.0, 300.0 + side, (n_robots, 2))
        positions[-1] = positions[0]
    else:
        positions = rng.uniform([10.0, 10.0], [630.0, 470.0], (n_robots, 2))
    goals = rng.uniform([10.0, 10.0], [630.0, 470.0], (n_robots, 2))
    goals[0] = positions[0] + [3.0, 4.0]  # within a step: a shorter step length
    arrived = rng.random(n_robots) < 0.1
    arrived[[0, 1, -1]] = False
    return WorldView(
        positions=positions, goals=goals, arrived=arrived, radius=6.0,
        speeds=rng.uniform(8.0, 16.0, n_robots), obstacles=SCENARIO.obstacles,
        bounds=SCENARIO.bounds, step=0, agents=tuple(f"robot_{i}" for i in range(n_robots)),
        scenario=SCENARIO,
    )  # fmt: skip


def warm_start_scan(objective: HeadingObjective) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The planners' warm-start inputs: (SCAN, D) headings, own costs, static violations."""
    to_goal = objective.goals - objective.starts
    direct = np.arctan2(to_goal[:, 1], to_goal[:, 0])
    headings = direct[None, :] + 2.0 * np.pi * np.arange(SCAN)[:, None] / SCAN
    own, static = objective.robot_costs_and_violation(headings)
    return headings, own, static


def near_predecessors(objective: HeadingObjective) -> np.ndarray:
    """(D,) how many earlier robots each robot's choice must avoid."""
    gaps = objective.starts[:, None, :] - objective.starts[None, :, :]
    s, reach = objective.step_lengths, 2.0 * objective.radius + objective.margin
    near = np.hypot(gaps[..., 0], gaps[..., 1]) <= s[:, None] + s[None, :] + reach
    return np.tril(near, k=-1).sum(axis=1)


def both_paths(monkeypatch, *args) -> tuple[np.ndarray, np.ndarray]:
    """The compiled choice and the numpy reference's (``monkeypatch`` unused)."""
    return prioritized_headings(*args), numpy_choice(*args)


def assert_same(compiled: np.ndarray, numpy: np.ndarray) -> None:
    assert compiled.dtype == numpy.dtype == np.float64
    assert np.array_equal(compiled, numpy), np.flatnonzero(compiled != numpy)


@pytest.mark.parametrize("n_robots", [2, 5, 10, 30, 100])
@pytest.mark.parametrize("crowded", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_the_warm_start_choice_is_the_same_on_both_paths(n_robots, crowded, seed, monkeypatch):
    rng = np.random.default_rng(1000 * n_robots + 10 * seed + crowded)
    objective = HeadingObjective(random_view(rng, n_robots, crowded))
    headings, own, static = warm_start_scan(objective)
    compiled, numpy = both_paths(monkeypatch, objective, headings, own, static)
    assert_same(compiled, numpy)
    if crowded and n_robots >= 30:  # rows of 9+ violations: numpy's 8-lane summation
        assert near_predecessors(objective).max() >= 9


@pytest.mark.parametrize("seed", range(6))
def test_ties_infinities_and_infeasible_columns_choose_alike(seed, monkeypatch):
    # Scores from {0, 1, 2} (ties everywhere), some infinite, one NaN, a whole column
    # infinite (argmin returns row 0 even if infeasible); static violations forced
    # positive on whole columns (no feasible candidate: the least violation).
    rng = np.random.default_rng(seed)
    objective = HeadingObjective(random_view(rng, 40, crowded=seed % 2 == 0))
    headings, _, static = warm_start_scan(objective)
    scores = rng.integers(0, 3, headings.shape).astype(np.float64)
    scores[rng.random(scores.shape) < 0.1] = np.inf
    scores[:, 3] = np.inf
    scores[5, 4] = np.nan
    static = static.copy()
    static[:, 6:9] += rng.uniform(0.1, 1.0, (SCAN, 3))
    static[:, 9] = 1.0  # equal violations: the first
    compiled, numpy = both_paths(monkeypatch, objective, headings, scores, static)
    assert_same(compiled, numpy)


def test_the_greedy_preference_read_only_and_broadcast_chooses_alike(monkeypatch):
    objective = HeadingObjective(random_view(np.random.default_rng(7), 25, crowded=True))
    headings = np.random.default_rng(8).uniform(-np.pi, np.pi, (36, objective.dim))
    preference = np.broadcast_to(np.arange(36, dtype=np.float64)[:, None], headings.shape)
    compiled, numpy = both_paths(monkeypatch, objective, headings, preference)
    assert_same(compiled, numpy)


def test_more_than_128_near_predecessors_chooses_alike(monkeypatch):
    # Numpy's pairwise summation splits rows longer than 128: robot 150 sums 149 terms.
    objective = HeadingObjective(random_view(np.random.default_rng(3), 150, True, side=20.0))
    assert near_predecessors(objective).max() > 128
    headings, own, static = warm_start_scan(objective)
    compiled, numpy = both_paths(monkeypatch, objective, headings, own, static)
    assert_same(compiled, numpy)


def test_the_summation_is_numpy_s_pairwise_sum():
    # Terms spanning 16 orders of magnitude make the order of additions visible: the
    # plain left-to-right sum differs from numpy's for some lengths, the kernel's never.
    rng = np.random.default_rng(0)
    plain_differs = 0
    for n in range(1, 301):
        rows = rng.uniform(0.0, 1.0, (16, n)) * 10.0 ** rng.uniform(-8.0, 8.0, (16, n))
        expected = rows.sum(axis=1)
        for row, total in zip(rows, expected, strict=True):
            got = 0.0 + arithmetic.pairwise_sum(row, 0, n)
            assert got == total, (n, got, total)
            plain_differs += sum(row.tolist()) != total
        flat = rows.ravel()  # an offset start, as the recursion uses
        assert 0.0 + arithmetic.pairwise_sum(flat, n, n) == expected[1]
    assert plain_differs > 0


def test_the_kernel_s_hypot_is_numpy_s():
    import numba

    @numba.njit
    def hypots(x, y):
        out = np.empty_like(x)
        for k in range(len(x)):
            out[k] = math.hypot(x[k], y[k])
        return out

    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 1.0, 20000) * 10.0 ** rng.uniform(-3.0, 4.0, 20000)
    y = rng.normal(0.0, 1.0, 20000) * 10.0 ** rng.uniform(-3.0, 4.0, 20000)
    assert np.array_equal(hypots(x, y), np.hypot(x, y))


def test_bad_shapes_are_refused():
    objective = HeadingObjective(random_view(np.random.default_rng(0), 5, crowded=False))
    headings, own, static = warm_start_scan(objective)
    with pytest.raises(ValueError, match="static: expected the shape"):
        prioritized_headings(objective, headings, own, static[:-1])
    with pytest.raises(ValueError, match="candidates: expected at least one"):
        prioritized_headings(objective, headings[:0], own[:0], static[:0])
    with pytest.raises(ValueError, match="scores: expected the shape"):
        prioritized_headings(objective, headings, own[:, :-1], static)


_CACHE_PROBE = """
import numpy as np
import abc_env
from abc_env.agents.planning import warm_start as prioritized
from abc_env.agents.objective.heading import HeadingObjective
env = abc_env.parallel_env(scenario=abc_env.load_scenario("paper_o8", n_robots=10))
env.reset(seed=0)
objective = HeadingObjective(env.unwrapped.world_view())
headings = np.zeros((64, objective.dim)) + np.linspace(0.0, 6.0, 64)[:, None]
own, static = objective.robot_costs_and_violation(headings)
prioritized.prioritized_headings(objective, headings, own, static)
stats = prioritized._KERNEL.stats
print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
"""


def test_the_kernel_is_loaded_from_numba_s_disk_cache_in_a_new_process():
    hits, misses, runs = second_process_cache_counts(_CACHE_PROBE)
    assert hits >= 1 and misses == 0, runs
