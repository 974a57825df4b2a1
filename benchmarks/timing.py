"""Timing helper shared by the benchmarks (run as scripts: ``python benchmarks/NAME.py``)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any


def best_time(function: Callable[[], object], number: int, repeats: int) -> float:
    """Seconds per call of ``function``: the minimum over ``repeats`` of ``number`` calls."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            function()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def best_time_each(function: Callable[[Any], object], inputs: Sequence[Any], repeats: int) -> float:
    """Seconds per call of ``function(x)`` over ``inputs``, each input once per pass.

    The minimum over ``repeats`` passes. Each call gets its own input, so the CPU cannot
    learn one repeated input (its branch prediction), as it does in :func:`best_time`'s
    repeated calls on the same values.
    """

    def one_pass() -> None:
        for value in inputs:
            function(value)

    return best_time(one_pass, 1, repeats) / len(inputs)
