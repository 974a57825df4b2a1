"""The geodesic fields: the compiled solver, mask and reader against numpy/scipy oracles.

Tolerance of the oracle comparisons: 1e-9 world units on the residuals (the fields are
sums of at most a few thousand link weights of a few units each; the compiled solver
and scipy add the same float64 weights along the same shortest paths, and agree
exactly here), none on the boolean masks.
"""

import numpy as np
import pytest
from field_oracles import numpy_blocked, numpy_residual, scipy_residual_grids
from numba_cache import second_process_cache_counts

import abc_env
from abc_env.agents.fields.dijkstra import compiled_fields
from abc_env.agents.fields.geodesic import GeodesicField
from abc_env.scenarios.random_maps import random_scenario


@pytest.mark.parametrize("neighbours", [16, 32])
def test_the_fields_are_scipy_s(neighbours):
    scenario = random_scenario(12, 6, 3, width=400, height=300)
    compiled = GeodesicField(scenario, spacing=3.0, neighbours=neighbours)
    assert compiled.solver == "compiled"
    np.testing.assert_allclose(
        compiled.residual_grids, scipy_residual_grids(compiled), rtol=0, atol=1e-9
    )


def test_compiled_fields_settled_again_with_more_bucket_room_are_identical(monkeypatch):
    # Two entries per bucket overflow at once: every goal is settled again with twice
    # the room, several times over, and must give the scipy fields all the same.
    from functools import partial

    from abc_env.agents.fields import geodesic

    scenario = random_scenario(6, 4, 4, width=400, height=300)
    reference = GeodesicField(scenario, spacing=3.0)
    monkeypatch.setattr(geodesic, "compiled_fields", partial(compiled_fields, capacity=2))
    retried = GeodesicField(scenario, spacing=3.0)
    np.testing.assert_array_equal(retried.residual_grids, reference.residual_grids)
    np.testing.assert_allclose(
        retried.residual_grids, scipy_residual_grids(retried), rtol=0, atol=1e-9
    )
    monkeypatch.setattr(geodesic, "compiled_fields", partial(compiled_fields, capacity=0))
    with pytest.raises(ValueError, match="capacity"):
        GeodesicField(scenario, spacing=3.0)


def test_compiled_field_handles_a_walled_off_goal():
    # Four walls close a box around robot 0's goal: the outside cannot reach it and
    # gets the finite "far" length in both solvers.
    walls = (
        [[100.0, 100.0], [220.0, 100.0], [220.0, 110.0], [100.0, 110.0]],
        [[100.0, 210.0], [220.0, 210.0], [220.0, 220.0], [100.0, 220.0]],
        [[100.0, 110.0], [110.0, 110.0], [110.0, 210.0], [100.0, 210.0]],
        [[210.0, 110.0], [220.0, 110.0], [220.0, 210.0], [210.0, 210.0]],
    )
    scenario = abc_env.Scenario(
        width=320.0, height=320.0, starts=[[160.0, 160.0], [40.0, 40.0]],
        goals=[[160.0, 170.0], [280.0, 300.0]], obstacles=walls, name="walled",
    )  # fmt: skip
    compiled = GeodesicField(scenario, spacing=4.0)
    np.testing.assert_allclose(
        compiled.residual_grids, scipy_residual_grids(compiled), rtol=0, atol=1e-9
    )
    assert np.isfinite(compiled.residual_grids).all()
    assert compiled.distance(np.array([[20.0, 20.0]]), 0)[0] > 1000.0  # walled off: far


_CACHE_PROBE = """
import abc_env
from abc_env.agents.fields.dijkstra import _fields
from abc_env.agents.fields.geodesic import GeodesicField
GeodesicField(abc_env.load_scenario("paper_o2"), spacing=8.0)
print(sum(_fields.stats.cache_hits.values()),
      sum(_fields.stats.cache_misses.values()))
"""


def test_compiled_solver_is_loaded_from_numba_s_disk_cache_in_a_new_process():
    # The first release's kernel was a closure over another dispatcher, which numba
    # cannot key in its disk cache: every process recompiled it (~2 s). The second of
    # two fresh processes must load it from the cache.
    hits, misses, runs = second_process_cache_counts(_CACHE_PROBE)
    assert (hits, misses) == (1, 0), runs


def _blocked_by_scan(scenario, xs, ys):
    # The first release's mask: every node tested against every grown bounding box.
    from abc_env.world import geometry

    a = scenario.robot_radius
    xmin, ymin, xmax, ymax = scenario.bounds
    gx, gy = np.meshgrid(xs, ys)
    nodes = np.stack([gx.ravel(), gy.ravel()], axis=1)
    x, y = nodes[:, 0], nodes[:, 1]
    blocked = (x < xmin + a) | (x > xmax - a) | (y < ymin + a) | (y > ymax - a)
    for polygon in scenario.obstacles:
        lo, hi = polygon.min(axis=0) - a, polygon.max(axis=0) + a
        near = np.flatnonzero(np.all((nodes >= lo) & (nodes <= hi), axis=1))
        blocked[near] |= geometry.point_polygon_distance(nodes[near], polygon) < a
    return blocked.reshape(gy.shape)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("spacing", [2.0, 3.0, 4.5])
def test_windowed_blocked_mask_equals_a_scan_of_every_node(seed, spacing):
    from abc_env.agents.planning.deadlock import parked_field

    scenario = random_scenario(40, 8, seed, width=640, height=480)
    field = GeodesicField(scenario, spacing=spacing)
    assert field.blocked.any()
    np.testing.assert_array_equal(field.blocked, _blocked_by_scan(scenario, field.xs, field.ys))
    # an escape field: a 16-gon per parked robot, some touching the walls' margin
    parked = np.concatenate([scenario.goals[1:], [[3.0, 3.0], [637.0, 240.0]]])
    escape = parked_field(scenario, 0, parked, spacing)
    one = scenario.replace(starts=scenario.goals[:1], goals=scenario.goals[:1],
                           speed=scenario.speeds[0])  # fmt: skip
    angles = 2.0 * np.pi * np.arange(16) / 16
    disc = scenario.robot_radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    one = one.replace(obstacles=(*scenario.obstacles, *(c + disc for c in parked)))
    np.testing.assert_array_equal(escape.blocked, _blocked_by_scan(one, escape.xs, escape.ys))


@pytest.mark.parametrize("spacing", [1.0, 2.0, 3.0])
def test_the_blocked_mask_is_the_numpy_oracle_s(spacing):
    from abc_env.agents.fields import geodesic

    scenario = abc_env.load_scenario("paper_o8")  # concave obstacles
    rng = np.random.default_rng(7)
    # grid-aligned polygons a robot radius from nodes (ties of the ``< a`` test), random
    # triangles, 16-gons as the escape fields' parked robots, one outside the grid
    squares = [np.array([[x, y], [x + 6, y], [x + 6, y + 6], [x, y + 6]], float)
               for x, y in rng.integers(0, 90, size=(6, 2)) * 6]  # fmt: skip
    triangles = list(rng.uniform(0, scenario.width, size=(20, 3, 2)))
    discs = [c + geodesic.disc_polygon(scenario) for c in rng.uniform(0, 500, size=(20, 2))]
    outside = [np.array([[-50.0, -50.0], [-40.0, -50.0], [-45.0, -40.0]])]
    polygons = (*scenario.obstacles, *squares, *triangles, *discs, *outside)
    field = GeodesicField(scenario, spacing=spacing)
    compiled = GeodesicField._blocked(scenario, polygons, field.xs, field.ys)
    reference = numpy_blocked(scenario, polygons, field.xs, field.ys)
    assert reference.any() and not reference.all()
    np.testing.assert_array_equal(compiled, reference)


def test_the_residual_reads_are_the_numpy_oracle_s():
    scenario = random_scenario(12, 6, 3, width=400, height=300)
    compiled = GeodesicField(scenario, spacing=3.0)
    rng = np.random.default_rng(0)
    robots = np.array([3, 0, 7, 7, 11])
    origins = rng.uniform([-20.0, -20.0], [420.0, 320.0], size=(5, 2))  # some off the grid
    # strided (P, D) displacements, as the objective passes them (complex .real/.imag)
    moves = rng.normal(scale=15.0, size=(40, 5)) + 1j * rng.normal(scale=15.0, size=(40, 5))
    lookup = compiled.for_robots(robots, scenario.goals[robots], origins)
    reads = [
        lookup.residual(moves.real, moves.imag),
        numpy_residual(lookup, moves.real, moves.imag),
    ]
    np.testing.assert_allclose(reads[0], reads[1], rtol=0, atol=1e-9)
    assert reads[0].shape == (40, 5) and np.isfinite(reads[0]).all()


def test_goals_and_discs_are_validated():
    scenario = random_scenario(12, 6, 3, width=400, height=300)
    with pytest.raises(ValueError, match="goals"):
        GeodesicField(scenario, spacing=8.0, goals=np.zeros((0, 2)))
    with pytest.raises(ValueError, match="goals"):
        GeodesicField(scenario, spacing=8.0, goals=[1.0, 2.0])
    with pytest.raises(ValueError, match="discs"):
        GeodesicField(scenario, spacing=8.0, discs=[[np.nan, 3.0]])
    one = GeodesicField(scenario, spacing=8.0, goals=scenario.goals[2:3], discs=np.zeros((0, 2)))
    every = GeodesicField(scenario, spacing=8.0)
    np.testing.assert_array_equal(one.residual_grids[0], every.residual_grids[2])


@pytest.mark.parametrize("capacity", [None, 3])
def test_a_lazy_field_reads_what_the_eager_field_holds(capacity, monkeypatch):
    # Reads that reach ever farther from the goal, so the run pauses and goes on many
    # times (and, with a room of 3 entries a bucket, starts again with more room).
    from functools import partial

    from abc_env.agents.fields import dijkstra as field_kernel
    from abc_env.agents.planning import deadlock

    if capacity is not None:
        monkeypatch.setattr(deadlock, "GoalRun", partial(field_kernel.GoalRun, capacity=capacity))
    scenario = random_scenario(30, 8, 3, width=640, height=480)
    parked = scenario.goals[1:20]
    lazy = deadlock.parked_field(scenario, 0, parked, 3.0)
    eager = GeodesicField(scenario, spacing=3.0, goals=scenario.goals[:1], discs=parked)
    assert isinstance(lazy, deadlock.LazyGoalField)
    np.testing.assert_array_equal(lazy.blocked, eager.blocked)
    rng = np.random.default_rng(0)
    goal = scenario.goals[:1]
    settled = []
    for reach in (5.0, 30.0, 120.0, 400.0, 900.0):
        origins = goal + rng.uniform(-reach, reach, (1, 2))
        dx, dy = rng.uniform(-20, 20, (2, 40, 1))
        read = lazy.for_robots(np.zeros(1, np.int64), goal, origins).residual(dx, dy)
        expected = eager.for_robots(np.zeros(1, np.int64), goal, origins).residual(dx, dy)
        np.testing.assert_array_equal(read, expected)
        settled.append(lazy.run.settled)
    assert settled[0] < settled[-1] < eager.blocked.size  # paused, then went on
    np.testing.assert_array_equal(lazy.residual_grids, eager.residual_grids)
    np.testing.assert_array_equal(
        lazy.distance(scenario.starts, 0), eager.distance(scenario.starts, 0)
    )


def test_a_lazy_field_reads_a_walled_off_node_as_the_eager_field():
    from abc_env.agents.planning.deadlock import LazyGoalField

    wall = np.array([[100.0, 0.0], [110.0, 0.0], [110.0, 300.0], [100.0, 300.0]])
    scenario = abc_env.Scenario(starts=[[50.0, 150.0]], goals=[[50.0, 150.0]],
                                obstacles=(wall,), width=400.0, height=300.0)  # fmt: skip
    lazy = LazyGoalField(scenario, spacing=4.0)
    eager = GeodesicField(scenario, spacing=4.0)
    far_side = np.array([[300.0, 150.0]])
    read = lazy.distance(far_side, 0)
    assert read[0] > 1000.0 and lazy.run.settled < eager.blocked.size
    np.testing.assert_array_equal(read, eager.distance(far_side, 0))
    with pytest.raises(ValueError, match="exactly one goal"):
        LazyGoalField(random_scenario(3, 2, 0, width=400, height=300), spacing=8.0)
