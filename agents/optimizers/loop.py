"""The loop that drives a compiled optimizer kernel between objective calls.

:func:`drive` runs an ABC, DE or PSO run on the kernels of :mod:`agents.optimizer_kernels`:
the objective (Python, numpy) scores the rows a kernel asks for, the kernel selects with
the costs and makes the next rows, and returns how many to score. The loop's counts (the
rows asked and used, the generation or cycle, ABC's phase) live in the run's clock, an
int64 array the kernels read and write (its layout: ``optimizer_kernels.CLOCK_*`` and
``ABC_*``), so no Python bookkeeping runs between two objective calls. For the heading
objective the objective calls are compiled too (:mod:`agents.fused_loop`).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from abc_env.agents.optimizers.base import FLOAT64, Budget
from abc_env.agents.optimizers.fused_loop import NONFINITE, fused_loop
from abc_env.agents.optimizers.kernels import (
    ABC_SCOUTS,
    CLOCK_CALLS,
    CLOCK_LIMIT,
    CLOCK_ROWS,
    CLOCK_SIZE,
    CLOCK_USED,
    SCOUTS_DUE,
)

__all__ = ["drive"]

_NOTHING = np.empty(0)  # the costs of the first kernel call, which nothing was scored for


def drive(
    kernel: Any,
    bound: tuple[Any, ...],
    counter: Budget,
    batch: np.ndarray,
    rounds: int,
    rng: np.random.Generator | None = None,
    place: functools.partial[int] | None = None,
) -> np.ndarray:
    """Drive an optimizer kernel over its run: one compiled call between two objective calls.

    The kernel is called with ``bound`` (the run's arrays and constants), the run's clock
    and the costs of the rows of ``batch`` it asked for (none on the first call). Each
    call selects with those costs, makes the next candidates in ``batch`` and returns how
    many of its rows to score next (a whole population, or fewer to land on the budget
    of ``counter``, an :class:`agents.search.Budget` brought up to date at the end), 0
    when the run is over, or :data:`SCOUTS_DUE` (then the scouts' rows are drawn from
    ``rng`` and ``place(clock)`` returns the rows to score). So no Python bookkeeping
    runs between objective calls. When ``counter``'s objective is a heading objective
    with the compiled evaluate, the rest of the run is one call of its fused loop
    (:func:`agents.fused_loop.fused_loop`): the same kernels, scores and draws.

    Args:
        kernel: the compiled step (``abc_scored``, ``de_generation``, ``pso_generation``).
        bound: its leading arguments, the run's arrays and constants.
        counter: the run's budget; its objective scores ``batch``'s rows.
        batch: the candidates' array whose first rows the kernel asks to be scored.
        rounds: the generations (or cycles) of the run, >= 1.
        rng: ABC's generator for the scouts' rows (None: scouts are never due).
        place: ABC's placing kernel with its leading arguments bound, ``(clock) -> rows``,
            called after the scouts' draw.

    Returns:
        The run's clock at its end.

    Raises:
        ValueError: if the objective returns costs of another shape than asked.
    """
    clock = np.zeros(CLOCK_SIZE, dtype=np.int64)
    clock[CLOCK_LIMIT], clock[CLOCK_CALLS] = counter.limit - counter.used, rounds
    step = functools.partial(kernel, *bound, clock)
    objective = counter.objective
    fused = fused_loop(kernel, objective)
    costs = _NOTHING
    rows = step(costs)
    while rows:
        if fused is not None:  # the kernel, the objective and the scouts, compiled
            loop, scorer = fused
            arguments = () if place is None else place.args
            rows = loop(bound, arguments, rng, clock, batch, rows, *scorer)
            if rows == NONFINITE:
                raise ValueError("thetas: headings must be finite")  # as evaluate says
            fused = None  # the run is over (or the kernel refused its costs: below)
        elif rows > 0:
            costs = objective(batch[:rows])
            if type(costs) is not np.ndarray or costs.dtype is not FLOAT64 or costs.ndim != 1:
                costs = counter.checked(costs, rows)  # Budget.checked's own test, inlined
            rows = step(costs)
        elif rows == SCOUTS_DUE and rng is not None and place is not None:
            rng.random(out=batch[: clock[ABC_SCOUTS]])
            rows = place(clock)
        else:
            asked = clock[CLOCK_ROWS]
            raise ValueError(f"objective: expected ({asked},) costs, got shape {costs.shape}")
    counter.record(int(clock[CLOCK_USED]))
    return clock
