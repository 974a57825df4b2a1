"""The box an optimizer searches: bounds, wrap or clip, uniform draws.

:class:`SearchBox` is ``[lower, upper]^D``, periodic (headings) or clipped;
:func:`headings_box` is the headings' (-pi, pi]^D. The compiled optimizer steps read a box
through :attr:`SearchBox.shared_bounds` and :attr:`SearchBox.centred`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from abc_env.agents.validation import check_int

__all__ = ["SearchBox", "headings_box"]


@dataclass(frozen=True, eq=False)
class SearchBox:
    """The box ``[lower, upper]^D`` an optimizer searches, optionally periodic.

    Periodic boxes (headings) identify ``lower`` with ``upper``: points wrap into
    ``(lower, upper]`` (so headings land in (-pi, pi]) and the difference of two points
    is the shortest signed arc, so an optimizer's step never jumps the long way round
    the circle [recon: the paper's eq. 9 writes the plain difference]. Non-periodic
    boxes clip.

    Attributes:
        lower: (D,) float64 lower bounds.
        upper: (D,) float64 upper bounds, > lower.
        periodic: wrap instead of clip.
    """

    lower: np.ndarray
    upper: np.ndarray
    periodic: bool = False
    _same: tuple[float, float, float] | None = field(init=False, repr=False, default=None)
    _centred: bool = field(init=False, repr=False, default=False)

    def __post_init__(self) -> None:
        lower = np.array(self.lower, dtype=np.float64).reshape(-1)
        upper = np.array(self.upper, dtype=np.float64).reshape(-1)
        if lower.shape != upper.shape:
            raise ValueError(f"upper: expected {lower.shape[0]} bounds, got {upper.shape[0]}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError(f"lower/upper: bounds must be finite, got {lower}, {upper}")
        if np.any(upper <= lower):
            index = int(np.flatnonzero(upper <= lower)[0])
            raise ValueError(
                f"upper[{index}]: must be > lower[{index}] = {lower[index]}, got {upper[index]}"
            )
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "periodic", bool(self.periodic))
        object.__setattr__(self, "_centred", bool(np.all(lower == -upper)))
        if np.all(lower == lower[0]) and np.all(upper == upper[0]):
            # Every dimension has the same bounds: scalar arithmetic, no gathers.
            same = (float(lower[0]), float(upper[0]), float(upper[0] - lower[0]))
            object.__setattr__(self, "_same", same)

    @property
    def dim(self) -> int:
        """Number of decision variables D."""
        return len(self.lower)

    @property
    def uniform_bounds(self) -> bool:
        """Whether every dimension has the same bounds."""
        return self._same is not None

    @property
    def shared_bounds(self) -> tuple[float, float, float] | None:
        """``(lower, upper, width)`` shared by every dimension, or None if they differ."""
        return self._same

    @property
    def centred(self) -> bool:
        """Whether ``lower == -upper`` in every dimension (the headings' (-pi, pi])."""
        return self._centred

    @property
    def width(self) -> np.ndarray:
        """(D,) float64, ``upper - lower``."""
        return self.upper - self.lower

    def project(self, x: np.ndarray, columns: np.ndarray | slice = slice(None)) -> np.ndarray:
        """Wrap (periodic) or clip ``x`` into the box; ``columns`` picks the bounds used.

        Args:
            x: (..., k) values, where k matches the selected ``columns``.
            columns: which dimensions the last axis of ``x`` holds (default: all D).
        """
        lower: float | np.ndarray  # scalars when every dimension has the same bounds
        upper: float | np.ndarray
        width: float | np.ndarray
        if self._same is not None:
            lower, upper, width = self._same
        else:
            lower, upper = self.lower[columns], self.upper[columns]
            width = upper - lower
        if self.periodic:
            return upper - np.mod(upper - x, width)
        return np.minimum(np.maximum(x, lower), upper)

    def difference(
        self, a: np.ndarray, b: np.ndarray, columns: np.ndarray | slice = slice(None)
    ) -> np.ndarray:
        """``a - b``, as the shortest signed arc when periodic.

        Args:
            a: (..., k) points.
            b: (..., k) points.
            columns: which dimensions the last axis holds (default: all D).
        """
        delta = a - b
        if self.periodic:
            width = self._same[2] if self._same is not None else self.width[columns]
            delta -= width * np.rint(delta / width)
        return delta

    def uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, D) points drawn uniformly in the box from ``rng``.

        Shared bounds go to ``rng.uniform`` as scalars: the same numbers as the per-
        dimension arrays (``low + (high - low) * u`` per element, in order; tested), at a
        fifth of the cost.
        """
        if self._same is not None:
            return rng.uniform(self._same[0], self._same[1], size=(n, self.dim))
        return rng.uniform(self.lower, self.upper, size=(n, self.dim))


def headings_box(dim: int) -> SearchBox:
    """The periodic box (-pi, pi]^dim of ``dim`` absolute headings, radians.

    Boxes are immutable, so one box per ``dim`` is built and then reused.
    """
    return _headings_box(check_int("dim", dim, minimum=1))


@functools.lru_cache(maxsize=64)
def _headings_box(dim: int) -> SearchBox:
    return SearchBox(np.full(dim, -np.pi), np.full(dim, np.pi), periodic=True)
