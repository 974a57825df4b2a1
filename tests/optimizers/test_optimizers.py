"""ABC, DE and PSO: better than random search at equal budget, seeded, validated."""

from __future__ import annotations

import numpy as np
import pytest
from abc_reference import Colony

from abc_env.agents.optimizers.abc import (
    LIMIT,
    ABCConfig,
    ArtificialBeeColony,
    abc_fitness,
    rank_fitness,
)
from abc_env.agents.optimizers.abc_colony import sorted_median
from abc_env.agents.optimizers.base import Budget, SearchBox, headings_box
from abc_env.agents.optimizers.de import MUTATIONS, DifferentialEvolution
from abc_env.agents.optimizers.pso import ParticleSwarm

BUDGET = 4000
DIM = 10


def sphere(x: np.ndarray) -> np.ndarray:
    return np.sum(x * x, axis=1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    return 10.0 * x.shape[1] + np.sum(x * x - 10.0 * np.cos(2.0 * np.pi * x), axis=1)


BOX = SearchBox(np.full(DIM, -5.12), np.full(DIM, 5.12))


def optimizers(budget: int = BUDGET) -> list:
    # population 20 (the planners' default is agents.search.POPULATION = 50)
    return [
        ArtificialBeeColony(population=20, budget=budget),
        DifferentialEvolution(population=20, budget=budget),
        ParticleSwarm(population=20, budget=budget),
    ]


def random_search(function, box: SearchBox, seed: int, budget: int) -> float:
    return float(function(box.uniform(np.random.default_rng(seed), budget)).min())


@pytest.mark.parametrize("function", [sphere, rastrigin], ids=["sphere", "rastrigin"])
@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_beats_random_search_at_equal_budget(function, index):
    optimizer = optimizers()[index]
    found = []
    for seed in range(5):
        result = optimizer.minimize(function, BOX, np.random.default_rng(seed))
        assert result.evaluations == BUDGET
        assert result.cost == pytest.approx(float(function(result.x[None])[0]))
        assert np.all(np.abs(result.x) <= 5.12)
        found.append(result.cost)
    baseline = [random_search(function, BOX, 100 + seed, BUDGET) for seed in range(5)]
    # Every run beats the best of five random searches, by a wide margin on the median.
    assert max(found) < min(baseline)
    assert np.median(found) < 0.5 * np.median(baseline)


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_reproducible_from_seed(index):
    first = optimizers(600)[index].minimize(rastrigin, BOX, np.random.default_rng(7))
    again = optimizers(600)[index].minimize(rastrigin, BOX, np.random.default_rng(7))
    other = optimizers(600)[index].minimize(rastrigin, BOX, np.random.default_rng(8))
    np.testing.assert_array_equal(first.x, again.x)
    assert first.cost == again.cost
    assert not np.array_equal(first.x, other.x)


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_never_touches_global_rng(index):
    state = np.random.get_state()  # noqa: NPY002 (the global state is what is checked)
    optimizers(300)[index].minimize(sphere, BOX, np.random.default_rng(0))
    after = np.random.get_state()  # noqa: NPY002
    assert state[0] == after[0]
    np.testing.assert_array_equal(state[1], after[1])


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
@pytest.mark.parametrize("budget", [20, 21, 39, 57, 1000])
def test_uses_exactly_the_budget(index, budget):
    calls = []

    def counted(x):
        calls.append(len(x))
        return sphere(x)

    result = optimizers(budget)[index].minimize(counted, BOX, np.random.default_rng(1))
    assert result.evaluations == sum(calls) == budget
    # The population per call; ABC's scouts ride with the next employed bees' call.
    assert max(calls) <= (2 * 20 if index == 0 else 20)


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_headings_stay_in_half_open_circle(index):
    box = headings_box(4)
    seen = []

    def recorder(x):
        seen.append(x.copy())
        return np.sum((x - np.pi + 0.01) ** 2, axis=1)  # optimum near the wrap point

    optimizers(400)[index].minimize(recorder, box, np.random.default_rng(3))
    everything = np.concatenate(seen)
    assert np.all(everything > -np.pi)
    assert np.all(everything <= np.pi)


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_periodic_search_crosses_the_wrap(index):
    # The optimum sits at +-pi; on the circle it is one basin, so all three find it.
    box = headings_box(3)

    def cost(x):
        return np.sum(1.0 - np.cos(x - np.pi), axis=1)

    result = optimizers(1500)[index].minimize(cost, box, np.random.default_rng(0))
    assert result.cost < 1e-3


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_warm_start_rows_are_evaluated_first(index):
    seen = []

    def recorder(x):
        seen.append(x.copy())
        return sphere(x)

    initial = np.zeros((2, DIM))
    result = optimizers(100)[index].minimize(recorder, BOX, np.random.default_rng(0), initial)
    np.testing.assert_array_equal(seen[0][:2], initial)
    assert result.cost == 0.0
    with pytest.raises(ValueError, match="initial"):
        optimizers(100)[index].minimize(sphere, BOX, np.random.default_rng(0), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="initial"):
        optimizers(100)[index].minimize(sphere, BOX, np.random.default_rng(0), np.zeros((21, 10)))


def test_abc_fitness_is_eq_8():
    costs = np.array([0.0, 1.0, 3.0, -2.0])
    np.testing.assert_allclose(abc_fitness(costs), [1.0, 0.5, 0.25, 3.0])


@pytest.mark.parametrize("width", [1, 2, 19, 20, 50])
def test_sorted_median_equals_numpy_median(width):
    rows = np.random.default_rng(width).lognormal(size=(7, width))
    rows[0, :] = 1.0 / 3.0  # ties
    assert np.array_equal(sorted_median(np.sort(rows, axis=1)), np.median(rows, axis=1))


def test_abc_scouts_replace_worn_sources():
    # With limit=1 on a flat function no neighbour ever improves, so scouts must run:
    # more distinct rows are scored than employed/onlooker moves alone can make.
    seen = []

    def flat(x):
        seen.append(x.copy())
        return np.ones(len(x))

    ArtificialBeeColony(population=4, limit=1, budget=200).minimize(
        flat, BOX, np.random.default_rng(0)
    )
    rows = np.concatenate(seen)
    changed = np.count_nonzero(rows[:, None, :] != rows[None, :4, :], axis=2).min(axis=1)
    assert np.any(changed == DIM)  # a scout row differs from every start in all dimensions


def _worn_colony(fitness=abc_fitness):
    """A 6-source colony in which sources 1, 3 and 4 exceed limit 5 (trials 6, 9, 7)."""
    sources = np.random.default_rng(3).uniform(-5.0, 5.0, size=(6, DIM))
    colony = Colony(sources.copy(), Budget(sphere, 1000), fitness)
    colony.trials[:] = [0, 6, 5, 9, 7, 2]
    return colony, sources


def test_abc_scouts_replace_every_exhausted_source():
    colony, before = _worn_colony()
    colony.scout(BOX, np.random.default_rng(0), limit=5, every=True)
    changed = np.flatnonzero(np.any(colony.sources != before, axis=1))
    assert changed.tolist() == [1, 3, 4]  # every source over the limit, not 2 (at it)
    assert colony.trials.tolist() == [0, 0, 5, 0, 0, 2]
    assert colony.counter.used == 6 + 3  # one evaluation per scout
    np.testing.assert_array_equal(colony.costs, sphere(colony.sources))
    assert colony.stats()["scouts_per_step"] == 3.0


def test_abc_one_scout_rule_replaces_only_the_most_tried_source():
    colony, before = _worn_colony()
    colony.scout(BOX, np.random.default_rng(0), limit=5, every=False)
    changed = np.flatnonzero(np.any(colony.sources != before, axis=1))
    assert changed.tolist() == [3]
    assert colony.trials.tolist() == [0, 6, 5, 0, 7, 2]


def test_abc_scouts_stop_when_the_budget_runs_out():
    colony, before = _worn_colony()
    colony.counter.limit = colony.counter.used + 2
    colony.scout(BOX, np.random.default_rng(0), limit=5, every=True)
    changed = np.flatnonzero(np.any(colony.sources != before, axis=1))
    assert changed.tolist() == [3, 4]  # most-tried first: trials 9 and 7
    assert colony.counter.remaining == 0


def test_abc_keeps_a_better_source_a_scout_threw_away():
    colony, before = _worn_colony()
    colony.costs[3] = -1.0  # the best source is exhausted: the result must still be it
    colony.scout(BOX, np.random.default_rng(0), limit=5, every=True)
    result = colony.result()
    np.testing.assert_array_equal(result.x, before[3])
    assert result.cost == -1.0


def test_abc_defaults_and_rules():
    config = ABCConfig()
    assert (config.limit, config.scouts, config.fitness) == (LIMIT, "all", "paper")
    with pytest.raises(ValueError, match="scouts"):
        ABCConfig(scouts="some")
    with pytest.raises(ValueError, match="fitness"):
        ABCConfig(fitness="exp")


def test_rank_fitness_ranks_linearly_and_ignores_the_spread():
    costs = np.array([4000.0, 3900.0, 1e9, 3950.0])
    np.testing.assert_allclose(rank_fitness(costs), [0.5, 1.0, 0.25, 0.75])
    paper = abc_fitness(costs[[0, 1, 3]])
    assert paper.max() / paper.min() < 1.03  # eq. 8 is nearly flat at these costs
    rank = rank_fitness(costs[[0, 1, 3]])
    assert rank.max() / rank.min() == pytest.approx(3.0)


def test_abc_fitness_option_changes_the_search_and_reports_the_pressure():
    runs = {}
    for fitness in ("paper", "rank"):
        colony = ArtificialBeeColony(population=10, budget=600, fitness=fitness)
        result = colony.minimize(rastrigin, BOX, np.random.default_rng(4))
        runs[fitness] = (result.cost, colony.last_stats)
    assert runs["paper"][0] != runs["rank"][0]
    # Ranking: the best source is exactly Np times as likely as the worst.
    assert runs["rank"][1]["selection_pressure"] == pytest.approx(10.0)
    assert 1.0 < runs["paper"][1]["selection_pressure"] < 10.0


def test_abc_changes_one_dimension_per_neighbour():
    seen = []

    def recorder(x):
        seen.append(x.copy())
        return sphere(x)

    ArtificialBeeColony(population=5, budget=15).minimize(recorder, BOX, np.random.default_rng(0))
    sources, employed = seen[0], seen[1]
    assert np.all(np.count_nonzero(employed != sources, axis=1) <= 1)


def test_de_strategies_by_name():
    baseline = random_search(sphere, BOX, 0, 2000)
    for strategy in MUTATIONS:
        result = DifferentialEvolution(budget=2000, strategy=strategy).minimize(
            sphere, BOX, np.random.default_rng(0)
        )
        assert result.cost < 0.5 * baseline, strategy
    with pytest.raises(ValueError, match="strategy"):
        DifferentialEvolution(strategy="rand/2/exp")


@pytest.mark.parametrize(
    ("factory", "name", "value"),
    [
        (lambda v: ArtificialBeeColony(population=v), "population", 1),
        (lambda v: ArtificialBeeColony(population=v), "population", 2.5),
        (lambda v: ArtificialBeeColony(n_sources=v), "n_sources", 1),  # the old name's own
        (lambda v: ArtificialBeeColony(n_sources=v), "n_sources", 2.5),
        (lambda v: ArtificialBeeColony(limit=v), "limit", 0),
        (lambda v: ArtificialBeeColony(budget=v), "budget", 5),
        (lambda v: DifferentialEvolution(population=v), "population", 3),
        (lambda v: DifferentialEvolution(factor=v), "factor", 0.0),
        (lambda v: DifferentialEvolution(factor=v), "factor", float("nan")),
        (lambda v: DifferentialEvolution(crossover=v), "crossover", 1.5),
        (lambda v: DifferentialEvolution(budget=v), "budget", True),
        (lambda v: ParticleSwarm(population=v), "population", 1),
        (lambda v: ParticleSwarm(swarm=v), "swarm", 1),
        (lambda v: ParticleSwarm(inertia=v), "inertia", 1.0),
        (lambda v: ParticleSwarm(cognitive=v), "cognitive", -0.1),
        (lambda v: ParticleSwarm(social=v), "social", "1.5"),
        (lambda v: ParticleSwarm(v_max=v), "v_max", 0.0),
    ],
)
def test_parameters_are_validated(factory, name, value):
    with pytest.raises(ValueError, match=name):
        factory(value)


def test_run_budget_override_is_validated():
    with pytest.raises(ValueError, match="budget"):
        ArtificialBeeColony().minimize(sphere, BOX, np.random.default_rng(0), budget=3)


def test_search_box_validation_and_wrap():
    with pytest.raises(ValueError, match="upper"):
        SearchBox(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="upper"):
        SearchBox(np.zeros(2), np.ones(3))
    box = headings_box(1)
    np.testing.assert_allclose(
        box.project(np.array([np.pi, -np.pi, 3 * np.pi, 0.5])), [np.pi, np.pi, np.pi, 0.5]
    )
    np.testing.assert_allclose(
        box.difference(np.array([3.1]), np.array([-3.1])), [-2 * np.pi + 6.2]
    )
    with pytest.raises(ValueError, match="dim"):
        headings_box(0)


@pytest.mark.parametrize("bounds", [(-np.pi, np.pi), (-5.12, 5.12), (0.25, 7.0)])
def test_uniform_draws_with_shared_bounds_equal_the_per_dimension_draws(bounds):
    lower, upper = np.full(9, bounds[0]), np.full(9, bounds[1])
    box = SearchBox(lower, upper, periodic=bounds[0] == -np.pi)
    for seed in range(5):
        scalar = box.uniform(np.random.default_rng(seed), 37)
        arrays = np.random.default_rng(seed).uniform(lower, upper, size=(37, 9))
        assert scalar.tobytes() == arrays.tobytes()
        velocity = 0.2 * box.width  # PSO's draw of its first velocities
        assert (
            np.random.default_rng(seed).uniform(-velocity[0], velocity[0], (37, 9)).tobytes()
            == np.random.default_rng(seed).uniform(-velocity, velocity, (37, 9)).tobytes()
        )


def test_budget_refuses_to_overrun():
    counter = Budget(sphere, 5)
    counter(np.zeros((5, 2)))
    with pytest.raises(RuntimeError, match="budget"):
        counter(np.zeros((1, 2)))


@pytest.mark.parametrize("index", [0, 1, 2], ids=["abc", "de", "pso"])
def test_boxes_the_compiled_steps_do_not_cover_are_refused_by_name(index):
    uneven = SearchBox(np.array([-1.0, -2.0]), np.array([1.0, 2.0]))
    off_centre = SearchBox(np.zeros(2), np.full(2, 1.0), periodic=True)
    for box in (uneven, off_centre):
        with pytest.raises(ValueError, match="box: the optimizers search boxes"):
            optimizers(100)[index].minimize(sphere, box, np.random.default_rng(0))
