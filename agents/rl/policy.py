"""RLPolicy: one policy (PPO or SAC) shared by every robot, trained by ``train-rl``.

Each live robot is one row of a batch: its own observation from the env is rotated into
its goal frame (:class:`EgocentricFeatures`), normalized with the statistics saved at
training time, and passed through the one shared policy network. The network does not
output the absolute heading; it outputs an offset from the robot's bearing to its goal,
``a`` in [-1, 1], and the heading is

    theta = wrap(bearing_to_goal + pi * a)

so ``a = 0`` drives straight at the goal. Absolute headings are hard for an MLP: the map
from a goal direction to an angle in (-pi, pi] has to jump somewhere, and robots whose
goal lies near that jump are steered wrongly. The goal-relative offset is continuous
wherever an avoidance manoeuvre is (left or right of an obstacle), and its zero is the
greedy move, which also lands the last step exactly on the goal. ``abc_env.train.envs.vec_env``
applies the same two transforms during training.

A model is a stable-baselines3 ``.zip`` (or, when the sidecar's ``model_kind`` is
``"torchrl"``, a MAPPO / IPPO ``model.pt`` of ``train-rl --algo mappo|ippo``, whose shared
actor is played the same way) plus a JSON sidecar of the same stem holding the
observation normalization (VecNormalize's running mean and variance), the feature layout
and the env keyword arguments the model was trained with. stable-baselines3 and torch
are imported only to load a model; acting runs the copied weights in numpy
(:class:`NumpyActor`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from abc_env.agents.rl.actor import NumpyActor, load_torch_policy, load_torchrl_actor
from abc_env.scenarios.scenario import Scenario
from abc_env.world import geometry
from abc_env.world.view import WorldView

__all__ = [
    "DEFAULT_MODEL",
    "EgocentricFeatures",
    "NumpyActor",
    "ObservationNormalizer",
    "RLPolicy",
    "offsets_to_headings",
    "sidecar_path",
]

DEFAULT_MODEL = Path(__file__).parents[1] / "models" / "ppo_shared.zip"
"""The model shipped inside the package, loaded by ``RLPolicy()``."""

SIDECAR_FORMAT = 1
"""Version of the JSON sidecar layout written by ``train-rl``."""


def sidecar_path(model_path: str | Path) -> Path:
    """The JSON sidecar of a model: the same path with ``.json`` for ``.zip`` (or ``.pt``)."""
    return Path(model_path).with_suffix(".json")


@dataclass(frozen=True)
class EgocentricFeatures:
    """Rotate a robot's world-frame observation into its goal frame.

    The env observes in the world frame (its lidar rays point at fixed world angles).
    The policy acts relative to the goal bearing, so it is given its observation in the
    same frame: +x points at the goal. Then the task looks the same whichever way the
    goal lies, and one network covers every direction without learning rotations.

    Input: the env's layout (``abc_env.envs.observations.ObservationModel``), length
    ``5 + R + 4K``. Output, length ``3 + R + 4K``:

    ==================  ======================================================
    index               content
    ==================  ======================================================
    0                   distance to the goal / lidar_range (input index 2)
    1, 2                own velocity / max speed, goal frame (along, left of goal)
    3 .. 2+R            lidar in the goal frame: ray m at angle 2 pi m / R from
                        the goal bearing, linearly interpolated between the two
                        nearest world-frame rays
    3+R .. 2+R+4K       K nearest robots, (dx, dy, dvx, dvy) rotated likewise
    3+R+4K .. 2+R+6K    with ``neighbour_goals``: their goal directions, rotated
    ==================  ======================================================

    The goal direction itself is (1, 0) in this frame and is dropped.

    Attributes:
        lidar_rays: R, the env's ``lidar_rays``.
        k_nearest: K, the env's ``k_nearest``.
        neighbour_goals: the env observes ``observation="neighbour_goals"`` (2K more).
    """

    lidar_rays: int = 16
    k_nearest: int = 4
    neighbour_goals: bool = False

    @property
    def raw_dim(self) -> int:
        """Length of the env's observation."""
        return 5 + self.lidar_rays + (6 if self.neighbour_goals else 4) * self.k_nearest

    @property
    def dim(self) -> int:
        """Length of the feature vector."""
        return 3 + self.lidar_rays + (6 if self.neighbour_goals else 4) * self.k_nearest

    def __call__(self, observations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Features and goal bearings of a batch of raw observations.

        Args:
            observations: (B, raw_dim) float, env observations.

        Returns:
            ``(features, bearings)``: (B, dim) float32 and (B,) float64 radians, the
            world angle from each robot to its goal (0 for a robot on its goal).
        """
        obs = np.asarray(observations, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] != self.raw_dim:
            raise ValueError(
                f"observations: expected shape (B, {self.raw_dim}) for lidar_rays="
                f"{self.lidar_rays}, k_nearest={self.k_nearest}; got {obs.shape}"
            )
        r, k = self.lidar_rays, self.k_nearest
        bearings = np.arctan2(obs[:, 1], obs[:, 0])
        cos, sin = np.cos(bearings)[:, None], np.sin(bearings)[:, None]

        def rotate(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return cos * x + sin * y, -sin * x + cos * y

        out = np.empty((len(obs), self.dim), dtype=np.float64)
        out[:, 0] = obs[:, 2]
        vx, vy = rotate(obs[:, 3:4], obs[:, 4:5])
        out[:, 1], out[:, 2] = vx[:, 0], vy[:, 0]
        lidar = obs[:, 5 : 5 + r]
        position = np.mod(bearings[:, None] * (r / (2.0 * np.pi)) + np.arange(r), r)
        low = np.floor(position).astype(np.int64) % r
        high = (low + 1) % r
        weight = position - np.floor(position)
        rows = np.arange(len(obs))[:, None]
        out[:, 3 : 3 + r] = (1.0 - weight) * lidar[rows, low] + weight * lidar[rows, high]
        if k:
            block = obs[:, 5 + r : 5 + r + 4 * k].reshape(len(obs), k, 4)
            dx, dy = rotate(block[:, :, 0], block[:, :, 1])
            dvx, dvy = rotate(block[:, :, 2], block[:, :, 3])
            out[:, 3 + r : 3 + r + 4 * k] = np.stack([dx, dy, dvx, dvy], axis=2).reshape(-1, 4 * k)
        if k and self.neighbour_goals:
            gx, gy = rotate(obs[:, 5 + r + 4 * k :: 2], obs[:, 6 + r + 4 * k :: 2])
            out[:, 3 + r + 4 * k :] = np.stack([gx, gy], axis=2).reshape(len(obs), 2 * k)
        return out.astype(np.float32), bearings


def offsets_to_headings(offsets: np.ndarray, bearings: np.ndarray) -> np.ndarray:
    """Turn policy outputs into the env's absolute headings.

    Args:
        offsets: (D,) or (D, 1) float, policy outputs; clipped to [-1, 1], where ±1 is a
            half turn away from the goal.
        bearings: (D,) float, radians, each robot's world angle to its goal.

    Returns:
        (D,) float32 headings, radians, wrapped into [-pi, pi).
    """
    offsets = np.clip(np.asarray(offsets, dtype=np.float64).reshape(-1), -1.0, 1.0)
    headings = geometry.wrap_angle(np.asarray(bearings, dtype=np.float64) + math.pi * offsets)
    return headings.astype(np.float32)


@dataclass(frozen=True)
class ObservationNormalizer:
    """VecNormalize's observation transform, frozen at the end of training.

    Attributes:
        mean: (obs_dim,) float64, running mean of the raw observations.
        var: (obs_dim,) float64, running variance of the raw observations.
        clip: normalized observations are clipped to [-clip, clip].
        epsilon: added to the variance before the square root.
    """

    mean: np.ndarray
    var: np.ndarray
    clip: float = 10.0
    epsilon: float = 1e-8

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """Normalize a (B, obs_dim) batch; returns float32 of the same shape."""
        normalized = (observations - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(normalized, -self.clip, self.clip).astype(np.float32)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the JSON sidecar."""
        return {
            "mean": self.mean.tolist(),
            "var": self.var.tolist(),
            "clip": self.clip,
            "epsilon": self.epsilon,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ObservationNormalizer:
        """Inverse of :meth:`to_dict`."""
        mean = np.asarray(data["mean"], dtype=np.float64)
        var = np.asarray(data["var"], dtype=np.float64)
        if mean.shape != var.shape or mean.ndim != 1:
            raise ValueError(f"normalization: mean {mean.shape} and var {var.shape} differ")
        return cls(mean, var, float(data["clip"]), float(data["epsilon"]))


class RLPolicy:
    """A trained policy (PPO, SAC, MAPPO or IPPO) that every robot runs on its own observation.

    Implements :class:`abc_env.policy.Policy`. The policy is decentralized at run time
    (each robot sees only its own observation) and shared (one network for all robots).
    Build the env with :attr:`env_kwargs` (the shipped model: the env defaults).

    Args:
        model_path: a ``.zip`` (or MAPPO / IPPO ``.pt``) written by ``train-rl`` with its
            JSON sidecar next to it;
            default: the model shipped in ``agents/models``.
        deterministic: act with the mean of the Gaussian policy (default) instead of
            sampling from it; samples come from a generator seeded by :meth:`reset`.
        device: torch device for the network.
        shield: pass the policy's headings through a robot-robot collision test: robot
            by robot, the smallest turn away from the policy's heading whose whole step
            keeps ``2a + shield_margin`` from parked robots and from the moves of the
            robots decided before it (the test of :mod:`abc_env.agents.planning.warm_start`,
            without the
            obstacles). Off by default: the plain policy is decentralized (each robot
            sees only its own observation); the shield reads the WorldView.
        shield_turns: headings the shield tries per robot, ``2 pi / shield_turns`` apart.
        shield_margin: extra gap the shield keeps between robots, world units.

    Attributes:
        metadata: the parsed JSON sidecar (training config, env keyword arguments).
        env_kwargs: keyword arguments of ``abc_env.parallel_env`` the model was trained
            with (they fix the observation layout: ``lidar_rays``, ``k_nearest``).
        features: the observation transform.
        normalizer: the observation normalization.

    Raises:
        FileNotFoundError: if the model or its sidecar is missing.
        ValueError: if the sidecar is of an unknown format.
    """

    def __init__(
        self,
        model_path: str | Path | None = None,
        *,
        deterministic: bool = True,
        device: str = "cpu",
        shield: bool = False,
        shield_turns: int = 72,
        shield_margin: float = 0.5,
    ) -> None:
        self.model_path = Path(model_path) if model_path is not None else DEFAULT_MODEL
        if not self.model_path.is_file():
            raise FileNotFoundError(f"RLPolicy: no model at {self.model_path}")
        meta_path = sidecar_path(self.model_path)
        if not meta_path.is_file():
            raise FileNotFoundError(f"RLPolicy: no sidecar {meta_path} next to the model")
        self.metadata: dict[str, Any] = json.loads(meta_path.read_text())
        if self.metadata.get("format") != SIDECAR_FORMAT:
            raise ValueError(f"{meta_path}: unknown sidecar format {self.metadata.get('format')}")
        self.env_kwargs: dict[str, Any] = dict(self.metadata.get("env_kwargs", {}))
        self.features = EgocentricFeatures(**self.metadata["features"])
        self.normalizer = ObservationNormalizer.from_dict(self.metadata["normalization"])
        if len(self.normalizer.mean) != self.features.dim:
            raise ValueError(f"{meta_path}: normalization and feature lengths differ")
        self.deterministic = deterministic
        self.shield = shield
        self.shield_margin = float(shield_margin)
        self._turns = geometry.turn_offsets(shield_turns)
        if self.metadata.get("model_kind") == "torchrl":  # train-rl --algo mappo|ippo
            self._actor = load_torchrl_actor(self.model_path)
        else:
            self._actor = NumpyActor.from_policy(load_torch_policy(self.model_path, device))
        if not deterministic and not np.isfinite(self._actor.log_std).all():
            raise ValueError(f"RLPolicy: {self.model_path} (SAC) acts deterministically only")
        self._rng = np.random.default_rng()

    def reset(self, scenario: Scenario, seed: int | None) -> None:
        """Start an episode; ``seed`` seeds the action noise when not deterministic."""
        self._rng = np.random.default_rng(seed)

    def offsets(self, features: np.ndarray) -> np.ndarray:
        """Policy outputs for a batch of (unnormalized) features.

        Args:
            features: (B, features.dim) float, from :attr:`features`.

        Returns:
            (B,) float64 goal-relative offsets in [-1, 1] (see the module docstring).
        """
        actions = self._actor(self.normalizer(features)).astype(np.float64)
        if not self.deterministic:
            std = np.exp(self._actor.log_std.astype(np.float64))
            actions = actions + std * self._rng.standard_normal(actions.shape)
        return np.clip(actions.reshape(-1), -1.0, 1.0)

    def act(
        self, observations: dict[str, np.ndarray], view: WorldView | None = None
    ) -> dict[str, np.ndarray]:
        """Headings for every live agent in ``observations``.

        Args:
            observations: ``{agent: (obs_dim,) float32}`` for the live agents.
            view: the world snapshot; read only by the shield (every robot's policy
                acts on its own observation).

        Returns:
            ``{agent: array([theta], float32)}``, radians in [-pi, pi).
        """
        if not observations:
            return {}
        names = list(observations)
        raw = np.stack([np.asarray(observations[name], dtype=np.float64) for name in names])
        features, bearings = self.features(raw)
        headings = offsets_to_headings(self.offsets(features), bearings)
        if self.shield:
            if view is None:
                raise ValueError("RLPolicy(shield=True).act: needs the WorldView")
            headings = self._shielded(names, headings, view)
        return {name: headings[i : i + 1] for i, name in enumerate(names)}

    def _shielded(self, names: list[str], headings: np.ndarray, view: WorldView) -> np.ndarray:
        """Robot-by-robot smallest turn from the policy's heading that keeps robots apart.

        Robots decide in the order given; robot i's move must keep ``2a + margin`` from
        every parked robot and from the moves already decided this step, over the whole
        step (closest approach of the relative motion, as ``abc_env.agents.planning.warm_start``).
        Obstacles are left to the policy, which rarely touches them.
        """
        index = {name: i for i, name in enumerate(view.agents)}
        rows = np.array([index[name] for name in names])
        positions = np.asarray(view.positions, dtype=np.float64)
        to_goal = np.linalg.norm(view.goals[rows] - positions[rows], axis=1)
        lengths = np.minimum(view.speeds[rows] * view.dt, to_goal)  # (D,)
        reach = 2.0 * view.radius + self.shield_margin
        parked = positions[np.asarray(view.arrived)]  # parked robots never move
        p = len(parked)
        # the robots already fixed this step: parked ones, then those decided so far
        fixed = np.concatenate([parked, positions[rows]])
        fixed_moves = np.zeros_like(fixed)
        fixed_lengths = np.concatenate([np.zeros(p), lengths])
        chosen = headings.astype(np.float64)
        for k, row in enumerate(rows):
            gap = positions[row] - fixed[: p + k]  # (m, 2)
            # only robots that one step each could bring together are tested
            near = np.hypot(gap[:, 0], gap[:, 1]) <= lengths[k] + fixed_lengths[: p + k] + reach
            if near.any():
                gap = gap[near]
                candidates = chosen[k] + self._turns  # (K,)
                move = lengths[k] * np.stack([np.cos(candidates), np.sin(candidates)], axis=1)
                relative = move[:, None, :] - fixed_moves[: p + k][near][None]  # (K, m, 2)
                depth = geometry.swept_violation(
                    gap[:, 0], gap[:, 1], relative[..., 0], relative[..., 1], reach
                ).sum(axis=1)  # (K,)
                free = np.flatnonzero(depth <= 0.0)
                pick = int(free[0]) if len(free) else int(np.argmin(depth))
                chosen[k] = candidates[pick]
            fixed_moves[p + k] = lengths[k] * np.array([np.cos(chosen[k]), np.sin(chosen[k])])
        return geometry.wrap_angle(chosen).astype(np.float32)
