"""HeadingObjective against a plain per-candidate reference, plus its contracts."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import abc_env
from abc_env.agents.objective.config import TEAM_MARGIN
from abc_env.agents.objective.heading import HeadingObjective
from abc_env.world.view import WorldView

# -- a plain reference: one candidate, one robot at a time, shapely for the geometry ----


def reference_terms(view: WorldView, theta: np.ndarray, *, c_team=5000.0, c_obs=100.0,
                    margin=0.1, obstacle_range=40.0, eps=1e-3, geodesic=None,
                    team_margin=TEAM_MARGIN):  # fmt: skip
    """(goal, team, obstacle, infeasible, slack) of one candidate, written plainly."""
    a = view.radius
    r = a + margin
    moving = np.flatnonzero(~view.arrived)
    parked = [view.positions[k] for k in np.flatnonzero(view.arrived)]
    polygons = [shapely.Polygon(p) for p in view.obstacles]
    xmin, ymin, xmax, ymax = view.bounds
    starts, ends = [], []
    for k, i in enumerate(moving):
        p, g = view.positions[i], view.goals[i]
        step = min(view.speeds[i] * view.dt, float(np.linalg.norm(g - p)))
        starts.append(p)
        ends.append(p + step * np.array([np.cos(theta[k]), np.sin(theta[k])]))
    goal = team = obstacle = 0.0
    infeasible = False
    slack = np.inf  # distance of the nearest constraint from its threshold
    for k, i in enumerate(moving):
        p, q = starts[k], ends[k]
        if geodesic is None:
            goal += float(np.linalg.norm(q - view.goals[i]))
        else:
            goal += float(geodesic.distance(q[None], int(i))[0])
        point = shapely.Point(q)
        clearance = min(q[0] - xmin, xmax - q[0], q[1] - ymin, ymax - q[1])
        for polygon in polygons:
            clearance = min(clearance, polygon.distance(point))
        for other in parked:
            clearance = min(clearance, float(np.linalg.norm(q - other)) - a)
        obstacle += c_obs / max(min(clearance - a, obstacle_range), eps)
        segment = shapely.LineString([p, q]) if np.any(p != q) else shapely.Point(p)
        gaps = [(polygon.distance(segment), r) for polygon in polygons]
        gaps += [(shapely.Point(other).distance(segment), a + r) for other in parked]
        wall = min(q[0] - xmin, xmax - q[0], q[1] - ymin, ymax - q[1])
        gaps.append((wall, r))
        for gap, threshold in gaps:
            infeasible |= gap < threshold
            slack = min(slack, abs(gap - threshold))
    for k in range(len(moving)):
        for m in range(k + 1, len(moving)):
            distance = float(np.linalg.norm(ends[k] - ends[m]))
            team += c_team * min(0.0, distance - 2 * a - team_margin) ** 2
            # closest approach, both moving linearly: minimize a quadratic in tau
            g0 = starts[k] - starts[m]
            v = (ends[k] - starts[k]) - (ends[m] - starts[m])
            tau = 0.0 if v @ v == 0 else min(1.0, max(0.0, -(g0 @ v) / (v @ v)))
            closest = float(np.linalg.norm(g0 + tau * v))
            infeasible |= closest < 2 * a + margin
            slack = min(slack, abs(closest - 2 * a - margin))
    return goal, team, obstacle, infeasible, slack


def free_point(rng, scenario, taken, clearance, near=None):
    """A random point at least ``clearance`` from obstacles and walls and 3a from ``taken``."""
    a = scenario.robot_radius
    for _ in range(10_000):
        if near is None:
            point = rng.uniform(
                [clearance, clearance], [scenario.width - clearance, scenario.height - clearance]
            )
        else:
            point = near + rng.normal(scale=15.0, size=2)
        if not (clearance <= point[0] <= scenario.width - clearance
                and clearance <= point[1] <= scenario.height - clearance):  # fmt: skip
            continue
        if any(np.linalg.norm(point - t) < 2 * a + 0.5 for t in taken):
            continue
        if all(abc_env.world.geometry.point_polygon_distance(point[None], p)[0] >= clearance
               for p in scenario.obstacles):  # fmt: skip
            return point
    raise AssertionError("no free point")


def crowded_view(seed: int, n_robots: int = 8, speed: float = 12.0, parked: int = 2):
    """A view with robots crowded near obstacles and each other, some parked on goals."""
    rng = np.random.default_rng(seed)
    scenario = abc_env.random_scenario(n_robots, 6, seed, speed=speed)
    a = scenario.robot_radius
    arrived = np.zeros(n_robots, dtype=bool)
    arrived[rng.choice(n_robots, size=parked, replace=False)] = True
    positions = np.zeros((n_robots, 2))
    taken = [scenario.goals[i] for i in np.flatnonzero(arrived)]
    anchor = None
    for i in range(n_robots):
        if arrived[i]:
            positions[i] = scenario.goals[i]
            continue
        if anchor is None or rng.random() < 0.3:
            polygon = scenario.obstacles[rng.integers(len(scenario.obstacles))]
            anchor = polygon[rng.integers(len(polygon))]
        positions[i] = free_point(rng, scenario, taken, a + 0.2, near=anchor)
        taken.append(positions[i])
    goals = np.array(scenario.goals, dtype=np.float64)
    close = np.flatnonzero(~arrived)[:1]  # one robot within a step of its goal
    goals_view = goals.copy()
    goals_view[close] = positions[close] + [4.0, 3.0]
    return WorldView(
        positions=positions, goals=goals_view, arrived=arrived, radius=a,
        speeds=scenario.speeds, obstacles=scenario.obstacles, bounds=scenario.bounds,
        step=0, agents=tuple(f"robot_{i}" for i in range(n_robots)), scenario=scenario,
    )  # fmt: skip


def check_against_reference(view, objective, thetas, **options):
    terms = objective.terms(thetas)
    costs = objective.evaluate(thetas)
    np.testing.assert_allclose(costs, terms.total, rtol=1e-12)
    assert np.all(np.isfinite(costs))
    compared = infeasible_seen = 0
    for k, theta in enumerate(thetas):
        goal, team, obstacle, infeasible, slack = reference_terms(view, theta, **options)
        if slack < 1e-7:
            continue  # a touch within rounding of a threshold: either answer is right
        assert (terms.violation[k] > 0) == infeasible, (k, terms.violation[k])
        if infeasible:
            infeasible_seen += 1
            assert costs[k] >= objective.penalty
            continue
        compared += 1
        assert terms.goal[k] == pytest.approx(goal, rel=1e-9, abs=1e-9)
        assert terms.team[k] == pytest.approx(team, rel=1e-9, abs=1e-9)
        assert terms.obstacle[k] == pytest.approx(obstacle, rel=1e-9, abs=1e-9)
        assert costs[k] == pytest.approx(goal + team + obstacle, rel=1e-9, abs=1e-9)
    return compared, infeasible_seen


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("obstacle_range", [40.0, np.inf])
def test_matches_reference_on_random_populations(seed, obstacle_range):
    view = crowded_view(seed)
    objective = HeadingObjective(view, obstacle_range=obstacle_range)
    rng = np.random.default_rng(seed)
    thetas = rng.uniform(-np.pi, np.pi, size=(60, objective.dim))
    compared, infeasible = check_against_reference(
        view, objective, thetas, obstacle_range=obstacle_range
    )
    assert compared >= 1 and infeasible >= 10  # both branches exercised


@pytest.mark.parametrize("team_margin", [0.0, 4.0])
def test_teammate_term_acts_on_feasible_moves_only_with_a_margin(team_margin):
    # The swept test keeps every feasible pair >= 2a + margin apart, so the paper's form
    # (team_margin = 0) is zero on every feasible candidate; a margin makes it act there.
    view = crowded_view(3)
    objective = HeadingObjective(view, team_margin=team_margin)
    rng = np.random.default_rng(3)
    scan = np.linspace(-np.pi, np.pi, 72, endpoint=False)[:, None].repeat(objective.dim, 1)
    best = scan[np.argmin(objective.robot_costs(scan), axis=0), np.arange(objective.dim)]
    terms = objective.terms(best + rng.normal(scale=0.3, size=(400, objective.dim)))
    feasible = terms.violation == 0
    assert feasible.sum() >= 20
    acting = (terms.team[feasible] > 0).sum()
    assert (acting > 0) == (team_margin > 0), acting
    check_against_reference(view, objective, best[None], team_margin=team_margin)


@pytest.mark.parametrize("seed", range(3))
def test_matches_reference_with_near_feasible_candidates(seed):
    # Mostly feasible populations: each robot's heading jittered around its own best.
    view = crowded_view(10 + seed)
    objective = HeadingObjective(view)
    scan = np.linspace(-np.pi, np.pi, 72, endpoint=False)[:, None].repeat(objective.dim, 1)
    best = scan[np.argmin(objective.robot_costs(scan), axis=0), np.arange(objective.dim)]
    rng = np.random.default_rng(seed)
    thetas = best + rng.normal(scale=0.3, size=(60, objective.dim))
    compared, _ = check_against_reference(view, objective, thetas)
    assert compared >= 10


@pytest.mark.parametrize("seed", range(2))
def test_matches_reference_when_a_step_is_longer_than_two_radii(seed):
    # speed 20 > 2 (a + margin): the exact crossing test has to catch edge jumps.
    view = crowded_view(20 + seed, speed=20.0)
    objective = HeadingObjective(view)
    assert len(objective._cross_robot) > 0
    thetas = np.random.default_rng(seed).uniform(-np.pi, np.pi, size=(60, objective.dim))
    check_against_reference(view, objective, thetas)


def test_matches_reference_with_swapped_weights_and_no_margin():
    view = crowded_view(3)
    options = {"c_team": 100.0, "c_obs": 5000.0, "margin": 0.0}
    objective = HeadingObjective(view, **options)
    thetas = np.random.default_rng(5).uniform(-np.pi, np.pi, size=(40, objective.dim))
    check_against_reference(view, objective, thetas, **options)


def test_geodesic_term_matches_its_field():
    view = crowded_view(4)
    from abc_env.agents.fields.geodesic import geodesic_field

    field = geodesic_field(view.scenario)
    goals = view.scenario.goals
    view = WorldView(  # the geodesic field needs the scenario's own goals
        positions=view.positions, goals=goals, arrived=view.arrived, radius=view.radius,
        speeds=view.speeds, obstacles=view.obstacles, bounds=view.bounds, step=0,
        agents=view.agents, scenario=view.scenario,
    )  # fmt: skip
    objective = HeadingObjective(view, goal_metric="geodesic", geodesic=field)
    thetas = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(30, objective.dim))
    check_against_reference(view, objective, thetas, geodesic=field)


def test_teammate_overlap_and_swept_contact():
    scenario = abc_env.load_scenario("paper_o2", n_robots=2)
    view = WorldView(
        positions=np.array([[100.0, 100.0], [124.0, 100.0]]), goals=scenario.goals,
        arrived=np.zeros(2, dtype=bool), radius=6.0, speeds=np.array([12.0, 12.0]),
        obstacles=(), bounds=scenario.bounds, step=0, agents=("robot_0", "robot_1"),
        scenario=scenario,
    )  # fmt: skip
    objective = HeadingObjective(view, team_margin=0.0)  # the paper's min(0, d - 2a)^2
    # Head-on: they meet exactly in the middle (distance 0 at the end): team term and
    # infeasible. Swapping sides (passing through each other) is infeasible though the
    # end positions are far enough apart.
    head_on = objective.terms(np.array([[0.0, np.pi]]))
    assert head_on.team[0] == pytest.approx(5000.0 * 144.0)
    assert head_on.violation[0] > 0
    reach = 12.0 + TEAM_MARGIN  # the default term reaches team_margin beyond 2a
    assert HeadingObjective(view).terms(np.array([[0.0, np.pi]])).team[0] == pytest.approx(
        5000.0 * reach**2
    )
    apart = objective.terms(np.array([[np.pi, 0.0]]))
    assert apart.team[0] == 0.0 and apart.violation[0] == 0.0
    slow = WorldView(
        positions=np.array([[100.0, 100.0], [120.0, 100.0]]), goals=scenario.goals,
        arrived=np.zeros(2, dtype=bool), radius=6.0, speeds=np.array([20.0, 20.0]),
        obstacles=(), bounds=scenario.bounds, step=0, agents=("robot_0", "robot_1"),
        scenario=scenario,
    )  # fmt: skip
    through = HeadingObjective(slow).terms(np.array([[0.0, np.pi]]))  # 100 -> 120, 120 -> 100
    assert through.team[0] == 0.0  # ends 20 apart
    assert through.violation[0] > 0  # but they pass through each other


def test_wall_and_parked_robot_are_infeasible():
    scenario = abc_env.load_scenario("paper_o2", n_robots=2)
    view = WorldView(
        positions=np.array([[7.0, 240.0], [40.0, 240.0]]), goals=np.array([[300.0, 240.0],
        [40.0, 240.0]]), arrived=np.array([False, True]), radius=6.0,
        speeds=np.array([12.0, 12.0]), obstacles=(), bounds=scenario.bounds, step=0,
        agents=("robot_0", "robot_1"), scenario=scenario,
    )  # fmt: skip
    objective = HeadingObjective(view)
    # left into the wall, right towards the parked robot at 33 (passes within 12 - 12 + ...)
    wall = objective.terms(np.array([[np.pi]]))
    assert wall.violation[0] > 0 and np.isfinite(wall.total[0])
    assert objective.terms(np.array([[0.0]])).violation[0] == 0.0  # 7 -> 19, 21 from it
    near = WorldView(**{**view.__dict__, "positions": np.array([[20.0, 240.0], [40.0, 240.0]])})
    assert HeadingObjective(near).terms(np.array([[0.0]])).violation[0] > 0


def test_next_positions_follow_the_env_kinematics():
    env = abc_env.parallel_env(scenario="paper_o4", n_robots=6)
    env.reset(seed=0)
    view = env.unwrapped.world_view()
    objective = HeadingObjective(view)
    headings = np.zeros(6)
    predicted = objective.next_positions(headings[None])[0]
    env.step({agent: np.array([0.0], dtype=np.float32) for agent in env.agents})
    np.testing.assert_allclose(env.unwrapped.world_view().positions, predicted, atol=1e-9)
    # step length is min(v dt, distance to goal)
    view = WorldView(**{**view.__dict__, "goals": view.positions + [[5.0, 0.0]] * 6})
    np.testing.assert_allclose(HeadingObjective(view).step_lengths, 5.0)


def test_vectorized_and_constant_cost_per_row():
    view = crowded_view(1)
    objective = HeadingObjective(view)
    thetas = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(50, objective.dim))
    together = objective.evaluate(thetas)
    one_by_one = np.concatenate([objective.evaluate(row[None]) for row in thetas])
    np.testing.assert_allclose(together, one_by_one, rtol=1e-12)


def test_no_moving_robots():
    view = crowded_view(0)
    done = WorldView(**{**view.__dict__, "arrived": np.ones(view.n_robots, dtype=bool)})
    objective = HeadingObjective(done)
    assert objective.dim == 0
    np.testing.assert_array_equal(objective.evaluate(np.zeros((3, 0))), np.zeros(3))


def test_bad_input_names_the_field():
    view = crowded_view(0)
    objective = HeadingObjective(view)
    with pytest.raises(ValueError, match="thetas"):
        objective.evaluate(np.zeros(objective.dim))
    with pytest.raises(ValueError, match="thetas"):
        objective.evaluate(np.zeros((2, objective.dim + 1)))
    bad = np.zeros((2, objective.dim))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="thetas"):
        objective.evaluate(bad)
    for name, value in [("c_team", -1.0), ("c_obs", float("inf")), ("margin", -0.1),
                        ("obstacle_range", 0.05), ("eps", 0.0), ("penalty", 0.0)]:  # fmt: skip
        with pytest.raises(ValueError, match=name):
            HeadingObjective(view, **{name: value})
    with pytest.raises(ValueError, match="goal_metric"):
        HeadingObjective(view, goal_metric="manhattan")
    with pytest.raises(ValueError, match="view"):
        HeadingObjective("paper_o4")


def test_robot_pushed_into_an_obstacle_gets_a_way_out():
    # Physics can leave a disc overlapping an obstacle; every move may then be
    # infeasible, but costs stay finite and the cheapest move leaves the obstacle.
    wall = np.array([[200.0, 100.0], [215.0, 100.0], [215.0, 380.0], [200.0, 380.0]])
    scenario = abc_env.Scenario(
        width=640.0, height=480.0, starts=[[150.0, 240.0]], goals=[[300.0, 240.0]],
        obstacles=(wall,),
    )  # fmt: skip
    view = WorldView(
        positions=np.array([[197.0, 240.0]]), goals=scenario.goals, arrived=np.zeros(1, bool),
        radius=6.0, speeds=np.array([12.0]), obstacles=(wall,), bounds=scenario.bounds,
        step=0, agents=("robot_0",), scenario=scenario,
    )  # fmt: skip
    objective = HeadingObjective(view)
    thetas = np.linspace(-np.pi, np.pi, 361)[:, None]
    costs = objective.evaluate(thetas)
    assert np.all(np.isfinite(costs))
    best = thetas[np.argmin(costs), 0]
    assert np.cos(best) < -0.9  # straight away from the wall face
    assert objective.terms(thetas[[np.argmin(costs)]]).violation[0] == 0.0
