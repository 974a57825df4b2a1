"""Playing one episode of a policy on a scenario and keeping what it leaves behind."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from abc_env.envs.parallel import parallel_env
from abc_env.policy import Policy
from abc_env.scenarios.scenario import Scenario

__all__ = ["Episode", "play_episode"]


@dataclass(frozen=True)
class Episode:
    """What one played episode leaves behind.

    Attributes:
        trajectory: (T + 1, n, 2) float64, every robot's position after each step.
        arrived: (T + 1, n) bool arrival flags after each step.
        plan_seconds: (T,) float64 wall time of each ``policy.act`` call, seconds.
        evaluations: (T,) int64 objective evaluations per step, or None if the policy
            does not report ``last_evaluations``.
        contacts: kind ("robot", "obstacle", "wall") -> (n,) int64 contact counts.
        step_stats: name -> the mean over steps of what the policy's optional
            ``step_stats()`` reported (None for a name it only ever reported as None);
            empty if the policy has no ``step_stats``.
        wall_seconds: wall time of the whole episode, seconds.
        cpu_seconds: CPU time this process spent on the episode, seconds (unlike wall
            time, barely affected by other processes competing for the cores).
    """

    trajectory: np.ndarray
    arrived: np.ndarray
    plan_seconds: np.ndarray
    evaluations: np.ndarray | None
    contacts: dict[str, np.ndarray]
    wall_seconds: float
    cpu_seconds: float = float("nan")
    step_stats: dict[str, float | None] = field(default_factory=dict)


def _env_kwargs(policy: Policy, env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """``env_kwargs`` with the policy's ``action_mode`` (if it is not the default)."""
    kwargs = dict(env_kwargs or {})
    mode = getattr(policy, "action_mode", "heading")
    if kwargs.get("action_mode", mode) != mode:
        raise ValueError(
            f"env_kwargs['action_mode']: {kwargs['action_mode']!r}, but the policy "
            f"{type(policy).__name__} acts in {mode!r} mode"
        )
    if mode != "heading":
        kwargs["action_mode"] = mode
    return kwargs


def _collect(stats: dict[str, list[float]], reported: Mapping[str, float | None]) -> None:
    """Append a step's reported numbers to ``stats`` (a None opens the name, adds nothing)."""
    for name, value in reported.items():
        stats.setdefault(str(name), [])
        if value is not None:
            stats[str(name)].append(float(value))


def play_episode(
    policy: Policy,
    scenario: Scenario,
    seed: int,
    *,
    env_fn: Callable[..., Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
) -> Episode:
    """Play one episode of ``policy`` on ``scenario`` and record it.

    Args:
        policy: the controller; ``reset(scenario, seed)`` is called first. After every
            ``act`` its optional ``last_evaluations`` (int, the objective evaluations of
            the step) is read and its optional ``step_stats()`` (name -> float or None)
            called, each name averaged over the steps that reported a number. Its
            optional ``action_mode`` (``"velocity"`` for ``[heading, speed fraction]``
            actions) is passed to ``env_fn`` when it is not ``"heading"``.
        scenario: the scenario to play.
        seed: seeds both ``env.reset`` and ``policy.reset``.
        env_fn: ``env_fn(scenario, **env_kwargs)`` -> a PettingZoo ParallelEnv whose
            ``unwrapped`` has ``world_view()`` and ``contacts``; default
            :func:`abc_env.parallel_env`.
        env_kwargs: extra keyword arguments for ``env_fn``.

    Returns:
        The recorded :class:`Episode`.

    Raises:
        ValueError: if ``env_kwargs["action_mode"]`` differs from the policy's; or the
            policy's or the env's ValueError of a step (e.g. a NaN heading), prefixed
            with the step.
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    env = (env_fn or parallel_env)(scenario, **_env_kwargs(policy, env_kwargs))
    try:
        observations, _ = env.reset(seed=seed)
        policy.reset(scenario, seed)
        view = env.unwrapped.world_view()
        positions, arrived = [np.array(view.positions)], [np.array(view.arrived)]
        plan: list[float] = []  # seconds per act call
        evaluations: list[int] = []
        stats: dict[str, list[float]] = {}
        step_stats = getattr(policy, "step_stats", None)
        reports_evaluations = True
        while env.agents and len(plan) < scenario.max_steps:
            # The env also returns final observations of agents that just left.
            live = {agent: observations[agent] for agent in env.agents}
            tick = time.perf_counter()
            try:
                actions = policy.act(live, view)
            except ValueError as error:
                raise ValueError(f"step {len(plan)}: the policy raised: {error}") from error
            plan.append(time.perf_counter() - tick)
            used = getattr(policy, "last_evaluations", None)
            reports_evaluations &= used is not None
            evaluations.append(int(used) if used is not None else 0)
            if step_stats is not None:
                _collect(stats, step_stats())
            try:
                observations, _, _, _, _ = env.step(actions)
            except ValueError as error:
                message = f"step {len(plan) - 1}: the env refused the actions: {error}"
                raise ValueError(message) from error
            view = env.unwrapped.world_view()
            positions.append(np.array(view.positions))
            arrived.append(np.array(view.arrived))
        contacts = {k: np.array(v, dtype=np.int64) for k, v in env.unwrapped.contacts.items()}
    finally:
        env.close()
    return Episode(
        trajectory=np.array(positions, dtype=np.float64),
        arrived=np.array(arrived, dtype=bool),
        plan_seconds=np.array(plan, dtype=np.float64),
        evaluations=np.array(evaluations, dtype=np.int64) if reports_evaluations else None,
        contacts=contacts,
        wall_seconds=time.perf_counter() - start,
        cpu_seconds=time.process_time() - cpu_start,
        step_stats={name: float(np.mean(v)) if v else None for name, v in stats.items()},
    )
