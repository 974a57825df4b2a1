"""The compiled constructor of HeadingObjective builds the numpy constructor's arrays, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from numba_cache import second_process_cache_counts

import abc_env
from abc_env.agents.fields.geodesic import GeodesicField
from abc_env.agents.objective import heading as objective
from abc_env.agents.objective import setup_kernels as objective_kernels
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.world.view import WorldView

pytestmark = pytest.mark.skipif(
    objective_kernels.KERNELS is None,
    reason="the compiled constructor needs numba (the fast extra) and no ABC_ENV_NO_NUMBA",
)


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


def numpy_objective(monkeypatch, view: WorldView, **options) -> HeadingObjective:
    with monkeypatch.context() as patch:
        patch.setattr(objective, "KERNELS", None)
        patch.setattr(objective_kernels, "KERNELS", None)
        return HeadingObjective(view, **options)


def assert_same_bits(got, expected, name: str) -> None:
    if isinstance(expected, np.ndarray):
        assert isinstance(got, np.ndarray), name
        assert got.dtype == expected.dtype and got.shape == expected.shape, name
        assert got.tobytes() == expected.tobytes(), name  # signed zeros included
        assert got.flags.writeable == expected.flags.writeable, name
    else:
        assert type(got) is type(expected) and got == expected, name


def assert_identical(compiled: HeadingObjective, numpy: HeadingObjective, rng) -> None:
    names = [name for name in vars(numpy) if name not in ("view", "config", "_field")]
    assert sorted(names) == sorted(
        n for n in vars(compiled) if n not in ("view", "config", "_field")
    )
    for name in names:
        assert_same_bits(getattr(compiled, name), getattr(numpy, name), name)
    thetas = rng.uniform(-np.pi, np.pi, (40, compiled.dim))
    assert_same_bits(compiled.evaluate(thetas), numpy.evaluate(thetas), "evaluate")
    for got, expected in zip(compiled.terms(thetas).__dict__.values(),
                             numpy.terms(thetas).__dict__.values(), strict=True):  # fmt: skip
        assert_same_bits(got, expected, "terms")
    for got, expected in zip(compiled.robot_costs_and_violation(thetas),
                             numpy.robot_costs_and_violation(thetas), strict=True):  # fmt: skip
        assert_same_bits(got, expected, "robot_costs_and_violation")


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
def test_compiled_constructor_builds_the_numpy_arrays(seed, monkeypatch):
    view, options = case(seed)
    compiled = HeadingObjective(view, **options)
    numpy = numpy_objective(monkeypatch, view, **options)
    assert_identical(compiled, numpy, np.random.default_rng(seed))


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


def test_geodesic_and_bench_views(monkeypatch):
    rng = np.random.default_rng(7)
    scenario = abc_env.load_scenario("paper_o8")
    env = abc_env.parallel_env(scenario=scenario, n_robots=10)
    env.reset(seed=0)
    view = env.unwrapped.world_view()
    for options in ({}, {"goal_metric": "geodesic", "field_spacing": 8.0}):
        compiled = HeadingObjective(view, **options)
        assert_identical(compiled, numpy_objective(monkeypatch, view, **options), rng)


def test_views_of_other_dtypes_take_the_numpy_path(monkeypatch):
    view = random_view(3, 6, 2, 12.0)
    as_float32 = WorldView(**{**view.__dict__, "positions": view.positions.astype(np.float32)})
    rng = np.random.default_rng(0)
    assert_identical(HeadingObjective(as_float32), numpy_objective(monkeypatch, as_float32), rng)


def test_no_moving_robots(monkeypatch):
    view = random_view(1, 5, 5, 12.0)
    compiled = HeadingObjective(view)
    assert compiled.dim == 0
    assert_identical(compiled, numpy_objective(monkeypatch, view), np.random.default_rng(0))


def numpy_costs(monkeypatch, built: HeadingObjective, thetas: np.ndarray) -> np.ndarray:
    with monkeypatch.context() as patch:
        patch.setattr(objective, "EVALUATE", None)
        return built.evaluate(thetas)


def assert_robot_costs_same(monkeypatch, built: HeadingObjective, thetas, name: str) -> None:
    """robot_costs_and_violation, displacements and next_positions on both paths."""
    got = (*built.robot_costs_and_violation(thetas), *built.displacements(thetas),
           built.next_positions(thetas))  # fmt: skip
    with monkeypatch.context() as patch:
        patch.setattr(objective, "EVALUATE", None)
        expected = (*built.robot_costs_and_violation(thetas), *built.displacements(thetas),
                    built.next_positions(thetas))  # fmt: skip
    parts = ("robot costs", "robot violation", "dx", "dy", "next positions")
    for part, (a, b) in zip(parts, zip(got, expected, strict=True), strict=True):
        assert_same_bits(a, b, f"{name} {part}")


def candidates(built: HeadingObjective, rng, rows: int) -> np.ndarray:
    """Random headings, with goal-aligned and repeated columns (exact arrivals, ties)."""
    thetas = rng.uniform(-np.pi, np.pi, (rows, built.dim))
    to_goal = built.goals - built.starts
    aligned = rng.random(thetas.shape) < 0.2
    thetas[aligned] = np.broadcast_to(np.arctan2(to_goal[:, 1], to_goal[:, 0]), thetas.shape)[
        aligned
    ]
    return thetas.astype(np.float32).astype(np.float64) if rows % 2 else thetas


@pytest.mark.skipif(objective.EVALUATE is None, reason="the compiled evaluate is not in use")
@pytest.mark.parametrize("seed", range(24))
def test_compiled_evaluate_gives_the_numpy_costs(seed, monkeypatch):
    view, options = case(seed)
    rng = np.random.default_rng(seed)
    field = GeodesicField(view.scenario, spacing=8.0, goals=view.goals)  # the view's goals
    for metric, source in (("euclidean", None), ("geodesic", field)):
        built = HeadingObjective(view, goal_metric=metric, geodesic=source, **options)
        for rows in (1, 7, 50, 257):
            thetas = candidates(built, rng, rows)
            assert_same_bits(built.evaluate(thetas), numpy_costs(monkeypatch, built, thetas),
                             f"evaluate {metric} {rows}")  # fmt: skip
            assert_robot_costs_same(monkeypatch, built, thetas, f"{metric} {rows}")


@pytest.mark.skipif(objective.EVALUATE is None, reason="the compiled evaluate is not in use")
def test_compiled_evaluate_on_an_escape_field_and_long_rows(monkeypatch):
    # A robot reading its own field (agents.deadlock), and 150 robots close together:
    # teammate pairs and kept points past 128 per row (numpy's pairwise recursion).
    from abc_env.agents.planning.deadlock import EscapeField

    view = random_view(5, 12, 4, 12.0)
    base = GeodesicField(view.scenario, spacing=8.0, goals=view.goals)
    robot = int(view.moving[0])
    own = {robot: GeodesicField(view.scenario, spacing=8.0, goals=view.goals[robot : robot + 1],
                                discs=view.positions[view.arrived])}  # fmt: skip
    rng = np.random.default_rng(0)
    built = HeadingObjective(view, goal_metric="geodesic", geodesic=EscapeField(base, own))
    thetas = candidates(built, rng, 50)
    assert_same_bits(built.evaluate(thetas), numpy_costs(monkeypatch, built, thetas), "escape")
    assert_robot_costs_same(monkeypatch, built, thetas, "escape")
    crowd = random_view(11, 150, 20, 40.0)
    crowd = WorldView(**{**crowd.__dict__, "positions": crowd.positions * 0.2 + 30.0})
    built = HeadingObjective(crowd)
    assert len(built._team_i) > 128 and len(built._point_robot) > 128
    thetas = candidates(built, rng, 20)
    assert_same_bits(built.evaluate(thetas), numpy_costs(monkeypatch, built, thetas), "crowd")
    assert_robot_costs_same(monkeypatch, built, thetas, "crowd")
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
kernels = (evaluate_kernels.EVALUATE.costs, evaluate_kernels.EVALUATE.moves,
           evaluate_kernels.EVALUATE.robot_costs, evaluate_kernels.EVALUATE.displacements)
print(sum(sum(k.stats.cache_hits.values()) for k in kernels),
      sum(sum(k.stats.cache_misses.values()) for k in kernels))
"""


@pytest.mark.skipif(objective.EVALUATE is None, reason="the compiled evaluate is not in use")
def test_evaluate_kernels_are_loaded_from_numba_s_disk_cache_in_a_new_process():
    hits, misses, runs = second_process_cache_counts(_EVALUATE_CACHE_PROBE)
    assert hits == 4 and misses == 0, runs
