"""The loop that drives an optimizer's compiled step between objective calls.

:func:`drive` runs one optimizer run (:class:`~abc_env.agents.optimizers.optimizer.Run`):
the objective (Python) scores the rows the kernel asks for, the kernel selects with the
costs and makes the next rows (the contract of :mod:`~abc_env.agents.optimizers.engine.kernels`),
and the run's counts live in its clock, so no Python bookkeeping runs between two
objective calls. For the heading objective the rest of the run is one compiled call
(:mod:`~abc_env.agents.optimizers.engine.fused_loop`).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np

from abc_env.agents.optimizers.engine.fused_loop import NONFINITE, fused_loop
from abc_env.agents.optimizers.engine.kernel_base import (
    CLOCK_CALLS,
    CLOCK_DRAWS,
    CLOCK_LIMIT,
    CLOCK_ROWS,
    CLOCK_SIZE,
    CLOCK_USED,
    DRAWS_DUE,
)

if TYPE_CHECKING:
    from abc_env.agents.optimizers.base import Budget
    from abc_env.agents.optimizers.optimizer import Run

__all__ = ["drive"]

_NOTHING = np.empty(0)  # the costs of a call that nothing was scored for
_FLOAT64 = np.dtype(np.float64)


def drive(run: Run, counter: Budget, rounds: int, rng: np.random.Generator) -> np.ndarray:
    """Run ``run``'s kernel to the end of the run: one compiled call between objective calls.

    The kernel is called with ``run.bound``, the run's clock and the costs of the rows of
    ``run.batch`` it asked for (none on the first call). Each call returns how many rows
    to score next (fewer than a population to land on ``counter``'s limit), 0 when the
    run is over, or ``DRAWS_DUE`` (then ``rng.random`` fills the rows it asked for and it
    is called again with no costs). ``counter`` (its ``used`` count) is brought up to date
    at the end.

    Args:
        run: the optimizer's kernel, its bound arguments and its batch.
        counter: the run's budget; its objective scores the batch's rows.
        rounds: the generations (ABC: cycles) of the run, >= 1.
        rng: the run's generator, for the draws a kernel asks for.

    Returns:
        The run's clock at its end.

    Raises:
        ValueError: if the objective returns costs of another shape than asked, or a
            fused heading objective scores a non-finite heading.
    """
    clock = np.zeros(CLOCK_SIZE, dtype=np.int64)
    clock[CLOCK_LIMIT], clock[CLOCK_CALLS] = counter.limit - counter.used, rounds
    batch = run.batch
    step = functools.partial(run.kernel, *run.bound, clock)
    objective = counter.objective
    fused = fused_loop(run.kernel, objective)
    costs = _NOTHING
    rows = step(costs)
    while rows:
        if fused is not None:  # the kernel, the objective and the draws, compiled
            loop, scorer = fused
            rows = loop(run.bound, rng, clock, batch, rows, *scorer)
            if rows == NONFINITE:
                raise ValueError("thetas: headings must be finite")  # as evaluate says
            fused = None  # the run is over (or the kernel refused its costs: below)
        elif rows > 0:
            costs = objective(batch[:rows])
            if type(costs) is not np.ndarray or costs.dtype is not _FLOAT64 or costs.ndim != 1:
                costs = counter.checked(costs, rows)  # Budget.checked's own test, inlined
            rows = step(costs)
        elif rows == DRAWS_DUE:
            rng.random(out=batch[: clock[CLOCK_DRAWS]])
            rows = step(_NOTHING)
        else:
            asked = clock[CLOCK_ROWS]
            raise ValueError(f"objective: expected ({asked},) costs, got shape {costs.shape}")
    counter.record(int(clock[CLOCK_USED]))
    return clock
