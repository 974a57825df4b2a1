"""Particle swarm optimization (global-best PSO with inertia), vectorized over the swarm.

J. Kennedy, R. Eberhart, "Particle swarm optimization", Proc. ICNN 1995; the
constriction-equivalent constants w = 0.729, c1 = c2 = 1.494 of M. Clerc, J. Kennedy,
IEEE TEVC 6 (2002); the PSO baseline of Bhattacharjee et al., NaBIC 2011. The paper
states none of PSO's parameters: these, the swarm size and the budget are [recon]
(docs/model.md, section "DE and PSO").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env.agents.optimizers import kernels as optimizer_kernels
from abc_env.agents.optimizers import loop as optimizer_loop
from abc_env.agents.optimizers.base import (
    BUDGET,
    POPULATION,
    Budget,
    Objective,
    OptimizeResult,
    SearchBox,
    configured,
    initial_population,
    run_limit,
)
from abc_env.agents.validation import check_int, check_real

__all__ = ["PSOConfig", "ParticleSwarm"]


@dataclass(frozen=True)
class PSOConfig:
    """The parameters of :class:`ParticleSwarm`, validated on construction.

    Attributes:
        swarm: particles, >= 2 (default :data:`agents.search.POPULATION`, as ABC's Np)
            [recon].
        inertia: w in [0, 1) (default 0.729, Clerc & Kennedy) [recon].
        cognitive: c1 >= 0 (default 1.494) [recon].
        social: c2 >= 0 (default 1.494) [recon].
        v_max: velocity clamp as a fraction of the box width, in (0, 1] (default 0.2)
            [recon].
        budget: objective evaluations per :meth:`ParticleSwarm.minimize`, >= swarm
            (default :data:`agents.search.BUDGET`, as ABC: the equal-evaluations rule)
            [recon].

    Raises:
        ValueError: naming the field and value.
    """

    swarm: int = POPULATION
    inertia: float = 0.729
    cognitive: float = 1.494
    social: float = 1.494
    v_max: float = 0.2
    budget: int = BUDGET

    def __post_init__(self) -> None:
        swarm = check_int("swarm", self.swarm, minimum=2)
        checked = {
            "swarm": swarm,
            "inertia": check_real("inertia", self.inertia, low=0.0, high=1.0, high_open=True),
            "cognitive": check_real("cognitive", self.cognitive, low=0.0),
            "social": check_real("social", self.social, low=0.0),
            "v_max": check_real("v_max", self.v_max, low=0.0, high=1.0, low_open=True),
        }
        checked["budget"] = check_int("budget", self.budget, minimum=swarm)
        for name, value in checked.items():
            object.__setattr__(self, name, value)


class ParticleSwarm:
    """Global-best PSO: ``v = w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)``, clamped.

    All particles move at once from the same global best and are scored in one
    objective call per iteration (the usual synchronous PSO). Velocities are clamped to
    ``+-v_max * (upper - lower)`` per dimension. On a periodic box the attractions use
    the shortest signed arc and positions wrap into (-pi, pi] [recon]; otherwise
    positions clip to the box. The last iteration is cut short to land on the budget
    exactly.

    Args:
        config: the parameters (default ``PSOConfig()``).
        **overrides: fields of :class:`PSOConfig` replacing those of ``config``.

    Attributes:
        config: the validated parameters; ``swarm``, ``inertia``, ``cognitive``,
            ``social``, ``v_max`` and ``budget`` read them.

    Raises:
        ValueError: naming the parameter and value.
    """

    def __init__(self, config: PSOConfig | None = None, **overrides: Any) -> None:
        self.config = configured(PSOConfig, config, overrides)
        self.swarm = self.config.swarm
        self.inertia = self.config.inertia
        self.cognitive = self.config.cognitive
        self.social = self.config.social
        self.v_max = self.config.v_max
        self.budget = self.config.budget

    @property
    def size(self) -> int:
        """Candidates per objective call (the population)."""
        return self.swarm

    def __repr__(self) -> str:
        return (
            f"ParticleSwarm(swarm={self.swarm}, inertia={self.inertia}, "
            f"cognitive={self.cognitive}, social={self.social}, v_max={self.v_max}, "
            f"budget={self.budget})"
        )

    def minimize(
        self,
        objective: Objective,
        box: SearchBox,
        rng: np.random.Generator,
        initial: np.ndarray | None = None,
        budget: int | None = None,
        iterations: int | None = None,
    ) -> OptimizeResult:
        """Minimize ``objective`` over ``box`` with exactly ``budget`` evaluations.

        Args:
            objective: ``(P, D) -> (P,)`` population objective.
            box: the search box (periodic for headings).
            rng: the only source of randomness.
            initial: (m, D) warm-start particles placed first (m <= swarm), or None.
            budget: evaluations for this run (default: the ``budget`` attribute).
            iterations: run exactly this many generations instead, uncapped (the
                equal-iterations protocol [recon], :data:`agents.search.EQUAL_ITERATIONS`):
                ``(iterations + 1) * population`` evaluations. Not with ``budget``.

        Returns:
            The best vector seen, its cost and the evaluations used.
        """
        n, dim = self.swarm, box.dim
        evaluations, iterations = run_limit(self.budget, budget, iterations, n)
        counter = Budget(objective, evaluations, track_best=False)
        clamp = self.v_max * box.width
        positions = initial_population(box, n, rng, initial)
        bound = clamp[0] if box.uniform_bounds else clamp  # scalar: the same draws, cheaper
        velocities = rng.uniform(-bound, bound, size=(n, dim))
        costs = counter(positions)
        best_positions = positions.copy()
        best_costs = costs.copy()
        if iterations is None:
            iterations = -(-counter.remaining // n)
        pulls = rng.random((iterations, 2, n, dim))  # r1, r2 of every iteration at once
        kernels = optimizer_kernels.KERNELS
        compiled = None if kernels is None else optimizer_kernels.box_constants(box)
        if kernels is not None and compiled is not None:
            # The same arithmetic, compiled: one call between two objective calls (the
            # run's arrays and constants bound once).
            bound = (positions, velocities, best_positions, best_costs, pulls, self.cognitive,
                     self.social, self.inertia, clamp, *compiled)  # fmt: skip
            if iterations:
                optimizer_loop.drive(kernels.pso_generation, bound, counter, positions,
                                     iterations)  # fmt: skip
        else:
            self._iterations(positions, velocities, best_positions, best_costs, counter, box,
                             pulls, clamp)  # fmt: skip
        # Personal bests only ever improve, so the best of them is the best row seen.
        return OptimizeResult.best_of(best_positions, best_costs, counter.used)

    def _iterations(
        self,
        positions: np.ndarray,
        velocities: np.ndarray,
        best_positions: np.ndarray,
        best_costs: np.ndarray,
        counter: Budget,
        box: SearchBox,
        pulls: np.ndarray,
        clamp: np.ndarray,
    ) -> None:
        """The iterations on numpy (any box); the swarm's arrays updated in place.

        Args:
            positions: (n, D) particles.
            velocities: (n, D) their velocities.
            best_positions: (n, D) personal bests.
            best_costs: (n,) their costs.
            counter: the run's budget.
            box: the search box.
            pulls: (iterations, 2, n, D) r1, r2 draws in [0, 1).
            clamp: (D,) the velocity bound.
        """
        n = len(positions)
        pulls[:, 0] *= self.cognitive
        pulls[:, 1] *= self.social
        for iteration in range(len(pulls)):
            count = min(n, counter.remaining)
            leader = best_positions[int(best_costs.argmin())]
            velocities *= self.inertia
            pull = box.arc(best_positions, positions)
            pull *= pulls[iteration, 0]
            velocities += pull
            pull = box.arc(leader, positions)
            pull *= pulls[iteration, 1]
            velocities += pull
            np.minimum(velocities, clamp, out=velocities)
            np.maximum(velocities, -clamp, out=velocities)
            positions += velocities
            box.fold(positions)  # |velocity| <= v_max * width <= width: one fold
            costs = counter(positions[:count])
            improved = costs < best_costs[:count]
            np.copyto(best_positions[:count], positions[:count], where=improved[:, None])
            np.copyto(best_costs[:count], costs, where=improved)
