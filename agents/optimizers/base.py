"""What the swarm optimizers share: the search box, the result, the evaluation budget.

An objective is any callable ``f(x: (P, D) float64) -> (P,) float64`` that scores a whole
population in one call (see :class:`agents.objective.HeadingObjective`); a budget counts
rows scored, i.e. objective evaluations.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from abc_env.agents.validation import check_int

__all__ = [
    "BUDGET",
    "EQUAL_EVALUATIONS",
    "EQUAL_ITERATIONS",
    "FLOAT64",
    "POPULATION",
    "PROTOCOLS",
    "Budget",
    "Objective",
    "OptimizeResult",
    "SearchBox",
    "configured",
    "headings_box",
    "initial_population",
    "split_options",
    "take_options",
]

POPULATION = 50
"""Default population of the three optimizers (ABC's Np, DE's members, PSO's particles).

[recon] Not in the paper; docs/model.md (section "ABC") reconstructs Np = 20. 50 is used
instead: the objective is vectorized over candidates and a call has a fixed cost of ~50
numpy calls, so at Np = 20 a candidate costs ~1.7x what it costs at 50. The budget
(:data:`BUDGET` evaluations per step) is unchanged, so ABC runs ~19 cycles instead of ~48;
the planning tests (every robot home without contact on paper_o4 and paper_o8, geodesic
on every map) hold at 50. The same for all three, so comparisons stay fair;
``n_sources=20`` (``population``, ``swarm``) gives the reconstructed value.
"""

BUDGET = 2000
"""Default objective evaluations per optimizer run (one planning step) [recon]: Np = 20
food sources over max_iter = 50 cycles of 2 Np evaluations (docs/model.md, "ABC"). The
same for ABC, DE and PSO under :data:`EQUAL_EVALUATIONS` (the equal-budget rule [recon]:
the paper's pseudo-code runs every algorithm for ``Maxiter`` iterations and states no
evaluation budget)."""

EQUAL_EVALUATIONS = "equal-evaluations"
"""Protocol [recon]: every optimizer spends the same objective evaluations per step
(:data:`BUDGET`), so ABC (2 Np evaluations a cycle) runs about half the iterations of DE
and PSO (Np a generation). The default; not the paper's: its pseudo-code runs every
algorithm for ``Maxiter`` iterations and states no evaluation budget."""

EQUAL_ITERATIONS = "equal-iterations"
"""Protocol [recon]: every optimizer runs the same number of generations/cycles per step at
the same population, and spends what that costs (counted, never capped): DE and PSO Np
evaluations a generation, ABC 2 Np a cycle plus one per scout, each plus the Np of the
initial population. The paper's reading of ``Maxiter``, whose value it does not give."""

PROTOCOLS: tuple[str, ...] = (EQUAL_EVALUATIONS, EQUAL_ITERATIONS)
"""The comparison protocols a planner runs under (``PlannerConfig.protocol``)."""

UNLIMITED = sys.maxsize
"""The evaluation limit of a run counted in iterations: no cap, only a count."""

_Config = TypeVar("_Config")


def configured(
    kind: type[_Config], config: _Config | None, overrides: Mapping[str, Any]
) -> _Config:
    """``config`` (default ``kind()``) with ``overrides`` replacing some of its fields.

    Args:
        kind: a frozen dataclass type (e.g. :class:`agents.abc.ABCConfig`).
        config: an instance of ``kind``, or None for its defaults.
        overrides: field name -> value; the dataclass validates the result.

    Without overrides this returns ``config`` itself, or one shared ``kind()`` (the
    configs are frozen), so a per-step caller pays no validation.

    Raises:
        ValueError: for a ``config`` of another type or a name that is not a field.
    """
    if config is None:
        config = _default(kind)  # type: ignore[arg-type]
    elif not isinstance(config, kind):
        raise ValueError(f"config: expected a {kind.__name__}, got {type(config).__name__}")
    if not overrides:
        return config
    names = {f.name for f in dataclasses.fields(kind)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(
            f"{unknown[0]}: not an option of {kind.__name__} (options: {', '.join(sorted(names))})"
        )
    return dataclasses.replace(config, **overrides)  # type: ignore[type-var]


@functools.cache
def _default(kind: type[_Config]) -> _Config:
    """The one default instance of a frozen config type."""
    return kind()


Objective = Callable[[np.ndarray], np.ndarray]
"""A population objective: ``(P, D)`` float64 decision vectors -> ``(P,)`` costs."""


def split_options(kinds: tuple[type, ...], options: dict[str, Any]) -> list[dict[str, Any]]:
    """Share keyword ``options`` out among the config types whose field each one names.

    Raises:
        ValueError: naming an option that is a field of none of ``kinds``.
    """
    parts: list[dict[str, Any]] = [{} for _ in kinds]
    for name, value in options.items():
        for part, kind in zip(parts, kinds, strict=True):
            if name in {f.name for f in dataclasses.fields(kind)}:
                part[name] = value
                break
        else:
            known = sorted(f.name for kind in kinds for f in dataclasses.fields(kind))
            raise ValueError(f"{name}: not a planner option (options: {', '.join(known)})")
    return parts


def take_options(kind: type, options: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split ``options`` into the fields of ``kind`` and the rest."""
    names = {f.name for f in dataclasses.fields(kind)}
    own = {k: v for k, v in options.items() if k in names}
    return own, {k: v for k, v in options.items() if k not in names}


@dataclass(frozen=True)
class OptimizeResult:
    """What an optimizer returns.

    Attributes:
        x: (D,) float64, the best decision vector found.
        cost: its objective value.
        evaluations: objective evaluations used (rows scored), <= the budget.
    """

    x: np.ndarray
    cost: float
    evaluations: int

    @classmethod
    def best_of(cls, rows: np.ndarray, costs: np.ndarray, evaluations: int) -> OptimizeResult:
        """The first row of least cost (a copy) among ``rows`` (n, D) with ``costs`` (n,)."""
        best = int(costs.argmin())
        return cls(x=rows[best].copy(), cost=float(costs[best]), evaluations=evaluations)


@dataclass(frozen=True, eq=False)
class SearchBox:
    """The box ``[lower, upper]^D`` an optimizer searches, optionally periodic.

    Periodic boxes (headings) identify ``lower`` with ``upper``: points wrap into
    ``(lower, upper]`` (so headings land in (-pi, pi]) and the difference of two points
    is the shortest signed arc, so an ABC/DE/PSO step never jumps the long way round
    the circle [recon: the paper's eq. 9 writes the plain difference]. Non-periodic
    boxes clip.

    Attributes:
        lower: (D,) float64 lower bounds.
        upper: (D,) float64 upper bounds, > lower.
        periodic: wrap instead of clip.
    """

    lower: np.ndarray
    upper: np.ndarray
    periodic: bool = False
    _same: tuple[float, float, float] | None = field(init=False, repr=False, default=None)
    _centred: bool = field(init=False, repr=False, default=False)

    def __post_init__(self) -> None:
        lower = np.array(self.lower, dtype=np.float64).reshape(-1)
        upper = np.array(self.upper, dtype=np.float64).reshape(-1)
        if lower.shape != upper.shape:
            raise ValueError(f"upper: expected {lower.shape[0]} bounds, got {upper.shape[0]}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError(f"lower/upper: bounds must be finite, got {lower}, {upper}")
        if np.any(upper <= lower):
            index = int(np.flatnonzero(upper <= lower)[0])
            raise ValueError(
                f"upper[{index}]: must be > lower[{index}] = {lower[index]}, got {upper[index]}"
            )
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "periodic", bool(self.periodic))
        object.__setattr__(self, "_centred", bool(np.all(lower == -upper)))
        if np.all(lower == lower[0]) and np.all(upper == upper[0]):
            # Every dimension has the same bounds: scalar arithmetic, no gathers.
            same = (float(lower[0]), float(upper[0]), float(upper[0] - lower[0]))
            object.__setattr__(self, "_same", same)

    @property
    def dim(self) -> int:
        """Number of decision variables D."""
        return len(self.lower)

    @property
    def uniform_bounds(self) -> bool:
        """Whether every dimension has the same bounds."""
        return self._same is not None

    @property
    def width(self) -> np.ndarray:
        """(D,) float64, ``upper - lower``."""
        return self.upper - self.lower

    def project(self, x: np.ndarray, columns: np.ndarray | slice = slice(None)) -> np.ndarray:
        """Wrap (periodic) or clip ``x`` into the box; ``columns`` picks the bounds used.

        Args:
            x: (..., k) values, where k matches the selected ``columns``.
            columns: which dimensions the last axis of ``x`` holds (default: all D).
        """
        lower: float | np.ndarray  # scalars when every dimension has the same bounds
        upper: float | np.ndarray
        width: float | np.ndarray
        if self._same is not None:
            lower, upper, width = self._same
        else:
            lower, upper = self.lower[columns], self.upper[columns]
            width = upper - lower
        if self.periodic:
            return upper - np.mod(upper - x, width)
        return np.minimum(np.maximum(x, lower), upper)

    def difference(
        self, a: np.ndarray, b: np.ndarray, columns: np.ndarray | slice = slice(None)
    ) -> np.ndarray:
        """``a - b``, as the shortest signed arc when periodic.

        Args:
            a: (..., k) points.
            b: (..., k) points.
            columns: which dimensions the last axis holds (default: all D).
        """
        delta = a - b
        if self.periodic:
            width = self._same[2] if self._same is not None else self.width[columns]
            delta -= width * np.rint(delta / width)
        return delta

    def fold(self, x: np.ndarray) -> np.ndarray:
        """Bring ``x`` ((..., D) points less than one width outside the box) back, in place.

        The cheap form of :meth:`project` for an optimizer's step from a point inside
        the box: periodic boxes subtract ``width * rint(x / width)`` (centred boxes such
        as the headings' (-pi, pi]; exact for points inside, which stay as they are, and
        for points outside, which move by exactly one width), other boxes clip. A point
        within rounding of a periodic box's edge may land on either side of it.

        Returns:
            ``x``, modified.
        """
        lower, upper, width = self._bounds
        if self.periodic and self._centred:
            turns = np.multiply(x, 1.0 / width)
            np.rint(turns, out=turns)
            turns *= width
            x -= turns
        elif self.periodic:
            x[...] = self.project(x)
        else:
            np.minimum(x, upper, out=x)
            np.maximum(x, lower, out=x)
        return x

    def arc(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``a - b`` for points inside the box, as the shortest signed arc when periodic.

        The cheap form of :meth:`difference` (same formula, fewer temporaries).

        Args:
            a: (..., D) points in the box.
            b: (..., D) points in the box.

        Returns:
            A new (..., D) array.
        """
        delta = np.subtract(a, b)
        if self.periodic:
            width = self._bounds[2]
            turns = np.multiply(delta, 1.0 / width)
            np.rint(turns, out=turns)
            turns *= width
            delta -= turns
        return delta

    @property
    def _bounds(self) -> tuple[Any, Any, Any]:
        """(lower, upper, width): scalars when every dimension has the same bounds."""
        if self._same is not None:
            return self._same
        return self.lower, self.upper, self.width

    def uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, D) points drawn uniformly in the box from ``rng``.

        Shared bounds go to ``rng.uniform`` as scalars: the same numbers as the per-
        dimension arrays (``low + (high - low) * u`` per element, in order; tested), at a
        fifth of the cost.
        """
        if self._same is not None:
            return rng.uniform(self._same[0], self._same[1], size=(n, self.dim))
        return rng.uniform(self.lower, self.upper, size=(n, self.dim))


def headings_box(dim: int) -> SearchBox:
    """The periodic box (-pi, pi]^dim of ``dim`` absolute headings, radians.

    Boxes are immutable, so one box per ``dim`` is built and then reused.
    """
    return _headings_box(check_int("dim", dim, minimum=1))


@functools.lru_cache(maxsize=64)
def _headings_box(dim: int) -> SearchBox:
    return SearchBox(np.full(dim, -np.pi), np.full(dim, np.pi), periodic=True)


FLOAT64 = np.dtype(np.float64)
"""The native float64 dtype (the singleton every float64 array of native order shares): an
objective's costs are taken as they are when ``type(costs) is np.ndarray and costs.dtype is
FLOAT64`` (:meth:`Budget.checked`, and the compiled loops' inline test of the same)."""


class Budget:
    """Counts objective evaluations against a limit and remembers the best row seen.

    Args:
        objective: the population objective.
        limit: the most rows that may be scored.
        track_best: remember the best row seen (an optimizer that keeps its best
            members itself passes False and saves an argmin and a copy per call).
    """

    def __init__(self, objective: Objective, limit: int, track_best: bool = True) -> None:
        self._objective = objective
        self.limit = limit
        self.track_best = track_best
        self.used = 0
        self.best_x: np.ndarray | None = None
        self.best_cost = np.inf

    @property
    def remaining(self) -> int:
        """Rows that may still be scored."""
        return self.limit - self.used

    def __call__(self, population: np.ndarray) -> np.ndarray:
        """Score ``population`` ((P, D), P <= remaining) and track the best row."""
        count = len(population)
        if count > self.limit - self.used:
            raise RuntimeError(f"budget: {count} rows asked, {self.remaining} left")
        costs = self.checked(self._objective(population), count)
        self.used += count
        if count and self.track_best:
            best = int(costs.argmin())
            cost = float(costs[best])
            if cost < self.best_cost:
                self.best_cost = cost
                self.best_x = population[best].copy()
        return costs

    @property
    def objective(self) -> Objective:
        """The objective, for a compiled loop that counts its rows itself (:meth:`record`)."""
        return self._objective

    def checked(self, costs: Any, count: int) -> np.ndarray:
        """``costs`` as a (count,) float64 array.

        Raises:
            ValueError: naming the shape, for costs of another shape.
        """
        if type(costs) is not np.ndarray or costs.dtype is not FLOAT64:
            costs = np.asarray(costs, dtype=np.float64)
        if costs.ndim != 1 or len(costs) != count:
            raise ValueError(f"objective: expected ({count},) costs, got shape {costs.shape}")
        return costs

    def record(self, rows: int) -> None:
        """Count ``rows`` scored by a loop that called :attr:`objective` itself.

        Only for a budget that does not track the best row (it never saw the rows).

        Raises:
            RuntimeError: past the limit, or for a budget that tracks the best row.
        """
        if self.track_best or rows > self.limit - self.used:
            raise RuntimeError(f"budget: {rows} rows recorded, {self.remaining} left")
        self.used += rows

    def result(self) -> OptimizeResult:
        """The best row seen so far as an :class:`OptimizeResult`."""
        if self.best_x is None:
            raise RuntimeError("budget: nothing was evaluated")
        return OptimizeResult(x=self.best_x, cost=self.best_cost, evaluations=self.used)


def initial_population(
    box: SearchBox, size: int, rng: np.random.Generator, initial: np.ndarray | None
) -> np.ndarray:
    """(size, D) starting points: the rows of ``initial`` first, the rest uniform.

    Args:
        box: the search box.
        size: population size.
        rng: the generator for the uniform rows.
        initial: (m, D) warm-start rows (m <= size), projected into the box, or None.
    """
    population = box.uniform(rng, size)
    if initial is not None:
        initial = np.asarray(initial, dtype=np.float64)
        if initial.ndim != 2 or initial.shape[1] != box.dim:
            raise ValueError(f"initial: expected shape (m, {box.dim}), got {initial.shape}")
        if len(initial) > size:
            raise ValueError(f"initial: at most {size} rows (the population), got {len(initial)}")
        if not np.isfinite(initial).all():
            raise ValueError("initial: non-finite values")
        population[: len(initial)] = box.project(initial)
    return population


def run_budget(default: int, override: int | None, minimum: int) -> int:
    """The evaluations for one optimizer run: ``override`` if given, else ``default``.

    Raises:
        ValueError: if ``override`` is not an integer >= ``minimum`` (the population).
    """
    if override is None:
        return default
    return check_int("budget", override, minimum=minimum)


def run_limit(
    default: int, budget: int | None, iterations: int | None, minimum: int
) -> tuple[int, int | None]:
    """The evaluation limit and iteration count of one optimizer run.

    Under :data:`EQUAL_EVALUATIONS` (``iterations`` None) a run stops when its budget
    (``budget``, else ``default``) is spent; under :data:`EQUAL_ITERATIONS` it runs
    ``iterations`` generations/cycles and its evaluations are counted without a cap.

    Returns:
        ``(limit, iterations)``: :data:`UNLIMITED` and the checked count, or the budget
        and None.

    Raises:
        ValueError: for both a ``budget`` and ``iterations``, an ``iterations`` that is
            not an integer >= 1, or a budget that is not an integer >= ``minimum``.
    """
    if iterations is None:
        return run_budget(default, budget, minimum), None
    if budget is not None:
        raise ValueError(
            f"budget: a run counted in iterations ({iterations}) takes no budget, got {budget}"
        )
    return UNLIMITED, check_int("iterations", iterations, minimum=1)
