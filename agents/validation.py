"""Parameter validation shared by the agents: every failure names the field and value.

Also :func:`configured`, the one way a frozen config is built from a config and overrides.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from numbers import Integral, Real
from typing import Any, TypeVar

__all__ = ["check_int", "check_real", "configured"]

_Config = TypeVar("_Config")


def check_int(name: str, value: object, *, minimum: int | None = None) -> int:
    """Return ``value`` as an int, or raise ValueError naming ``name`` and the value.

    Args:
        name: the parameter's name, for the message.
        value: the value to check; bools are rejected.
        minimum: the smallest value allowed (inclusive), or None.
    """
    # A plain int skips the abstract Integral check (slow, and paid in every planner step).
    if type(value) is not int and (isinstance(value, bool) or not isinstance(value, Integral)):
        raise ValueError(f"{name}: expected an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {value!r}")
    return int(value)


def check_real(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as a float, or raise ValueError naming ``name`` and the value.

    Args:
        name: the parameter's name, for the message.
        value: the value to check; bools and NaN are rejected.
        low: lower bound or None.
        high: upper bound or None.
        low_open: exclude ``low`` itself.
        high_open: exclude ``high`` itself.
        allow_inf: accept +inf / -inf (still subject to the bounds).
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    number = float(value)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise ValueError(f"{name}: non-finite value {value!r}")
    if low is not None and (number < low or (low_open and number == low)):
        relation = ">" if low_open else ">="
        raise ValueError(f"{name}: must be {relation} {low}, got {value!r}")
    if high is not None and (number > high or (high_open and number == high)):
        relation = "<" if high_open else "<="
        raise ValueError(f"{name}: must be {relation} {high}, got {value!r}")
    return number


def configured(
    kind: type[_Config], config: _Config | None, overrides: Mapping[str, Any]
) -> _Config:
    """``config`` (default ``kind()``) with ``overrides`` replacing some of its fields.

    Args:
        kind: a frozen dataclass type (e.g. :class:`abc_env.agents.optimizers.abc.ABCConfig`).
        config: an instance of ``kind``, or None for its defaults.
        overrides: field name -> value; the dataclass validates the result.

    Without overrides this returns ``config`` itself, or one shared ``kind()`` (the
    configs are frozen), so a per-step caller pays no validation.

    Raises:
        ValueError: for a ``config`` of another type or a name that is not a field.
    """
    if config is None:
        config = _default(kind)  # type: ignore[arg-type]
    elif not isinstance(config, kind):
        raise ValueError(f"config: expected a {kind.__name__}, got {type(config).__name__}")
    if not overrides:
        return config
    names = {f.name for f in dataclasses.fields(kind)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(
            f"{unknown[0]}: not an option of {kind.__name__} (options: {', '.join(sorted(names))})"
        )
    return dataclasses.replace(config, **overrides)  # type: ignore[type-var]


@functools.cache
def _default(kind: type[_Config]) -> _Config:
    """The one default instance of a frozen config type."""
    return kind()
