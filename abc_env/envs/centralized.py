"""CentralizedEnv: the multi-robot env as one Gymnasium agent that sets every heading."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from abc_env.envs.parallel import MultiRobotEnv
from abc_env.scenarios.scenario import Scenario

__all__ = ["CentralizedEnv"]


class CentralizedEnv(gymnasium.Env):
    """One agent controlling all n robots of a :class:`~abc_env.envs.parallel.MultiRobotEnv`.

    Registered as ``abc_env/MultiRobot-v0``:
    ``gymnasium.make("abc_env/MultiRobot-v0", scenario="paper_o4", n_robots=6)``.

    **Action space.** ``Box(-pi, pi, (n,), float32)``: every robot's heading in
    radians, index-aligned with ``robot_0 .. robot_{n-1}``; entries of robots that
    already arrived are ignored. Values outside wrap. With ``action_mode="velocity"``
    (see :class:`~abc_env.envs.parallel.MultiRobotEnv`): ``Box((2n,), float32)``, flat and
    interleaved ``[theta_0, f_0, theta_1, f_1, ...]`` (low ``[-pi, 0] * n``, high
    ``[pi, 1] * n``): every robot's heading and speed fraction in [0, 1]; flat so that
    libraries expecting a 1-D Box take it; an (n, 2) array is accepted too. Every entry
    is checked, arrived robots' too: a NaN heading or a fraction outside [0, 1] raises
    ``ValueError`` naming its index.

    **Observation space.** ``Box((n * obs_dim,), float32)``: the per-robot observations
    of :class:`~abc_env.envs.parallel.MultiRobotEnv` concatenated in agent order (arrived robots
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
        **env_kwargs: passed on to :class:`~abc_env.envs.parallel.MultiRobotEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        scenario: str | Path | Scenario = "paper_o4",
        n_robots: int | None = None,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        self.parallel_env = MultiRobotEnv(scenario, n_robots, render_mode=render_mode, **env_kwargs)
        self.render_mode = render_mode
        n = self.parallel_env.scenario.n_robots
        self.n_robots = n
        single = self.parallel_env.observation_space("robot_0")
        self.observation_space = spaces.Box(
            np.tile(single.low, n), np.tile(single.high, n), dtype=np.float32
        )
        self.action_mode = self.parallel_env.action_mode
        single_action = self.parallel_env.action_space("robot_0")
        self.action_space = spaces.Box(
            np.tile(single_action.low, n), np.tile(single_action.high, n), dtype=np.float32
        )
        self._action_width = single_action.shape[0]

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
        """Set every live robot's action from ``action`` and step.

        Args:
            action: (n,) headings, radians; in ``"velocity"`` mode (2n,) interleaved
                headings and speed fractions, or the same as (n, 2).
        """
        env = self.parallel_env
        values = self._checked(action)
        index = {agent: env.agent_index(agent) for agent in env.agents}
        headings = {agent: values[i] for agent, i in index.items()}
        _, rewards, _, _, _ = env.step(headings)
        per_robot = np.zeros(self.n_robots)
        for agent, reward in rewards.items():
            per_robot[index[agent]] = reward
        arrived = env.world_view().arrived
        terminated = bool(arrived.all())
        truncated = not terminated and not env.agents
        return (
            env.observations.ravel(),
            float(per_robot.sum()),
            terminated,
            truncated,
            self._info(per_robot),
        )

    def _checked(self, action: np.ndarray) -> np.ndarray:
        """(n, width) float64 per-robot actions; ValueError naming a bad entry."""
        n, width = self.n_robots, self._action_width
        values = np.asarray(action, dtype=np.float64)
        if width == 2 and values.shape == (n, 2):
            values = values.reshape(2 * n)
        if values.shape != (n * width,):
            what = "one heading per robot" if width == 1 else "a heading and a fraction per robot"
            raise ValueError(
                f"action: expected shape ({n * width},), {what}, got shape {values.shape}"
            )
        headings = values[::width]
        bad = np.flatnonzero(~np.isfinite(headings))
        if bad.size:
            entry = int(bad[0]) * width
            raise ValueError(f"action[{entry}]: heading must be finite, got {values[entry]!r}")
        if width == 2:
            fractions = values[1::2]
            bad = np.flatnonzero(~((fractions >= 0.0) & (fractions <= 1.0)))
            if bad.size:
                entry = 2 * int(bad[0]) + 1
                raise ValueError(
                    f"action[{entry}]: speed fraction must be in [0, 1], got {values[entry]!r}"
                )
        return values.reshape(n, width)

    def render(self) -> np.ndarray | None:
        """See :meth:`MultiRobotEnv.render`."""
        return self.parallel_env.render()

    def close(self) -> None:
        """Close the render window, if any."""
        self.parallel_env.close()

    def __copy__(self) -> CentralizedEnv:
        """An independent copy (``copy.deepcopy``; see :meth:`MultiRobotEnv.__copy__`)."""
        return copy.deepcopy(self)
