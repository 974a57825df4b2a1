"""Centralized swarm planners: ABC, DE and PSO choose every robot's heading each step.

Bhattacharjee, Rakshit, Goswami, Konar, Nagar, "Multi-robot path-planning using
artificial bee colony optimization algorithm", NaBIC 2011: each step, one optimizer
run over the headings of all moving robots minimizes the objective of eq. 5-7
(:class:`agents.objective.HeadingObjective`). The three planners differ only in the
optimizer (:mod:`agents.abc`, :mod:`agents.de`, :mod:`agents.pso`); the objective, the
warm start, the budget and the random stream are shared, so comparisons are fair.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from abc_env.agents.abc import ArtificialBeeColony
from abc_env.agents.checks import check_int, check_real
from abc_env.agents.de import DifferentialEvolution
from abc_env.agents.geodesic import geodesic_field
from abc_env.agents.objective import GOAL_METRICS, HeadingObjective
from abc_env.agents.prioritized import prioritized_headings
from abc_env.agents.pso import ParticleSwarm
from abc_env.agents.search import headings_box
from abc_env.scenario import Scenario
from abc_env.world_view import WorldView

__all__ = ["POPULATION", "ABCPlanner", "DEPlanner", "PSOPlanner", "SwarmPlanner"]


class SwarmPlanner:
    """A :class:`~abc_env.policy.Policy` that optimizes all headings at once each step.

    Each :meth:`act` builds a :class:`HeadingObjective` from the view, runs the
    optimizer on the D moving robots' headings with ``budget`` objective evaluations,
    and returns each live agent's heading as ``array([theta], float32)``.

    Warm start (beyond the paper, identical for ABC, DE and PSO; ``warm_start=False``
    gives the paper's uniform random start): the first four members of the initial
    population are (1) every robot heading straight at its goal, (2) every robot's
    best heading on its own (teammates ignored) among ``scan`` evenly spaced headings
    starting at the goal direction, scored with :meth:`HeadingObjective.robot_costs`,
    (3) the same scan chosen robot by robot, each avoiding the moves of those before
    it (:func:`agents.prioritized.prioritized_headings`), so the colony starts from a
    jointly feasible vector whenever that simple scheme finds one, and (4) last step's
    chosen headings (goal direction for robots without one); the rest are uniform.
    The ``scan`` rows count as evaluations and come out of the budget, so a step
    always spends exactly ``budget`` evaluations.

    The heading sent is the optimizer's best rounded to float32 (the env's action
    type); the free-space prediction :attr:`last_prediction` uses that rounded value,
    so it matches the env to rounding error (the rounding moves a robot ~1e-6 units;
    the objective's ``margin`` absorbs it in the feasibility tests).

    Args:
        optimizer: an object with ``minimize(objective, box, rng, initial, budget=)``
            and integer ``budget`` (evaluations per step) and ``size`` (population)
            attributes.
        c_team: teammate weight (default 5000, DESIGN.md).
        c_obs: obstacle weight (default 100, DESIGN.md).
        goal_metric: ``"euclidean"`` (the paper) or ``"geodesic"``.
        margin: feasibility margin, world units (see :class:`HeadingObjective`).
        obstacle_range: d_obs cap, world units (see :class:`HeadingObjective`).
        warm_start: seed the population as above.
        scan: headings per robot in the warm-start scan, >= 1; None (default) means
            64, or ``budget - population`` if that is smaller (ignored without warm
            start).

    Attributes:
        last_evaluations: objective evaluations used by the last :meth:`act`.
        last_cost: the objective value of the optimizer's best headings in the last
            :meth:`act` (before their float32 rounding).
        last_headings: (D,) float32 headings sent by the last :meth:`act`.
        last_prediction: (n, 2) float64 positions the last headings lead to in free
            space (arrivals snapped to the goal as the env parks them), world units.
    """

    def __init__(
        self,
        optimizer: Any,
        *,
        c_team: float = 5000.0,
        c_obs: float = 100.0,
        goal_metric: str = "euclidean",
        margin: float = 0.1,
        obstacle_range: float = 40.0,
        warm_start: bool = True,
        scan: int | None = None,
    ) -> None:
        if goal_metric not in GOAL_METRICS:
            raise ValueError(f"goal_metric: expected one of {GOAL_METRICS}, got {goal_metric!r}")
        self.optimizer = optimizer
        self.goal_metric = goal_metric
        self.objective_options = {
            "c_team": check_real("c_team", c_team, low=0.0),
            "c_obs": check_real("c_obs", c_obs, low=0.0),
            "goal_metric": goal_metric,
            "margin": check_real("margin", margin, low=0.0),
            "obstacle_range": check_real(
                "obstacle_range", obstacle_range, low=margin, low_open=True, allow_inf=True
            ),
        }
        self.warm_start = bool(warm_start)
        room = optimizer.budget - optimizer.size  # the optimizer needs one population
        self.scan = max(1, min(64, room)) if scan is None else check_int("scan", scan, minimum=1)
        if self.warm_start and self.scan > room:
            raise ValueError(
                f"scan: must be <= budget - population = {room} with warm_start, got {scan}"
            )
        self._rng: np.random.Generator | None = None
        self._field: Any = None
        self._scenario: Scenario | None = None
        self._previous: dict[int, float] = {}
        self.last_evaluations = 0
        self.last_cost = float("nan")
        self.last_headings = np.zeros(0, dtype=np.float32)
        self.last_prediction = np.zeros((0, 2))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.optimizer!r}, goal_metric={self.goal_metric!r})"

    @property
    def budget(self) -> int:
        """Objective evaluations per step (warm-start scan included)."""
        return int(self.optimizer.budget)

    def reset(self, scenario: Scenario, seed: int | None) -> None:
        """Start an episode: seed the random stream, precompute the geodesic field.

        Args:
            scenario: the scenario to be played.
            seed: the only source of randomness (None: fresh OS entropy).
        """
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
        self._rng = np.random.default_rng(seed)
        self._scenario = scenario
        self._previous = {}
        self._field = None
        if self.goal_metric == "geodesic":
            self._field = geodesic_field(scenario)

    def objective(self, view: WorldView) -> HeadingObjective:
        """The objective this planner minimizes on ``view``."""
        # The field precomputed in reset, unless the view plays another scenario (then
        # the objective finds that scenario's field in the cache).
        field = self._field if view.scenario is self._scenario else None
        return HeadingObjective(view, geodesic=field, **self.objective_options)

    def _initial(self, objective: HeadingObjective) -> tuple[np.ndarray, int]:
        """(4, D) warm-start rows and the evaluations the scan used."""
        to_goal = objective.goals - objective.starts
        direct = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        offsets = 2.0 * np.pi * np.arange(self.scan) / self.scan
        headings = direct[None, :] + offsets[:, None]  # (scan, D)
        own, static = objective.robot_costs_and_violation(headings)
        alone = headings[np.argmin(own, axis=0), np.arange(objective.dim)]
        ordered = prioritized_headings(objective, headings, own, static)
        previous = np.array(
            [self._previous.get(int(i), d) for i, d in zip(objective.moving, direct, strict=True)]
        )
        return np.stack([direct, alone, ordered, previous]), self.scan

    def act(self, observations: dict[str, np.ndarray], view: WorldView) -> dict[str, np.ndarray]:
        """Return ``{agent: array([theta], float32)}`` for every robot still moving.

        Args:
            observations: the env's observations (unused: the planner reads ``view``).
            view: this step's world snapshot.

        Raises:
            ValueError: before :meth:`reset`, or for a view that is not a WorldView.
        """
        if self._rng is None:
            raise ValueError("act: call reset(scenario, seed) first")
        if not isinstance(view, WorldView):
            raise ValueError(f"view: expected a WorldView, got {type(view).__name__}")
        objective = self.objective(view)
        prediction = np.array(view.positions, dtype=np.float64)
        if objective.dim == 0:
            self.last_evaluations, self.last_cost = 0, 0.0
            self.last_headings = np.zeros(0, dtype=np.float32)
            self.last_prediction = prediction
            return {}
        initial, used = (None, 0)
        if self.warm_start:
            initial, used = self._initial(objective)
        box = headings_box(objective.dim)
        result = self.optimizer.minimize(
            objective.evaluate, box, self._rng, initial, budget=self.budget - used
        )
        headings = result.x.astype(np.float32)
        sent = headings.astype(np.float64)[None, :]
        self.last_evaluations = result.evaluations + used
        self.last_cost = result.cost
        self.last_headings = headings
        landed = objective.next_positions(sent)[0]
        arrive = np.linalg.norm(landed - objective.goals, axis=1) <= view.scenario.goal_tolerance
        prediction[objective.moving] = np.where(arrive[:, None], objective.goals, landed)
        self.last_prediction = prediction
        self._previous = {int(i): float(h) for i, h in zip(objective.moving, headings, strict=True)}
        return {
            view.agents[i]: np.array([h], dtype=np.float32)
            for i, h in zip(objective.moving.tolist(), headings.tolist(), strict=True)
        }


POPULATION = 50
"""Default population of the three planners (ABC's Np, DE's members, PSO's particles).

[recon] DESIGN.md's Np = 20 is not in the paper. 50 is used instead: the objective is
vectorized over candidates and a call has a fixed cost of ~50 numpy calls, so at
Np = 20 a candidate costs ~1.7x what it costs at 50, and the issue measures the
planners against the per-candidate cost at P = 50. The budget (2,000 evaluations per
step) is unchanged, so ABC runs ~19 cycles instead of ~48; the planning tests (every
robot home without contact on paper_o4 and paper_o8, geodesic on every map) hold at 50.
The same for all three, so comparisons stay fair; ``n_sources=20`` (``population``,
``swarm``) gives DESIGN.md's value.
"""


class ABCPlanner(SwarmPlanner):
    """The paper's planner: artificial bee colony over all headings each step.

    Args:
        n_sources: ABC food sources Np (default :data:`POPULATION` = 50) [recon].
        limit: scout limit; None means Np * D [recon].
        budget: objective evaluations per step (default 2,000, DESIGN.md's Np = 20 over
            max_iter = 50 cycles) [recon].
        **options: objective and warm-start options of :class:`SwarmPlanner`.
    """

    def __init__(
        self,
        *,
        n_sources: int = POPULATION,
        limit: int | None = None,
        budget: int = 2000,
        **options: Any,
    ) -> None:
        super().__init__(ArtificialBeeColony(n_sources, limit, budget), **options)


class DEPlanner(SwarmPlanner):
    """DE/rand/1/bin over all headings each step, at ABC's population and budget.

    Args:
        population: members (default :data:`POPULATION`, as ABC's Np).
        factor: F (default 0.5).
        crossover: CR (default 0.9).
        budget: objective evaluations per step (default 2,000, as ABC).
        strategy: a key of :data:`agents.de.MUTATIONS`.
        **options: objective and warm-start options of :class:`SwarmPlanner`.
    """

    def __init__(
        self,
        *,
        population: int = POPULATION,
        factor: float = 0.5,
        crossover: float = 0.9,
        budget: int = 2000,
        strategy: str = "rand/1/bin",
        **options: Any,
    ) -> None:
        optimizer = DifferentialEvolution(population, factor, crossover, budget, strategy)
        super().__init__(optimizer, **options)


class PSOPlanner(SwarmPlanner):
    """Global-best PSO over all headings each step, at ABC's population and budget.

    Args:
        swarm: particles (default :data:`POPULATION`, as ABC's Np).
        inertia: w (default 0.729).
        cognitive: c1 (default 1.494).
        social: c2 (default 1.494).
        v_max: velocity clamp, fraction of 2 pi (default 0.2).
        budget: objective evaluations per step (default 2,000, as ABC).
        **options: objective and warm-start options of :class:`SwarmPlanner`.
    """

    def __init__(
        self,
        *,
        swarm: int = POPULATION,
        inertia: float = 0.729,
        cognitive: float = 1.494,
        social: float = 1.494,
        v_max: float = 0.2,
        budget: int = 2000,
        **options: Any,
    ) -> None:
        optimizer = ParticleSwarm(swarm, inertia, cognitive, social, v_max, budget)
        super().__init__(optimizer, **options)
