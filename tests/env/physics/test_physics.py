import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import abc_env
from abc_env import Scenario
from abc_env.world import geometry
from abc_env.world.physics import PHYSICS, PhysicsWorld


def overlaps(world, scenario):
    """Deepest overlaps after a step: (robot-obstacle, robot-robot, outside the world)."""
    p, a = world.positions, scenario.robot_radius
    obstacle = max(
        [a - geometry.point_polygon_distance(p, poly).min() for poly in scenario.obstacles],
        default=-np.inf,
    )
    gaps = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p)) * 1e9
    robot = 2 * a - gaps.min() if len(p) > 1 else -np.inf
    outside = max(
        a - p[:, 0].min(),
        a - p[:, 1].min(),
        p[:, 0].max() - (scenario.width - a),
        p[:, 1].max() - (scenario.height - a),
    )
    return obstacle, robot, outside


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    map_seed=st.integers(0, 50),
    n=st.integers(2, 10),
    k=st.integers(0, 8),
)
def test_random_headings_at_four_radii_per_step_never_overlap(seed, map_seed, n, k):
    scenario = abc_env.random_scenario(n, k, map_seed).replace(speed=24.0)  # four radii per step
    world = PhysicsWorld(scenario)
    rng = np.random.default_rng(seed)
    for _ in range(60):
        world.step(rng.uniform(-np.pi, np.pi, n))
        obstacle, robot, outside = overlaps(world, scenario)
        assert obstacle <= 0.5 and robot <= 0.5 and outside <= 0.5


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), y=st.floats(20.0, 80.0))
def test_no_robot_passes_through_a_wall_two_units_thick(seed, y):
    wall = [[99.0, 2.0], [101.0, 2.0], [101.0, 98.0], [99.0, 98.0]]
    starts = [[40.0, y], [40.0, 100.0 - y if abs(100.0 - 2 * y) >= 13 else y + 13.0]]
    scenario = Scenario(
        width=200.0,
        height=100.0,
        starts=starts,
        goals=[[160.0, 50.0], [160.0, 20.0]],
        obstacles=(wall,),
        speed=24.0,
    )
    world = PhysicsWorld(scenario)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        # mostly straight at the wall, sometimes along it
        headings = rng.normal(0.0, 0.6, 2)
        world.step(headings)
        assert (world.positions[:, 0] <= 99.0 - 6.0 + 0.5).all()


@pytest.mark.parametrize("speed", [3.0, 12.0, 24.0, 47.0])
def test_free_space_step_is_exact(speed):
    scenario = Scenario(
        width=1000.0,
        height=1000.0,
        starts=[[500.0, 500.0], [300.0, 600.0]],
        goals=[[900.0, 900.0], [100.0, 900.0]],
        speed=speed,
    )
    world = PhysicsWorld(scenario)
    rng = np.random.default_rng(0)
    for _ in range(5):
        headings = rng.uniform(-np.pi, np.pi, 2)
        before = world.positions.copy()
        remaining = np.linalg.norm(scenario.goals - before, axis=1)
        length = np.minimum(speed, remaining)
        world.step(headings)
        expected = before + length[:, None] * np.stack([np.cos(headings), np.sin(headings)], 1)
        np.testing.assert_allclose(world.positions, expected, rtol=0, atol=1e-9)


def test_last_step_lands_on_the_goal_when_aligned():
    scenario = Scenario(width=200.0, height=100.0, starts=[[20.0, 50.0]], goals=[[45.5, 50.0]])
    world = PhysicsWorld(scenario)
    for _ in range(3):
        world.step(np.array([0.0]))
    np.testing.assert_allclose(world.positions[0], [45.5, 50.0], atol=1e-9)


def test_substeps_move_at_most_half_a_radius():
    for speed in (6.0, 12.0, 24.0, 25.0):
        scenario = Scenario(
            width=200.0, height=100.0, starts=[[20.0, 50.0]], goals=[[150.0, 50.0]], speed=speed
        )
        world = PhysicsWorld(scenario)
        assert speed / world.substeps <= 3.0 + 1e-12


def test_contacts_counted_per_robot_and_kind():
    scenario = Scenario(
        width=200.0,
        height=100.0,
        starts=[[20.0, 50.0], [60.0, 50.0], [150.0, 90.0]],
        goals=[[180.0, 50.0], [20.0, 20.0], [150.0, 10.0]],
        obstacles=([[90.0, 30.0], [110.0, 30.0], [110.0, 70.0], [90.0, 70.0]],),
    )
    world = PhysicsWorld(scenario)
    totals = np.zeros((3, 3), dtype=int)
    for _ in range(6):  # robot 0 and 1 drive at each other, 2 drives up into the wall
        contacts, touching = world.step(np.array([0.0, np.pi, np.pi / 2]))
        totals += contacts
    assert totals[0, 0] == totals[1, 0] == 1  # one robot-robot contact each
    assert totals[2, 2] == 1 and totals[2, :2].sum() == 0  # one wall contact
    assert touching[2]
    world2 = PhysicsWorld(scenario.replace(starts=[[20.0, 50.0], [60.0, 90.0], [150.0, 90.0]]))
    totals = np.zeros((3, 3), dtype=int)
    for _ in range(8):  # robot 0 drives into the obstacle
        totals += world2.step(np.array([0.0, 0.0, np.pi]))[0]
    assert totals[0, 1] == 1


def test_parked_robot_is_a_fixed_disc():
    scenario = Scenario(
        width=200.0,
        height=100.0,
        starts=[[20.0, 50.0], [100.0, 50.0]],
        goals=[[60.0, 50.0], [10.0, 50.0]],
    )
    world = PhysicsWorld(scenario, **PHYSICS["v1"])  # v1 parks a robot on its goal point
    world.park(0)
    np.testing.assert_array_equal(world.positions[0], [60.0, 50.0])
    for _ in range(8):
        world.step(np.array([0.0, np.pi]))
    np.testing.assert_array_equal(world.positions[0], [60.0, 50.0])
    assert world.positions[1, 0] >= 72.0 - 0.5
    world = PhysicsWorld(scenario)  # v2 parks it where it is (within the goal tolerance)
    world.park(0)
    np.testing.assert_array_equal(world.positions[0], [20.0, 50.0])
    for _ in range(8):
        world.step(np.array([0.0, np.pi]))
    np.testing.assert_array_equal(world.positions[0], [20.0, 50.0])
    assert world.positions[1, 0] >= 32.0 - 0.25


def _resident_kb():
    import gc
    import os

    gc.collect()
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1024


@pytest.mark.skipif(not __import__("os").path.exists("/proc/self/statm"), reason="Linux only")
def test_worlds_free_their_memory():
    # Each world used to keep ~1 KB of pymunk.batch arrays (3 per world, 3 per parking).
    import gc

    scenario = abc_env.load_scenario("paper_o8")

    def build_and_drop(count):
        for k in range(count):
            world = PhysicsWorld(scenario)
            world.park(k % scenario.n_robots)
            if k % 20 == 0:
                gc.collect()

    build_and_drop(200)  # warm-up: allocator pools fill
    before = _resident_kb()
    build_and_drop(800)  # leaking, this grew by ~900 KB
    grown = _resident_kb() - before
    assert grown < 300, f"{grown:.0f} KB more after 800 worlds"
