"""An optimizer's run and the heading objective in one compiled loop (numba, optional).

:func:`agents.optimizer_loop.drive` runs an optimizer kernel of
:mod:`agents.optimizer_kernels` and returns to Python for every objective call. When the
objective is a :class:`~agents.objective.HeadingObjective` whose ``evaluate`` is the
compiled one (:meth:`~agents.objective.HeadingObjective.fused_arguments`), the loops
here call the kernel and ``evaluate_kernels.score`` in turn without leaving the
compiled code, ABC's scouts included (their rows drawn from the run's numpy generator
inside the loop), until the run ends. The kernels, the scores and the draws are the
same calls on the same arrays and generator, so the run's result and the generator's
state after it are the same bit for bit (tests compare the two).
"""

from __future__ import annotations

from typing import Any

from abc_env.agents.objective.evaluate_kernels import EVALUATE
from abc_env.agents.optimizers.kernels import ABC_SCOUTS, KERNELS, SCOUTS_DUE
from abc_env.envs.observation_kernels import import_numba

__all__ = ["NONFINITE", "fused_loop"]

NONFINITE = -3
"""A fused loop's return when a score is not finite (``evaluate`` raises there)."""

_numba = import_numba()
_LOOPS: dict[Any, Any] = {}
"""Kernel -> its fused loop."""

if _numba is not None and EVALUATE is not None and KERNELS is not None:
    _score = EVALUATE.score
    _abc, _de, _pso = KERNELS.abc_scored, KERNELS.de_generation, KERNELS.pso_generation
    _place = KERNELS.abc_scouts_placed

    # One loop per kernel (a loop taking the kernel as an argument is not cached).
    @_numba.njit(cache=True, fastmath=False)
    def _abc_loop(bound, place, rng, clock, batch, rows, lengths, field,
                  arguments):  # fmt: skip  # pragma: no cover - compiled
        # Score batch[:rows], give the costs to the kernel, while it asks for rows; when
        # the scouts are due, draw their rows from ``rng`` as drive does (numba's
        # Generator.random() is numpy's next double of the same generator, filling the
        # rows in C order as rng.random(out=...) does) and place them (``place``: the
        # leading arguments of abc_scouts_placed). Returns the kernel's last answer (0 at
        # the end, -1), or NONFINITE.
        while True:
            if rows > 0:
                costs, finite = _score(batch, rows, lengths, field, arguments)
                if not finite:
                    return NONFINITE
                rows = _abc(*bound, clock, costs)
            elif rows == SCOUTS_DUE:
                for i in range(clock[ABC_SCOUTS]):
                    for j in range(batch.shape[1]):
                        batch[i, j] = rng.random()
                rows = _place(*place, clock)
            else:
                return rows

    @_numba.njit(cache=True, fastmath=False)
    def _de_loop(bound, place, rng, clock, batch, rows, lengths, field,
                 arguments):  # fmt: skip  # pragma: no cover - compiled
        # As _abc_loop, for DE's generations (no scouts: ``place`` and ``rng`` unused).
        while rows > 0:
            costs, finite = _score(batch, rows, lengths, field, arguments)
            if not finite:
                return NONFINITE
            rows = _de(*bound, clock, costs)
        return rows

    @_numba.njit(cache=True, fastmath=False)
    def _pso_loop(bound, place, rng, clock, batch, rows, lengths, field,
                  arguments):  # fmt: skip  # pragma: no cover - compiled
        # As _de_loop, for PSO's iterations.
        while rows > 0:
            costs, finite = _score(batch, rows, lengths, field, arguments)
            if not finite:
                return NONFINITE
            rows = _pso(*bound, clock, costs)
        return rows

    _LOOPS = {_abc: _abc_loop, _de: _de_loop, _pso: _pso_loop}


def fused_loop(kernel: Any, objective: Any) -> tuple[Any, tuple[Any, ...]] | None:
    """``(loop, scorer)`` to run ``kernel`` fused with ``objective``, or None.

    ``objective`` is what the run scores with: a ``HeadingObjective`` or its bound
    ``evaluate``. None for any other objective, or one whose
    ``fused_arguments()`` is None; ``loop(bound, place, rng, clock, batch, rows,
    *scorer)`` (``place``: ``abc_scouts_placed``'s leading arguments, ABC's only).
    """
    loop = _LOOPS.get(kernel)
    if loop is None:
        return None
    owner = getattr(objective, "__self__", objective)
    offer = getattr(owner, "fused_arguments", None)
    if offer is None:
        return None
    if owner is not objective and getattr(objective, "__func__", None) is not type(owner).evaluate:
        return None  # another method of the objective
    scorer = offer()
    return None if scorer is None else (loop, scorer)
