"""One world copy of the SlotVecEnv: an env whose robots fill a fixed set of slots.

:class:`WorldCopy` owns one :class:`abc_env.MultiRobotEnv`, draws its scenarios, turns the
slots' goal-relative offsets into headings and keeps each slot's episode bookkeeping;
see :mod:`abc_env.train.envs.vec_env` for the slot semantics (live and idle slots, episode
ends, seeding). :class:`EnvFactory` builds its env, :class:`ProximityShaping` is the
optional training-only reward term.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from abc_env.agents.rl.policy import EgocentricFeatures, offsets_to_headings
from abc_env.scenarios.scenario import Scenario

__all__ = ["EnvFactory", "ProximityShaping", "ScenarioSampler", "WorldCopy"]

ScenarioSampler = Callable[[np.random.Generator, float], Scenario]


@dataclass(frozen=True)
class EnvFactory:
    """Builds the PettingZoo parallel env for one episode's scenario (picklable).

    Attributes:
        env_kwargs: keyword arguments of ``abc_env.parallel_env`` besides ``scenario``
            (e.g. ``lidar_rays``, ``k_nearest``).
    """

    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def __call__(self, scenario: Scenario) -> Any:
        """Return ``abc_env.parallel_env(scenario=scenario, **env_kwargs)``."""
        import abc_env

        return abc_env.parallel_env(scenario=scenario, **self.env_kwargs)


@dataclass(frozen=True)
class ProximityShaping:
    """A training-only penalty for coming close to another robot (moving or parked).

    The env penalizes a contact only once it happens, and a robot usually cannot turn
    away within one step of it; this term warns earlier. After each step a robot whose
    nearest other robot is at centre distance ``d`` loses
    ``weight * clip((2a + margin - d) / margin, 0, 1)``: nothing beyond ``margin`` of
    clearance, ``weight`` at contact. It is added to the slot's reward (and to the
    episode return) only; the env and the evaluation never see it.

    Attributes:
        weight: penalty at contact; 0 turns the shaping off.
        margin: clearance at which the penalty starts, world units.
    """

    weight: float = 0.0
    margin: float = 12.0

    def __call__(self, view: Any, rows: np.ndarray) -> np.ndarray:
        """(len(rows),) penalties (>= 0) for the robots at ``rows`` of ``view``."""
        if self.weight == 0.0 or view.n_robots < 2:
            return np.zeros(len(rows))
        positions = np.asarray(view.positions, dtype=np.float64)
        gaps = np.linalg.norm(positions[rows, None, :] - positions[None, :, :], axis=-1)
        gaps[np.arange(len(rows)), rows] = np.inf
        closest = gaps.min(axis=1)
        reach = 2.0 * view.radius + self.margin
        return self.weight * np.clip((reach - closest) / self.margin, 0.0, 1.0)


class WorldCopy:
    """One world and its ``max_robots`` slots; lives in a worker process."""

    def __init__(
        self,
        sampler: ScenarioSampler,
        make_env: Callable[[Scenario], Any],
        features: EgocentricFeatures,
        max_robots: int,
        shaping: ProximityShaping,
    ) -> None:
        self.sampler = sampler
        self.make_env = make_env
        self.features = features
        self.shaping = shaping
        self.max_robots = max_robots
        self.render_mode = None
        self.progress = 0.0
        self.rng: np.random.Generator | None = None
        self.env: Any = None
        self.scenario: Scenario | None = None
        self.agents: list[str | None] = [None] * max_robots
        self.live = np.zeros(max_robots, dtype=bool)
        self.raw_obs = np.zeros((max_robots, features.raw_dim), dtype=np.float32)
        self.bearings = np.zeros(max_robots)  # of raw_obs, kept by _features()
        self.ep_return = np.zeros(max_robots)
        self.ep_length = np.zeros(max_robots, dtype=np.int64)
        self.ep_start = time.perf_counter()

    def reset(self, seed: int | None, options: dict | None) -> tuple[np.ndarray, list[dict]]:
        """Start a new episode (reseeding the copy's generator if ``seed`` is given).

        Returns:
            (max_robots, F) slot features and one info dict per slot.
        """
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        elif self.rng is None:
            self.rng = np.random.default_rng()
        return self._new_episode(options or None)

    def _new_episode(self, options: dict | None = None) -> tuple[np.ndarray, list[dict]]:
        assert self.rng is not None
        scenario = self.sampler(self.rng, self.progress)
        if scenario.n_robots > self.max_robots:
            raise ValueError(
                f"SlotVecEnv: scenario {scenario.name} has {scenario.n_robots} robots, "
                f"more than max_robots={self.max_robots}"
            )
        if self.env is not None:
            self.env.close()
        self.scenario = scenario
        self.env = self.make_env(scenario)
        obs, _ = self.env.reset(seed=int(self.rng.integers(2**31)), options=options)
        names = list(self.env.possible_agents)
        self.agents = names + [None] * (self.max_robots - len(names))
        self.live[:] = False
        self.raw_obs[:] = 0.0
        for j, name in enumerate(names):
            if name in obs:
                self.live[j] = True
                self.raw_obs[j] = obs[name]
        self.ep_return[:] = 0.0
        self.ep_length[:] = 0
        self.ep_start = time.perf_counter()
        infos = [{"slot_live": bool(live)} for live in self.live]
        return self._features(), infos

    def _features(self, slot: int | None = None) -> np.ndarray:
        """Goal-frame features of every slot's last observation (zeros for empty slots)."""
        raw = self.raw_obs if slot is None else self.raw_obs[slot : slot + 1]
        features, bearings = self.features(raw)
        if slot is None:  # step() turns the next actions with them: no second transform
            self.bearings = bearings
        empty = ~raw.any(axis=1)
        features[empty] = 0.0
        return features if slot is None else features[0]

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """Step the world with the slots' (max_robots, 1) offsets.

        Returns:
            Slot features, rewards, dones and infos, one row per slot (idle slots: done,
            reward 0, ``slot_acted`` False); a new episode starts when no robot moves.
        """
        m = self.max_robots
        slots = np.flatnonzero(self.live)
        names = [self.agents[j] for j in slots]
        headings = offsets_to_headings(actions[slots, 0], self.bearings[slots])
        obs, rewards, terminations, truncations, env_infos = self.env.step(
            {name: headings[i : i + 1] for i, name in enumerate(names)}
        )
        slot_rewards = np.zeros(m, dtype=np.float32)
        dones = np.ones(m, dtype=bool)
        infos: list[dict[str, Any]] = [{"slot_acted": False} for _ in range(m)]
        unwrapped = self.env.unwrapped
        penalties = self.shaping(
            unwrapped.world_view(), np.array([unwrapped.agent_index(n) for n in names])
        )
        for j, name, penalty in zip(slots.tolist(), names, penalties, strict=True):
            reward = float(rewards[name]) - float(penalty)
            slot_rewards[j] = reward
            self.ep_return[j] += reward
            self.ep_length[j] += 1
            if name in obs:
                self.raw_obs[j] = obs[name]
            info = infos[j]
            info["slot_acted"] = True
            terminated, truncated = bool(terminations[name]), bool(truncations[name])
            if not (terminated or truncated):
                dones[j] = False
                continue
            self.live[j] = False
            robot_info = env_infos.get(name, {})
            info["terminal_observation"] = self._features(j)
            info["TimeLimit.truncated"] = truncated and not terminated
            info["is_success"] = bool(robot_info.get("arrived", terminated))
            info["episode"] = {
                "r": float(self.ep_return[j]),
                "l": int(self.ep_length[j]),
                "t": round(time.perf_counter() - self.ep_start, 6),
            }
            info["contacts"] = self._robot_contacts(self.env.unwrapped.agent_index(name))
            info["n_robots"] = len(self.env.possible_agents)
        if not self.env.agents:
            new_obs, reset_infos = self._new_episode()
            for info, reset_info in zip(infos, reset_infos, strict=True):
                info["slot_live"] = reset_info["slot_live"]
            return new_obs, slot_rewards, dones, infos
        for j, info in enumerate(infos):
            info["slot_live"] = bool(self.live[j])
        return self._features(), slot_rewards, dones, infos

    def _robot_contacts(self, index: int) -> int:
        contacts = getattr(self.env.unwrapped, "contacts", None)
        if not contacts:
            return 0
        return int(sum(int(np.asarray(counts)[index]) for counts in contacts.values()))

    def close(self) -> None:
        """Close the copy's env."""
        if self.env is not None:
            self.env.close()
            self.env = None

    def get(self, name: str) -> Any:
        """An attribute of the copy (render_mode, progress, scenario, max_robots) or its env."""
        if name in ("render_mode", "progress", "scenario", "max_robots"):
            return getattr(self, name)
        return getattr(self.env, name)
