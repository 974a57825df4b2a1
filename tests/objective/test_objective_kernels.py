"""The compiled objective (constructor and scores) against the numpy oracle of oracles.py.

Tolerance: index arrays, counts and flags must be equal; float arrays and scores agree
to ``rtol=1e-12`` (and ``atol=1e-9`` world units for values near 0): the oracle sums
in other orders in places (a population's terms, a robot's kept points), so the two
may differ by a few ulps; in the planners' range (costs up to ~1e9 with the penalty)
that is far below any difference a comparison of candidates could see.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba_cache import second_process_cache_counts
from oracles import NumpyObjective

import abc_env
from abc_env.agents.fields.geodesic import GeodesicField
from abc_env.agents.objective import setup_kernels as objective_kernels
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.world.view import WorldView

RTOL, ATOL = 1e-12, 1e-9


def random_view(seed: int, n_robots: int, parked: int, speed: float) -> WorldView:
    """Robots anywhere (near vertices, on walls, inside obstacles), some parked or at goal."""
    rng = np.random.default_rng(seed)
    scenario = abc_env.random_scenario(4, 6, seed % 5)
    xmin, ymin, xmax, ymax = scenario.bounds
    positions = rng.uniform([xmin, ymin], [xmax, ymax], (n_robots, 2))
    vertices = np.concatenate(scenario.obstacles)
    near = rng.random(n_robots) < 0.4
    picked = vertices[rng.integers(len(vertices), size=near.sum())]
    positions[near] = picked + rng.normal(scale=4.0, size=picked.shape)
    positions[rng.random(n_robots) < 0.1, 0] = xmin  # on the left wall
    positions[rng.random(n_robots) < 0.1] = picked[:1] if len(picked) else positions[:1]
    goals = rng.uniform([xmin, ymin], [xmax, ymax], (n_robots, 2))
    at_goal = rng.random(n_robots) < 0.1  # s = 0: the point block's 1 / inf
    goals[at_goal] = positions[at_goal]
    arrived = np.zeros(n_robots, dtype=bool)
    arrived[rng.choice(n_robots, size=parked, replace=False)] = True
    speeds = rng.uniform(0.5, speed, n_robots)
    return WorldView(
        positions=positions, goals=goals, arrived=arrived, radius=scenario.robot_radius,
        speeds=speeds, obstacles=scenario.obstacles, bounds=scenario.bounds, step=0,
        agents=tuple(f"robot_{i}" for i in range(n_robots)), scenario=scenario,
    )  # fmt: skip


def assert_close(got, expected, name: str) -> None:
    if isinstance(expected, np.ndarray):
        assert isinstance(got, np.ndarray), name
        assert got.shape == expected.shape, name
        if expected.dtype.kind in "biu":
            assert got.dtype.kind == expected.dtype.kind, name
            np.testing.assert_array_equal(got, expected, err_msg=name)
        else:
            np.testing.assert_allclose(got, expected, rtol=RTOL, atol=ATOL, err_msg=name)
    else:
        assert bool(got) == bool(expected) if isinstance(expected, bool) else got == expected


ARRAY_NAMES = (
    "moving", "starts", "goals", "step_lengths", "_to_goal", "_edge_robot", "_edge_w",
    "_edge_e", "_edge_ce", "_edge_offset", "_edge_starts", "_has_discs", "_has_points",
    "_point_robot", "_point_w", "_point_cw", "_point_threshold", "_point_starts",
    "_cross_robot", "_cross_wx", "_cross_wy", "_cross_ex", "_cross_ey", "_cross_we",
    "_team_i", "_team_j", "_team_g",
)  # fmt: skip


def assert_matches_the_oracle(compiled: HeadingObjective, oracle: NumpyObjective, rng) -> None:
    for name in ARRAY_NAMES:
        assert_close(getattr(compiled, name), getattr(oracle, name), name)
    thetas = rng.uniform(-np.pi, np.pi, (40, compiled.dim))
    assert_scores_match(compiled, oracle, thetas, "random")


def assert_scores_match(compiled, oracle, thetas, name: str) -> None:
    """evaluate, terms, robot_costs_and_violation, displacements, next_positions."""
    assert_close(compiled.evaluate(thetas), oracle.evaluate(thetas), f"{name} evaluate")
    for field, got, expected in zip(("goal", "team", "obstacle", "violation", "infeasible"),
                                    compiled.terms(thetas).__dict__.values(),
                                    oracle.terms(thetas).__dict__.values(), strict=True):  # fmt: skip
        assert_close(got, expected, f"{name} terms.{field}")
    got = (*compiled.robot_costs_and_violation(thetas), *compiled.displacements(thetas),
           compiled.next_positions(thetas), compiled.static_violation(thetas))  # fmt: skip
    expected = (*oracle.robot_costs_and_violation(thetas), *oracle.displacements(thetas),
                oracle.next_positions(thetas), oracle.robot_costs_and_violation(thetas)[1])  # fmt: skip
    parts = ("robot costs", "robot violation", "dx", "dy", "next positions", "static")
    for part, (a, b) in zip(parts, zip(got, expected, strict=True), strict=True):
        assert_close(a, b, f"{name} {part}")


def case(seed: int) -> tuple[WorldView, dict]:
    """The view and objective options of one random case: 1-100 robots, parked or not."""
    rng = np.random.default_rng(100 + seed)
    n_robots = [1, 2, 5, 10, 30, 100][seed % 6]
    parked = 0 if seed % 3 == 0 else int(rng.integers(0, n_robots))
    speed = [12.0, 40.0][seed % 2]  # 40: steps longer than 2r, the crossing test
    options = {
        "obstacle_range": [40.0, np.inf, 10.0][seed % 3],
        "margin": [0.1, 0.0][seed % 4 // 3],
    }
    return random_view(seed, n_robots, parked, speed), options


@pytest.mark.parametrize("seed", range(24))
def test_the_constructor_builds_the_oracle_s_arrays(seed):
    view, options = case(seed)
    compiled = HeadingObjective(view, **options)
    oracle = NumpyObjective(view, **options)
    assert_matches_the_oracle(compiled, oracle, np.random.default_rng(seed))


def test_the_cases_reach_every_block():
    # Crossing edges, parked discs, kept points and teammate pairs all occur above.
    seen = {"cross": 0, "discs": 0, "points": 0, "team": 0}
    for seed in range(24):
        view, options = case(seed)
        built = HeadingObjective(view, **options)
        seen["cross"] += len(built._cross_robot) > 0
        seen["discs"] += built._has_discs
        seen["points"] += built._has_points
        seen["team"] += len(built._team_i) > 0
    assert min(seen.values()) >= 3, seen


def test_geodesic_and_bench_views():
    rng = np.random.default_rng(7)
    scenario = abc_env.load_scenario("paper_o8")
    env = abc_env.parallel_env(scenario=scenario, n_robots=10)
    env.reset(seed=0)
    view = env.unwrapped.world_view()
    for options in ({}, {"goal_metric": "geodesic", "field_spacing": 8.0}):
        compiled = HeadingObjective(view, **options)
        assert_matches_the_oracle(compiled, NumpyObjective(view, **options), rng)


def test_views_of_other_dtypes_are_read_as_float64():
    view = random_view(3, 6, 2, 12.0)
    as_float32 = WorldView(**{**view.__dict__, "positions": view.positions.astype(np.float32)})
    rng = np.random.default_rng(0)
    assert_matches_the_oracle(HeadingObjective(as_float32), NumpyObjective(as_float32), rng)


def test_no_moving_robots():
    view = random_view(1, 5, 5, 12.0)
    compiled = HeadingObjective(view)
    assert compiled.dim == 0
    assert_matches_the_oracle(compiled, NumpyObjective(view), np.random.default_rng(0))


def candidates(built: HeadingObjective, rng, rows: int) -> np.ndarray:
    """Random headings, with goal-aligned and repeated columns (exact arrivals, ties)."""
    thetas = rng.uniform(-np.pi, np.pi, (rows, built.dim))
    to_goal = built.goals - built.starts
    aligned = rng.random(thetas.shape) < 0.2
    thetas[aligned] = np.broadcast_to(np.arctan2(to_goal[:, 1], to_goal[:, 0]), thetas.shape)[
        aligned
    ]
    return thetas.astype(np.float32).astype(np.float64) if rows % 2 else thetas


@pytest.mark.parametrize("seed", range(24))
def test_the_scores_are_the_oracle_s(seed):
    view, options = case(seed)
    rng = np.random.default_rng(seed)
    field = GeodesicField(view.scenario, spacing=8.0, goals=view.goals)  # the view's goals
    for metric, source in (("euclidean", None), ("geodesic", field)):
        built = HeadingObjective(view, goal_metric=metric, geodesic=source, **options)
        oracle = NumpyObjective(view, goal_metric=metric, geodesic=source, **options)
        for rows in (1, 7, 50, 257):
            assert_scores_match(built, oracle, candidates(built, rng, rows), f"{metric} {rows}")


def test_the_scores_on_an_escape_field_and_long_rows_are_the_oracle_s():
    # A robot reading its own field (agents.deadlock), and 150 robots close together:
    # teammate pairs and kept points past 128 per row (the pairwise sums' recursion).
    from abc_env.agents.planning.deadlock import EscapeField

    view = random_view(5, 12, 4, 12.0)
    base = GeodesicField(view.scenario, spacing=8.0, goals=view.goals)
    robot = int(view.moving[0])
    own = {robot: GeodesicField(view.scenario, spacing=8.0, goals=view.goals[robot : robot + 1],
                                discs=view.positions[view.arrived])}  # fmt: skip
    rng = np.random.default_rng(0)
    escape = EscapeField(base, own)
    built = HeadingObjective(view, goal_metric="geodesic", geodesic=escape)
    oracle = NumpyObjective(view, goal_metric="geodesic", geodesic=escape)
    assert_scores_match(built, oracle, candidates(built, rng, 50), "escape")
    crowd = random_view(11, 150, 20, 40.0)
    crowd = WorldView(**{**crowd.__dict__, "positions": crowd.positions * 0.2 + 30.0})
    built = HeadingObjective(crowd)
    assert len(built._team_i) > 128 and len(built._point_robot) > 128
    assert_scores_match(built, NumpyObjective(crowd), candidates(built, rng, 20), "crowd")
    assert np.diff(built._point_starts).max() > 8  # a robot's points summed past a block


_CACHE_PROBE = """
import abc_env
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.agents.objective.setup_kernels import KERNELS
env = abc_env.parallel_env(scenario="paper_o8", n_robots=10)
env.reset(seed=0)
HeadingObjective(env.unwrapped.world_view())
print(sum(sum(k.stats.cache_hits.values()) for k in KERNELS),
      sum(sum(k.stats.cache_misses.values()) for k in KERNELS))
"""


def test_kernels_are_loaded_from_numba_s_disk_cache_in_a_new_process():
    hits, misses, runs = second_process_cache_counts(_CACHE_PROBE)
    assert hits == len(objective_kernels.KERNELS) and misses == 0, runs


_EVALUATE_CACHE_PROBE = """
import numpy as np
import abc_env
from abc_env.agents.objective import evaluate_kernels
from abc_env.agents.objective.heading import HeadingObjective
env = abc_env.parallel_env(scenario="paper_o8", n_robots=10)
env.reset(seed=0)
built = HeadingObjective(env.unwrapped.world_view())
built.evaluate(np.zeros((4, 10)))
built.robot_costs_and_violation(np.zeros((4, 10)))
built.displacements(np.zeros((4, 10)))
built.terms(np.zeros((4, 10)))
kernels = (evaluate_kernels.EVALUATE.costs, evaluate_kernels.EVALUATE.moves,
           evaluate_kernels.EVALUATE.robot_costs, evaluate_kernels.EVALUATE.displacements,
           evaluate_kernels.EVALUATE.terms)
print(sum(sum(k.stats.cache_hits.values()) for k in kernels),
      sum(sum(k.stats.cache_misses.values()) for k in kernels))
"""


def test_evaluate_kernels_are_loaded_from_numba_s_disk_cache_in_a_new_process():
    hits, misses, runs = second_process_cache_counts(_EVALUATE_CACHE_PROBE)
    assert hits == 5 and misses == 0, runs
