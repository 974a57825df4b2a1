"""What every compiled optimizer step shares (numba): the run's clock, the box, one element.

The contract of a step is in :mod:`~abc_env.agents.optimizers.engine.kernels`; ABC's steps
(:mod:`~abc_env.agents.optimizers.engine.abc_kernels`) and the others read these inlined helpers
and clock fields.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = ["CLOCK_SIZE", "DRAWS_DUE", "box_constants"]

# numba freezes these globals into the cached machine code of the kernels that read them,
# and checks only each kernel's own file: after a change here, clear the __pycache__ *.nbi.
CLOCK_CALL, CLOCK_USED, CLOCK_ROWS, CLOCK_LIMIT, CLOCK_CALLS, CLOCK_DRAWS = range(6)
"""The shared fields of a run's clock, a (:data:`CLOCK_SIZE`,) int64 array: the generation of
the next candidates (ABC: 1 once its first call ran), the evaluations used, the rows asked
to be scored next, the evaluations allowed, the generations (ABC: cycles) of the run, and
the rows the loop is to draw on :data:`DRAWS_DUE`. Fields 6 and up are the kernel's own."""

CLOCK_SIZE = 16
DRAWS_DUE = -2
"""A kernel's answer when it needs random rows: the loop fills the first
``clock[CLOCK_DRAWS]`` rows of the batch with ``rng.random()`` (C order, as
``rng.random(out=batch[:k])``) and calls the kernel again with no costs."""


def box_constants(box: Any) -> tuple[bool, float, float, float, float]:
    """``(periodic, lower, upper, width, 1 / width)`` of a box the kernels cover.

    Args:
        box: a :class:`~abc_env.agents.optimizers.box.SearchBox`.

    Raises:
        ValueError: for per-dimension bounds, or a periodic box that is not centred.
    """
    shared = box.shared_bounds
    if shared is None or (box.periodic and not box.centred):
        raise ValueError(
            "box: the optimizers search boxes whose dimensions share one pair of bounds "
            f"(centred if periodic), got lower={box.lower}, upper={box.upper}, "
            f"periodic={box.periodic}"
        )
    lower, upper, width = shared
    return bool(box.periodic), lower, upper, width, 1.0 / width


# -- One element's box arithmetic (inlined): SearchBox.fold and SearchBox.difference.


@numba.njit(cache=True, fastmath=False, inline="always")
def bring_in(x, periodic, lower, upper, width, inverse):  # pragma: no cover - compiled
    # One value into the box: subtract whole turns (centred periodic) or clip.
    if periodic:
        return x - np.rint(x * inverse) * width
    return max(min(x, upper), lower)


@numba.njit(cache=True, fastmath=False, inline="always")
def arc(a, b, periodic, width, inverse):  # pragma: no cover - compiled
    # a - b, as the shortest signed arc when periodic.
    delta = a - b
    if periodic:
        delta = delta - np.rint(delta * inverse) * width
    return delta


# -- A run's clock: the rows scored, and the rows asked next.


@numba.njit(cache=True, fastmath=False, inline="always")
def clock_take(clock, scored):  # pragma: no cover - compiled
    # The rows the last call asked for, now scored: counted, and returned (-1 if the
    # costs scored are not that many; the loop raises).
    rows = clock[CLOCK_ROWS]
    if len(scored) != rows:
        return -1
    clock[CLOCK_USED] += rows
    return rows


@numba.njit(cache=True, fastmath=False, inline="always")
def clock_ask(clock, n):  # pragma: no cover - compiled
    # Ask for up to n rows, as many as the budget has left; returns how many.
    rows = min(n, clock[CLOCK_LIMIT] - clock[CLOCK_USED])
    clock[CLOCK_ROWS] = rows
    return rows


@numba.njit(cache=True, fastmath=False, inline="always")
def clock_next(clock, count):  # pragma: no cover - compiled
    # After a selection of count rows (-1: refused), the generation whose candidates are
    # made next, counted; -1 when the run is over (its last generation selected) or refused.
    generation = clock[CLOCK_CALL]
    clock[CLOCK_CALL] = generation + 1
    if count < 0 or generation == clock[CLOCK_CALLS]:
        return -1
    return generation


@numba.njit(cache=True, fastmath=False, inline="always")
def clock_draw(clock, n):  # pragma: no cover - compiled
    # Ask the loop for n rows of draws (DRAWS_DUE), nothing scored meanwhile.
    clock[CLOCK_DRAWS] = n
    clock[CLOCK_ROWS] = 0
    return DRAWS_DUE


@numba.njit(cache=True, fastmath=False, inline="always")
def least(costs, n):  # pragma: no cover - compiled
    # The first index of the least of costs[:n] (np.argmin without NaNs).
    best = 0
    for i in range(1, n):
        if costs[i] < costs[best]:
            best = i
    return best
