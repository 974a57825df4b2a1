"""CentralizedEnv: the multi-robot env as one Gymnasium agent that sets every heading."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from abc_env.env import MultiRobotEnv
from abc_env.scenario import Scenario

__all__ = ["CentralizedEnv"]


class CentralizedEnv(gymnasium.Env):
    """One agent controlling all n robots of a :class:`~abc_env.env.MultiRobotEnv`.

    Registered as ``abc_env/MultiRobot-v0``:
    ``gymnasium.make("abc_env/MultiRobot-v0", scenario="paper_o4", n_robots=6)``.

    **Action space.** ``Box(-pi, pi, (n,), float32)``: every robot's heading in
    radians, index-aligned with ``robot_0 .. robot_{n-1}``; entries of robots that
    already arrived are ignored. Values outside wrap.

    **Observation space.** ``Box((n * obs_dim,), float32)``: the per-robot observations
    of :class:`~abc_env.env.MultiRobotEnv` concatenated in agent order (arrived robots
    included, observed where they park).

    **Reward.** The sum of the live robots' rewards.

    **Episode end.** Terminated when every robot has arrived; truncated at the
    scenario's ``max_steps`` otherwise.

    **Info.** ``rewards`` ((n,) float64, 0 for robots that had already arrived),
    ``arrived`` ((n,) bool), ``contacts`` (kind -> (n,) int), ``path_lengths`` ((n,)).

    Args:
        scenario: a built-in name, a TOML/JSON path or a Scenario.
        n_robots: keep the first ``n_robots`` robots.
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        **env_kwargs: passed on to :class:`~abc_env.env.MultiRobotEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        scenario: str | Path | Scenario = "paper_o4",
        n_robots: int | None = None,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        self.parallel_env = MultiRobotEnv(
            scenario, n_robots, render_mode=render_mode, **env_kwargs
        )
        self.render_mode = render_mode
        n = self.parallel_env.scenario.n_robots
        self.n_robots = n
        single = self.parallel_env.observation_space("robot_0")
        self.observation_space = spaces.Box(
            np.tile(single.low, n), np.tile(single.high, n), dtype=np.float32
        )
        self.action_space = spaces.Box(-np.pi, np.pi, shape=(n,), dtype=np.float32)

    def _info(self, rewards: np.ndarray) -> dict[str, Any]:
        env = self.parallel_env
        return {
            "rewards": rewards,
            "arrived": env.world_view().arrived.copy(),
            "contacts": env.contacts,
            "path_lengths": env.path_lengths,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (see :meth:`MultiRobotEnv.reset`)."""
        super().reset(seed=seed)
        self.parallel_env.reset(seed=seed, options=options)
        return self.parallel_env.observations.ravel(), self._info(np.zeros(self.n_robots))

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Set every live robot's heading from ``action`` ((n,) radians) and step."""
        env = self.parallel_env
        values = np.asarray(action, dtype=np.float64)
        if values.shape != (self.n_robots,):
            raise ValueError(
                f"action: expected shape ({self.n_robots},), one heading per robot, "
                f"got shape {values.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"action[{bad[0]}]: heading must be finite, got {values[bad[0]]!r}")
        index = {agent: env.agent_index(agent) for agent in env.agents}
        headings = {agent: values[i : i + 1] for agent, i in index.items()}
        _, rewards, _, _, _ = env.step(headings)
        per_robot = np.zeros(self.n_robots)
        for agent, reward in rewards.items():
            per_robot[index[agent]] = reward
        arrived = env.world_view().arrived
        terminated = bool(arrived.all())
        truncated = not terminated and not env.agents
        return (
            env.observations.ravel(), float(per_robot.sum()), terminated, truncated,
            self._info(per_robot),
        )  # fmt: skip

    def render(self) -> np.ndarray | None:
        """See :meth:`MultiRobotEnv.render`."""
        return self.parallel_env.render()

    def close(self) -> None:
        """Close the render window, if any."""
        self.parallel_env.close()

    def __copy__(self) -> CentralizedEnv:
        """An independent copy (``copy.deepcopy``; see :meth:`MultiRobotEnv.__copy__`)."""
        return copy.deepcopy(self)
