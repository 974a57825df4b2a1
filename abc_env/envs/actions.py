"""Action modes of the env: their spaces and the validation of a step's actions.

``"heading"`` (the paper's, NaBIC 2011 eq. 1-4): one absolute heading per robot, the robot
moves ``min(v dt, distance to goal)`` along it. ``"velocity"`` (beyond the paper, for
agents that choose speeds too, e.g. ORCA): a heading and a speed fraction ``f`` in
[0, 1]; the robot moves ``min(f v dt, distance to goal)`` along the heading.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = ["ACTION_MODES", "agent_action_space", "check_action_mode", "parse_actions"]

ACTION_MODES: tuple[str, ...] = ("heading", "velocity")
"""The action modes, the paper's first."""

_SHAPES = {"heading": (1,), "velocity": (2,)}
_WHAT = {"heading": "a heading", "velocity": "[heading, speed fraction]"}


def check_action_mode(mode: object) -> str:
    """Return ``mode`` if it is one of :data:`ACTION_MODES`, else raise ``ValueError``."""
    if not isinstance(mode, str) or mode not in ACTION_MODES:
        raise ValueError(f"action_mode: expected one of {list(ACTION_MODES)}, got {mode!r}")
    return mode


def agent_action_space(mode: str) -> spaces.Box:
    """One agent's action space in ``mode``.

    ``"heading"``: ``Box(-pi, pi, (1,), float32)``, radians. ``"velocity"``:
    ``Box([-pi, 0], [pi, 1], (2,), float32)``: heading (radians) and speed fraction.
    """
    if check_action_mode(mode) == "heading":
        return spaces.Box(-np.pi, np.pi, shape=(1,), dtype=np.float32)
    low = np.array([-np.pi, 0.0], dtype=np.float32)
    high = np.array([np.pi, 1.0], dtype=np.float32)
    return spaces.Box(low, high, shape=(2,), dtype=np.float32)


def _one_action(agent: str, action: Any, mode: str) -> np.ndarray:
    """The values of one agent's action as float64 of shape ``_SHAPES[mode]``."""
    shape = _SHAPES[mode]
    try:
        value = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"actions[{agent!r}]: expected {_WHAT[mode]} of shape {shape}, got {action!r}"
        ) from None
    if mode == "heading" and value.shape == ():
        return value.reshape(1)
    if value.shape != shape:
        raise ValueError(f"actions[{agent!r}]: expected shape {shape}, got shape {value.shape}")
    return value


def parse_actions(
    actions: Mapping[str, Any],
    mode: str,
    index: Mapping[str, int],
    possible_agents: Sequence[str],
    live_agents: Sequence[str],
    arrived: np.ndarray,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Validate one step's ``actions`` and return every robot's heading (and fraction).

    Args:
        actions: ``{agent: action}`` for exactly the live agents.
        mode: the env's action mode (:data:`ACTION_MODES`).
        index: agent name -> robot index.
        possible_agents: every agent name, in index order.
        live_agents: the agents that must act this step.
        arrived: (n,) bool robots parked on their goals (they must not act).

    Returns:
        ``(headings, fractions)``: (n,) float64 headings wrapped to [-pi, pi), and (n,)
        float64 speed fractions in [0, 1] in ``"velocity"`` mode, None in ``"heading"``
        mode. Entries of robots that did not act are 0.

    Raises:
        ValueError: naming the agent, for an unknown or arrived agent, a missing live
            agent, an action of the wrong shape or type, a heading that is NaN or inf,
            or a speed fraction outside [0, 1] (NaN included).
    """
    if not isinstance(actions, Mapping):
        raise ValueError(
            f"actions: expected a dict {{agent: {_WHAT[mode]}}}, got {type(actions).__name__}"
        )
    width = _SHAPES[mode][0]
    values = np.zeros((len(possible_agents), width))
    for agent, action in actions.items():
        robot = index.get(agent)
        if robot is None:
            raise ValueError(
                f"actions: unknown agent {agent!r}; agents are "
                f"{possible_agents[0]} .. {possible_agents[-1]}"
            )
        if arrived[robot]:
            raise ValueError(f"actions[{agent!r}]: this agent already arrived at its goal")
        if type(action) is np.ndarray and action.shape == (width,):  # the usual case, fast
            values[robot] = action
            continue
        values[robot] = _one_action(agent, action, mode)
    if len(actions) != len(live_agents):
        missing = [agent for agent in live_agents if agent not in actions]
        raise ValueError(f"actions: no action for live agent(s) {missing}")
    headings = values[:, 0]
    if not np.isfinite(headings).all():
        robot = int(np.flatnonzero(~np.isfinite(headings))[0])
        raise ValueError(
            f"actions[{possible_agents[robot]!r}]: heading must be finite, "
            f"got {float(headings[robot])!r}"
        )
    headings = np.mod(headings + np.pi, 2.0 * np.pi) - np.pi
    if mode == "heading":
        return headings, None
    fractions = values[:, 1]
    bad = ~((fractions >= 0.0) & (fractions <= 1.0))  # NaN is bad too
    if bad.any():
        robot = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"actions[{possible_agents[robot]!r}]: speed fraction must be in [0, 1], "
            f"got {float(fractions[robot])!r}"
        )
    return headings, fractions
