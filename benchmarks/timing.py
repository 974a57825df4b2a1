"""Timing helper shared by the benchmarks (run as scripts: ``python benchmarks/NAME.py``)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable


def best_time(function: Callable[[], object], number: int, repeats: int) -> float:
    """Seconds per call of ``function``: the minimum over ``repeats`` of ``number`` calls."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            function()
        best = min(best, (time.perf_counter() - start) / number)
    return best
