"""Deprecated: the compiled helpers live in :mod:`abc_env.agents.objective.arithmetic`.

Kept for one release so that ``from abc_env.agents.objective.exact_kernels import
pairwise_sum`` goes on working; it re-exports the helpers and nothing else.
"""

from __future__ import annotations

from abc_env.agents.objective.arithmetic import (
    modulus,
    pairwise_sum,
    product_imag,
    product_real,
    segment_distance,
    swept_violation,
)

__all__ = [
    "modulus",
    "pairwise_sum",
    "product_imag",
    "product_real",
    "segment_distance",
    "swept_violation",
]
