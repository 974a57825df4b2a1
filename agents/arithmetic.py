"""Compiled float64 arithmetic shared by the project's numba kernels.

Each function works on scalars (or one row) in plain float64, without fast-math, in a
fixed order of operations, so a kernel that calls it gives the same bits on every run:

* :func:`pairwise_sum`: the sum of a run of values by pairwise summation (blocks of up
  to 128 summed by eight strided accumulators), the order ``np.add.reduce`` uses along a
  contiguous axis;
* :func:`modulus`: ``|re + i im|`` as ``larger * sqrt(fma(r, r, 1))``, ``r = smaller /
  larger`` (0 for a zero vector, ``inf`` when either part is infinite);
* :func:`product_real`, :func:`product_imag`: the parts of a complex product,
  ``fma(ar, br, -(ai * bi))`` and ``fma(ar, bi, ai * br)``;
* :func:`segment_distance`: the distance from a point to a segment, world units;
* :func:`swept_violation`: how far two discs moving linearly over a step come inside
  ``reach`` of each other (:func:`abc_env.world.geometry.swept_violation` of one pair).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic

__all__ = [
    "modulus",
    "pairwise_sum",
    "product_imag",
    "product_real",
    "segment_distance",
    "swept_violation",
]


def _fma_typing(typingctx, a, b, c):
    # LLVM's fused multiply-add of three float64: a * b + c with one rounding.
    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return types.float64(types.float64, types.float64, types.float64), codegen


_fma: Any = intrinsic(_fma_typing)


@numba.njit(cache=True, fastmath=False)
def _block_sum(values, start, n):
    # The pairwise sum of values[start : start + n] for n <= 128: a plain loop
    # below 8 elements, else eight strided accumulators, combined in pairs, then the
    # remainder.
    if n < 8:
        total = 0.0
        for k in range(start, start + n):
            total += values[k]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    k = start + 8
    end, last = start + n - n % 8, start + n
    while k < end:
        r0 += values[k]
        r1 += values[k + 1]
        r2 += values[k + 2]
        r3 += values[k + 3]
        r4 += values[k + 4]
        r5 += values[k + 5]
        r6 += values[k + 6]
        r7 += values[k + 7]
        k += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while k < last:
        total += values[k]
        k += 1
    return total


@numba.njit(cache=True, fastmath=False)
def pairwise_sum(values, start, n):
    """The sum of ``values[start : start + n]`` by pairwise summation.

    Blocks of up to 128 values (``_block_sum``); a longer run is the sum of its two
    halves split at a multiple of 8 (the order of ``np.add.reduce`` along a contiguous
    axis). The recursion runs on an explicit stack: numba's disk cache does not hold
    recursive functions.
    """
    if n <= 128:
        return _block_sum(values, start, n)
    first, size = np.empty(64, np.int64), np.empty(64, np.int64)
    stage, left = np.zeros(64, np.int64), np.empty(64)
    top, first[0], size[0], total = 0, start, n, 0.0
    while True:
        if size[top] <= 128:  # a leaf: its sum goes to the parent
            total = _block_sum(values, first[top], size[top])
        elif stage[top] < 2:  # descend into the left (stage 0) or right (1) half
            half = size[top] // 2
            half -= half % 8
            if stage[top] == 1:
                left[top] = total
            stage[top] += 1
            child_first = first[top] + (half if stage[top] == 2 else 0)
            child_size = half if stage[top] == 1 else size[top] - half
            top += 1
            first[top], size[top], stage[top] = child_first, child_size, 0
            continue
        else:  # both halves done
            total = left[top] + total
        if top == 0:
            return total
        top -= 1


@numba.njit(cache=True, fastmath=False)
def swept_violation(gx, gy, vx, vy, reach):
    """``max(reach - closest approach, 0)`` of a pair at gap g moving apart by v, world units.

    The closest approach over the step is at ``t = clip(-(g . v) / (|v|^2 + 1e-300), 0,
    1)`` (:func:`abc_env.world.geometry.swept_violation` of one pair).
    """
    vv = vx * vx
    vv += vy * vy
    vv += 1e-300
    t = gx * vx
    t += gy * vy
    t = -t / vv
    t = t if t <= 1.0 or math.isnan(t) else 1.0  # np.minimum(t, 1.0)
    t = t if t >= 0.0 or math.isnan(t) else 0.0  # np.maximum(t, 0.0)
    closest_x = t * vx + gx
    closest_y = t * vy + gy
    distance = math.sqrt(closest_x * closest_x + closest_y * closest_y)
    violation = reach - distance
    return violation if violation >= 0.0 or math.isnan(violation) else 0.0


@numba.njit(cache=True, fastmath=False)
def segment_distance(px, py, ax, ay, bx, by):
    """The distance from (px, py) to the segment (ax, ay)-(bx, by), world units."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    denominator = abx * abx + aby * aby
    t = (apx * abx + apy * aby) / (denominator if denominator > 0 else 1.0)
    t = min(max(t, 0.0), 1.0)
    dx, dy = px - (ax + t * abx), py - (ay + t * aby)
    return np.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, fastmath=False)
def modulus(re, im):
    """``|re + i im|``: ``larger * sqrt(fma(r, r, 1))`` with ``r = smaller / larger``."""
    re, im = abs(re), abs(im)
    larger, smaller = max(re, im), min(re, im)
    if larger == 0.0 or smaller == np.inf:
        return larger  # numpy's ratio 0: sqrt(1) * larger
    ratio = smaller / larger
    return math.sqrt(_fma(ratio, ratio, 1.0)) * larger


@numba.njit(cache=True, fastmath=False)
def product_real(ar, ai, br, bi):
    """``Re((ar + i ai) * (br + i bi))`` as ``fma(ar, br, -(ai * bi))``."""
    return _fma(ar, br, -(ai * bi))


@numba.njit(cache=True, fastmath=False)
def product_imag(ar, ai, br, bi):
    """``Im((ar + i ai) * (br + i bi))`` as ``fma(ar, bi, ai * br)``."""
    return _fma(ar, bi, ai * br)
