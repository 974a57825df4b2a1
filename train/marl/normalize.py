"""Running observation and reward normalization of the live robots (VecNormalize's rules).

The same transforms stable-baselines3's ``VecNormalize`` applies to the SB3 runs (and
with the same running statistics class), restricted to live robots as
:class:`abc_env.train.sb3.masking.MaskedVecNormalize` restricts them to live slots:

* observations: ``clip((x - mean) / sqrt(var + eps), -clip_obs, clip_obs)``;
* rewards: divided by the running standard deviation of each robot's discounted
  return, clipped to ``[-clip_reward, clip_reward]``.

The observation statistics are saved in the model's sidecar as
:class:`agents.rl.ObservationNormalizer`, so ``RLPolicy`` normalizes as training did.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd

from abc_env.agents.rl.policy import ObservationNormalizer

__all__ = ["RunningNormalization"]


class RunningNormalization:
    """Observation and return statistics of the live robots of K worlds of N robots.

    Args:
        obs_dim: F, feature length.
        shape: (K, N), worlds and robots (the discounted returns' shape).
        gamma: discount of the returns the rewards are scaled by.
        norm_reward: scale the rewards (else they pass unchanged).
        clip_obs: normalized observations are clipped to [-clip_obs, clip_obs].
        clip_reward: scaled rewards are clipped to [-clip_reward, clip_reward].
        epsilon: added to the variances before the square root.

    Attributes:
        training: update the statistics (off for evaluation).
    """

    def __init__(
        self,
        obs_dim: int,
        shape: tuple[int, int],
        gamma: float,
        *,
        norm_reward: bool = True,
        clip_obs: float = 10.0,
        clip_reward: float = 10.0,
        epsilon: float = 1e-8,
    ) -> None:
        self.obs_rms = RunningMeanStd(shape=(obs_dim,))
        self.ret_rms = RunningMeanStd(shape=())
        self.returns = np.zeros(shape)
        self.gamma = float(gamma)
        self.norm_reward = norm_reward
        self.clip_obs = float(clip_obs)
        self.clip_reward = float(clip_reward)
        self.epsilon = float(epsilon)
        self.training = True

    def observations(self, features: np.ndarray, live: np.ndarray) -> np.ndarray:
        """Normalize (K, N, F) features, first updating the statistics with the live rows.

        Args:
            features: (K, N, F) float features.
            live: (K, N) bool, the rows that update the statistics.

        Returns:
            (K, N, F) float32 normalized features.
        """
        if self.training and live.any():
            self.obs_rms.update(np.asarray(features, dtype=np.float64)[live])
        return self.normalizer()(np.asarray(features, dtype=np.float64))

    def rewards(self, rewards: np.ndarray, acted: np.ndarray, ended: np.ndarray) -> np.ndarray:
        """Scale (K, N) rewards by the running return std; returns (K, N) float32.

        Args:
            rewards: (K, N) float rewards of one step.
            acted: (K, N) bool, robots that were live (only they update the statistics).
            ended: (K, N) bool, robots whose episode is over (their return restarts).
        """
        if not self.norm_reward:
            return np.asarray(rewards, dtype=np.float32)
        if self.training:
            self.returns = np.where(acted, self.returns * self.gamma + rewards, self.returns)
            if acted.any():
                self.ret_rms.update(self.returns[acted])
        self.returns[ended] = 0.0
        scaled = rewards / np.sqrt(self.ret_rms.var + self.epsilon)
        return np.clip(scaled, -self.clip_reward, self.clip_reward).astype(np.float32)

    def normalizer(self) -> ObservationNormalizer:
        """The observation transform as it stands (what the sidecar saves)."""
        return ObservationNormalizer(
            np.asarray(self.obs_rms.mean, dtype=np.float64).copy(),
            np.asarray(self.obs_rms.var, dtype=np.float64).copy(),
            self.clip_obs,
            self.epsilon,
        )

    def state_dict(self) -> dict[str, Any]:
        """Plain data for a checkpoint (:meth:`load_state_dict` reads it back)."""
        return {
            "obs": [self.obs_rms.mean.tolist(), self.obs_rms.var.tolist(), self.obs_rms.count],
            "ret": [float(self.ret_rms.mean), float(self.ret_rms.var), self.ret_rms.count],
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the statistics of :meth:`state_dict` (the returns restart at 0).

        Raises:
            ValueError: for observation statistics of another length.
        """
        mean, var, count = state["obs"]
        if len(mean) != len(self.obs_rms.mean):
            raise ValueError(
                f"normalization: {len(mean)} features, expected {len(self.obs_rms.mean)}"
            )
        self.obs_rms.mean, self.obs_rms.var = np.asarray(mean), np.asarray(var)
        self.obs_rms.count = float(count)
        ret_mean, ret_var, ret_count = state["ret"]
        self.ret_rms.mean, self.ret_rms.var = np.float64(ret_mean), np.float64(ret_var)
        self.ret_rms.count = float(ret_count)
