"""The record of one run: its identity, its metrics and its trajectory, in plain JSON types."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from abc_env import metrics
from abc_env.evaluation.episode import Episode
from abc_env.scenarios.scenario import Scenario

__all__ = [
    "SCALAR_FIELDS",
    "TIMING_FIELDS",
    "episode_record",
    "run_key",
    "scenario_digest",
]

TIMING_FIELDS: tuple[str, ...] = ("plan_ms_mean", "plan_ms_max", "wall_seconds", "cpu_seconds")
"""Record fields measured with a clock: the only ones that differ between repeats."""

SCALAR_FIELDS: tuple[str, ...] = (
    "policy", "scenario", "run", "seed", "n_robots", "n_obstacles", "speed", "max_steps",
    "success", "n_arrived", "steps", "episode_steps", "total_path", "ideal_total",
    "path_deviation", "contacts_robot", "contacts_obstacle", "contacts_wall",
    "min_clearance", "min_clearance_obstacle", "min_clearance_robot", "min_clearance_wall",
    "plan_ms_mean", "plan_ms_max", "evaluations_per_step", "wall_seconds", "cpu_seconds",
)  # fmt: skip
"""Columns of the tidy per-run table, in order."""


def scenario_digest(scenario: Scenario) -> str:
    """A short stable hash of a scenario's contents (names a scenario across processes)."""
    text = json.dumps(scenario.to_dict(), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def run_key(record: Mapping[str, Any]) -> tuple:
    """Identity of a run: policy, scenario label and digest, run, seed and tag."""
    return (
        record["policy"],
        record["scenario"],
        record["scenario_digest"],
        record["run"],
        record["seed"],
        record.get("tag", ""),
    )


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _planning_fields(episode: Episode) -> dict[str, Any]:
    """Planning time (ms), evaluations per step and the policy's per-step numbers."""
    plan_ms = episode.plan_seconds * 1e3
    return {
        "plan_ms_mean": float(plan_ms.mean()) if len(plan_ms) else 0.0,
        "plan_ms_max": float(plan_ms.max()) if len(plan_ms) else 0.0,
        "evaluations_per_step": (
            float(episode.evaluations.mean())
            if episode.evaluations is not None and len(episode.evaluations)
            else None
        ),
        "step_stats": {
            name: None if value is None else _finite_or_none(value)
            for name, value in sorted(episode.step_stats.items())
        },
    }


def episode_record(
    episode: Episode,
    scenario: Scenario,
    *,
    policy: str,
    scenario_label: str,
    run: int,
    seed: int,
    tag: str = "",
    ideal: np.ndarray | None = None,
) -> dict[str, Any]:
    """Turn an episode into a JSON-ready record of its metrics and trajectory.

    Args:
        episode: the played episode.
        scenario: the scenario it was played on.
        policy: the policy's name.
        scenario_label: the scenario's name in the results.
        run: the run index.
        seed: the seed it was played with.
        tag: a free label of the configuration (e.g. budget), part of the run's key.
        ideal: (n,) ideal path lengths, default :func:`abc_env.metrics.ideal_path_lengths`.

    Returns:
        A dict of plain JSON types: the :data:`SCALAR_FIELDS` plus ``path_lengths``,
        ``ideal_lengths``, ``arrival_steps`` (n,) lists, ``utd`` (T + 1,) list and
        ``trajectory`` (T + 1, n, 2) nested lists, and ``step_stats``, name -> mean over
        steps of the policy's optional per-step numbers (e.g. the ABC planner's
        ``scouts_per_step``; {} for a policy without them, None for a name with no
        finite number). ``steps`` is None when not every robot arrived; non-finite
        clearances, and ``ideal_total``, ``path_deviation`` and ``ideal_lengths``
        entries of an unreachable goal, are None: a record holds no inf or NaN.
    """
    ideal = metrics.ideal_path_lengths(scenario) if ideal is None else np.asarray(ideal)
    lengths = metrics.path_lengths(episode.trajectory)
    steps = metrics.steps_to_goal(episode.arrived)
    clearance = metrics.min_clearances(episode.trajectory, scenario)
    curve = metrics.utd(episode.trajectory, scenario.goals, episode.arrived)
    return {
        "policy": policy,
        "scenario": scenario_label,
        "scenario_digest": scenario_digest(scenario),
        "run": int(run),
        "seed": int(seed),
        "tag": tag,
        "n_robots": scenario.n_robots,
        "n_obstacles": len(scenario.obstacles),
        "speed": float(np.mean(scenario.speeds)),
        "max_steps": scenario.max_steps,
        "success": steps is not None,
        "n_arrived": int(episode.arrived[-1].sum()),
        "steps": steps,
        "episode_steps": len(episode.plan_seconds),
        "total_path": float(lengths.sum()),
        "ideal_total": _finite_or_none(float(ideal.sum())),
        "path_deviation": _finite_or_none(float(np.abs(lengths - ideal).sum())),
        "contacts_robot": int(episode.contacts.get("robot", np.zeros(1)).sum()),
        "contacts_obstacle": int(episode.contacts.get("obstacle", np.zeros(1)).sum()),
        "contacts_wall": int(episode.contacts.get("wall", np.zeros(1)).sum()),
        "min_clearance": _finite_or_none(clearance["any"]),
        "min_clearance_obstacle": _finite_or_none(clearance["obstacle"]),
        "min_clearance_robot": _finite_or_none(clearance["robot"]),
        "min_clearance_wall": _finite_or_none(clearance["wall"]),
        **_planning_fields(episode),
        "wall_seconds": float(episode.wall_seconds),
        "cpu_seconds": float(episode.cpu_seconds),
        "path_lengths": lengths.tolist(),
        "ideal_lengths": [_finite_or_none(x) for x in ideal],
        "arrival_steps": metrics.arrival_steps(episode.arrived).tolist(),
        "utd": curve.tolist(),
        "trajectory": episode.trajectory.tolist(),
    }
