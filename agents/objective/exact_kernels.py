"""Scalar twins of numpy operations for the compiled kernels (numba, optional).

The compiled kernels of :mod:`agents.prioritized`, :mod:`agents.objective_kernels`,
:mod:`agents.evaluate_kernels` and :mod:`agents.field_kernel` must give numpy's results
bit for bit. These functions do one numpy operation on one element (or one row) with
numpy's own float64 operations in numpy's order, without fast-math:

* :func:`pairwise_sum`: ``np.add.reduce`` along a contiguous axis (numpy's pairwise
  summation: eight accumulators per block of 128);
* :func:`swept_violation`: :func:`abc_env.world.geometry.swept_violation` of one pair;
* :func:`segment_distance`: :func:`abc_env.world.geometry.point_segment_distance` of one point
  (einsum's two-term dot is ``x0*y0 + x1*y1``, ``np.linalg.norm`` of a 2-vector
  ``sqrt(x*x + y*y)``);
* :func:`modulus` and :func:`product_real` / :func:`product_imag`: ``np.abs`` and ``*``
  of complex128 as numpy's SIMD loops compute them (``larger * sqrt(fma(r, r, 1))``
  with ``r = smaller / larger``; ``fma(ar, br, -(ai * bi))`` and ``fma(ar, bi, ai * br)``)
  when the CPU has fused multiply-add.

numpy picks its SIMD loops by the CPU at run time, so whether its complex ``abs`` and
``*``, and its float64 ``cos`` and ``sin`` (libm's here, which numba calls too), are
these is measured once per process by :func:`numpy_matches_the_twins`; where they are
not, the kernels that need them are not used.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from abc_env.envs.observation_kernels import import_numba

__all__ = [
    "modulus",
    "numpy_matches_the_twins",
    "pairwise_sum",
    "product_imag",
    "product_real",
    "segment_distance",
    "swept_violation",
]

_numba = import_numba()

if _numba is not None:
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    def _fma_typing(typingctx, a, b, c):  # pragma: no cover - compiled
        # LLVM's fused multiply-add of three float64: a * b + c with one rounding.
        def codegen(context, builder, signature, args):
            return builder.fma(*args)

        return _types.float64(_types.float64, _types.float64, _types.float64), codegen

    _fma: Any = _intrinsic(_fma_typing)

    @_numba.njit(cache=True, fastmath=False)
    def _block_sum(values, start, n):
        # numpy's pairwise_sum of values[start : start + n] for n <= 128: a plain loop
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

    @_numba.njit(cache=True, fastmath=False)
    def pairwise_sum(values, start, n):
        """The sum of ``values[start : start + n]`` as numpy's pairwise summation.

        What ``np.add.reduce`` does along a contiguous axis: blocks of up to 128
        (``_block_sum``); a longer run is the sum of its two halves split at a multiple
        of 8. The recursion runs on an explicit stack (numba's disk cache crashes on
        recursive functions, numba issue 6061).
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

    @_numba.njit(cache=True, fastmath=False)
    def swept_violation(gx, gy, vx, vy, reach):
        """geometry.swept_violation of one pair, its numpy operations in order."""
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

    @_numba.njit(cache=True, fastmath=False)
    def segment_distance(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
        """geometry.point_segment_distance of one point and one segment."""
        abx, aby = bx - ax, by - ay
        apx, apy = px - ax, py - ay
        denominator = abx * abx + aby * aby
        t = (apx * abx + apy * aby) / (denominator if denominator > 0 else 1.0)
        t = min(max(t, 0.0), 1.0)
        dx, dy = px - (ax + t * abx), py - (ay + t * aby)
        return np.sqrt(dx * dx + dy * dy)

    @_numba.njit(cache=True, fastmath=False)
    def modulus(re, im):  # pragma: no cover - compiled
        """np.abs of re + i im, numpy's SIMD loop for finite values (fused: see above)."""
        re, im = abs(re), abs(im)
        larger, smaller = max(re, im), min(re, im)
        if larger == 0.0 or smaller == np.inf:
            return larger  # numpy's ratio 0: sqrt(1) * larger
        ratio = smaller / larger
        return math.sqrt(_fma(ratio, ratio, 1.0)) * larger

    @_numba.njit(cache=True, fastmath=False)
    def product_real(ar, ai, br, bi):  # pragma: no cover - compiled
        """Re((ar + i ai) * (br + i bi)), numpy's SIMD complex multiply (fused)."""
        return _fma(ar, br, -(ai * bi))

    @_numba.njit(cache=True, fastmath=False)
    def product_imag(ar, ai, br, bi):  # pragma: no cover - compiled
        """Im((ar + i ai) * (br + i bi)), numpy's SIMD complex multiply (fused)."""
        return _fma(ar, bi, ai * br)

    @_numba.njit(cache=True, fastmath=False)
    def _twins(re, im, other_re, other_im, angles, out):  # pragma: no cover - compiled
        for k in range(len(re)):
            out[0, k] = modulus(re[k], im[k])
            out[1, k] = product_real(re[k], im[k], other_re[k], other_im[k])
            out[2, k] = product_imag(re[k], im[k], other_re[k], other_im[k])
            out[3, k] = np.cos(angles[k])
            out[4, k] = np.sin(angles[k])
        return out


_MATCHES: bool | None = None


def numpy_matches_the_twins() -> bool:
    """Whether numpy's complex ``abs`` and ``*``, ``cos`` and ``sin`` are the kernels'.

    Measured once per process on 4096 values spread over 20 decades (angles over
    +-1000 radians); False without numba.
    """
    global _MATCHES
    if _MATCHES is None:
        _MATCHES = False
        if _numba is not None:
            rng = np.random.default_rng(12345)
            z = rng.normal(size=(2, 4096)) * 10.0 ** rng.uniform(-10, 10, size=(2, 4096))
            a, b = z[0] + 1j * z[1], z[1] - 1j * z[0][::-1]
            angles = rng.uniform(-1000.0, 1000.0, 4096)
            got = _twins(a.real.copy(), a.imag.copy(), b.real.copy(), b.imag.copy(), angles,
                         np.empty((5, len(a))))  # fmt: skip
            product = a * b
            expected = (np.abs(a), product.real, product.imag, np.cos(angles), np.sin(angles))
            _MATCHES = all(np.array_equal(g, e) for g, e in zip(got, expected, strict=True))
    return _MATCHES
