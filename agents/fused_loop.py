"""An optimizer's run and the heading objective in one compiled loop (numba, optional).

:func:`agents.optimizer_loop.drive` runs an optimizer kernel of
:mod:`agents.optimizer_kernels` and returns to Python for every objective call. When the
objective is a :class:`~agents.objective.HeadingObjective` whose ``evaluate`` is the
compiled one (:meth:`~agents.objective.HeadingObjective.fused_arguments`), the loops
here call the kernel and ``evaluate_kernels.score`` in turn without leaving the
compiled code, until the run ends or ABC's scouts are due (their rows come from the
run's numpy generator, in Python). The kernels and the scores are the same calls on
the same arrays, so the run's result is the same bit for bit (tests compare the two).
"""

from __future__ import annotations

from typing import Any

from abc_env.agents.evaluate_kernels import EVALUATE
from abc_env.agents.optimizer_kernels import KERNELS
from abc_env.kernels import import_numba

__all__ = ["NONFINITE", "fused_loop"]

NONFINITE = -3
"""A fused loop's return when a score is not finite (``evaluate`` raises there)."""

_numba = import_numba()
_LOOPS: dict[Any, Any] = {}
"""Kernel -> its fused loop."""

if _numba is not None and EVALUATE is not None and KERNELS is not None:
    _score = EVALUATE.score
    _abc, _de, _pso = KERNELS.abc_scored, KERNELS.de_generation, KERNELS.pso_generation

    # One loop per kernel (a loop taking the kernel as an argument is not cached).
    @_numba.njit(cache=True, fastmath=False)
    def _abc_loop(bound, clock, batch, rows, lengths, field, arguments):  # pragma: no cover
        # Score batch[:rows], give the costs to the kernel, while it asks for rows;
        # returns what it returned last (0, SCOUTS_DUE, -1), or NONFINITE.
        while rows > 0:
            costs, finite = _score(batch, rows, lengths, field, arguments)
            if not finite:
                return NONFINITE
            rows = _abc(*bound, clock, costs)
        return rows

    @_numba.njit(cache=True, fastmath=False)
    def _de_loop(bound, clock, batch, rows, lengths, field, arguments):  # pragma: no cover
        # As _abc_loop, for DE's generations.
        while rows > 0:
            costs, finite = _score(batch, rows, lengths, field, arguments)
            if not finite:
                return NONFINITE
            rows = _de(*bound, clock, costs)
        return rows

    @_numba.njit(cache=True, fastmath=False)
    def _pso_loop(bound, clock, batch, rows, lengths, field, arguments):  # pragma: no cover
        # As _abc_loop, for PSO's iterations.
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
    ``fused_arguments()`` is None; ``loop(bound, clock, batch, rows, *scorer)``.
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
