"""Keep the idle slots of a :class:`~abc_env.train.envs.vec_env.SlotVecEnv` out of learning.

SB3's on-policy loop stores every slot at every step. Three small pieces drop the idle
ones (``infos[i]["slot_acted"] == False``) without touching SB3's loop:

* :class:`SlotMaskCallback` copies each step's ``slot_acted`` flags into the buffer
  (``on_step`` runs after ``env.step`` and before ``rollout_buffer.add``);
* :class:`MaskedRolloutBuffer` yields minibatches of the acted entries only, so the
  policy, value and entropy losses and the advantage normalization never see idle rows;
* :class:`MaskedVecNormalize` updates its observation statistics with live slots only
  and its return statistics with acted slots only.

Without the callback the buffer masks nothing and PPO behaves as usual.

Off-policy (SAC), :class:`MaskedReplayBuffer` does the same for the replay buffer: SB3
hands it every slot of a VecEnv step at once together with the step's infos, and it stores
only the transitions of slots that acted, one per row, so sampled minibatches hold real
transitions only (an idle slot's "transition" is a repeated last observation with reward 0
and ``done=True``; trained on, it would teach the critic that a parked robot is worth 0
from any state). :class:`MaskedVecNormalize` serves both algorithms.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer, RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.type_aliases import RolloutBufferSamples
from stable_baselines3.common.vec_env import VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

__all__ = [
    "MaskedReplayBuffer", "MaskedRolloutBuffer", "MaskedVecNormalize", "SlotMaskCallback",
    "install_masking",
]  # fmt: skip


def _flags(infos: list[dict], key: str) -> np.ndarray:
    return np.array([bool(info.get(key, True)) for info in infos], dtype=bool)


class MaskedRolloutBuffer(RolloutBuffer):
    """A RolloutBuffer whose minibatches skip entries marked invalid.

    Attributes:
        valid: (buffer_size, n_envs) bool; True rows are trained on. Reset to all True.
        rng: shuffles the minibatches (a generator of its own, not numpy's global one).
    """

    valid: np.ndarray

    def __init__(self, *args: Any, seed: int | None = None, **kwargs: Any) -> None:
        """``RolloutBuffer``'s arguments, and ``seed`` for the minibatch shuffling."""
        self.rng = np.random.default_rng(seed)
        super().__init__(*args, **kwargs)

    def reset(self) -> None:
        """Empty the buffer and mark every entry valid."""
        self.valid = np.ones((self.buffer_size, self.n_envs), dtype=bool)
        super().reset()

    @property
    def valid_fraction(self) -> float:
        """Share of the entries that are trained on."""
        return float(self.valid.mean())

    def get(self, batch_size: int | None = None) -> Generator[RolloutBufferSamples, None, None]:
        """Yield shuffled minibatches of the valid entries only."""
        assert self.full, "MaskedRolloutBuffer.get: the buffer is not full"
        if not self.generator_ready:
            for name in ("observations", "actions", "values", "log_probs", "advantages", "returns"):
                self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
            self._flat_valid = self.valid.swapaxes(0, 1).reshape(-1)
            self.generator_ready = True
        indices = self.rng.permutation(np.flatnonzero(self._flat_valid))
        if batch_size is None:
            batch_size = len(indices)
        for start in range(0, len(indices), batch_size):
            yield self._get_samples(indices[start : start + batch_size])


class MaskedReplayBuffer(ReplayBuffer):
    """A ReplayBuffer that stores only the transitions of slots that acted.

    SAC builds it with ``n_envs`` = the VecEnv's slots; it keeps one transition per row
    (internally ``n_envs = 1``, so ``buffer_size`` counts transitions) and drops every
    slot whose ``infos[i]["slot_acted"]`` is False. Time-limit truncations are kept as
    SB3 keeps them (``handle_timeout_termination``: no bootstrap cut at ``max_steps``).

    Attributes:
        slots: the VecEnv's number of slots.
        dropped: idle-slot transitions not stored, since construction.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: Any,
        action_space: Any,
        device: Any = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
    ) -> None:
        if optimize_memory_usage:
            raise ValueError("MaskedReplayBuffer: optimize_memory_usage is not supported")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device,
            n_envs=1,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.slots = n_envs
        self.dropped = 0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store the acted slots' transitions of one VecEnv step ((slots, ...) arrays)."""
        acted = np.flatnonzero(_flags(infos, "slot_acted"))
        self.dropped += len(infos) - len(acted)
        for i in acted.tolist():
            super().add(
                obs[i : i + 1],
                next_obs[i : i + 1],
                action[i : i + 1],
                reward[i : i + 1],
                done[i : i + 1],
                [infos[i]],
            )


class SlotMaskCallback(BaseCallback):
    """Writes each step's ``slot_acted`` flags into a :class:`MaskedRolloutBuffer`."""

    def _on_step(self) -> bool:
        buffer = self.model.rollout_buffer if isinstance(self.model, OnPolicyAlgorithm) else None
        if isinstance(buffer, MaskedRolloutBuffer) and buffer.pos < buffer.buffer_size:
            buffer.valid[buffer.pos] = _flags(self.locals["infos"], "slot_acted")
        return True


class MaskedVecNormalize(VecNormalize):
    """VecNormalize whose running statistics ignore idle slots.

    Observations are normalized for every slot; ``obs_rms`` is updated only with the
    rows whose ``slot_live`` is True and ``ret_rms`` only with the slots that acted.
    """

    def step_wait(self) -> VecEnvStepReturn:
        """Step, update the statistics on real rows, normalize."""
        obs, rewards, dones, infos = self.venv.step_wait()
        assert isinstance(obs, np.ndarray)
        self.old_obs = obs
        self.old_reward = rewards
        live = _flags(infos, "slot_live")
        acted = _flags(infos, "slot_acted")
        if self.training and self.norm_obs and live.any():
            self.obs_rms.update(obs[live])
        normalized = self.normalize_obs(obs)
        if self.training:
            self.returns = self.returns * self.gamma + rewards
            if acted.any():
                self.ret_rms.update(self.returns[acted])
        rewards = self.normalize_reward(rewards)
        for index, done in enumerate(dones):
            if done and "terminal_observation" in infos[index]:
                infos[index]["terminal_observation"] = self.normalize_obs(
                    infos[index]["terminal_observation"]
                )
        self.returns[dones] = 0
        return normalized, rewards, dones, infos

    def reset(self) -> np.ndarray | dict[str, np.ndarray]:
        """Reset; the statistics learn from the live slots' first observations only."""
        obs = self.venv.reset()
        assert isinstance(obs, np.ndarray)
        self.old_obs = obs
        self.returns = np.zeros(self.num_envs)
        live = _flags(self.venv.reset_infos, "slot_live")
        if self.training and self.norm_obs and live.any():
            self.obs_rms.update(obs[live])
        return self.normalize_obs(obs)


def install_masking(model: BaseAlgorithm, seed: int | None = None) -> SlotMaskCallback:
    """Swap a PPO model's rollout buffer for a masked one; returns the callback to use.

    Called after constructing or loading the model (the buffer is never saved, so the
    model's ``.zip`` stays loadable without this package).

    Args:
        model: a stable-baselines3 on-policy model (PPO).
        seed: seeds the minibatch shuffling.

    Raises:
        ValueError: if ``model`` is not an on-policy model (it has no rollout buffer).
    """
    if not isinstance(model, OnPolicyAlgorithm):
        raise ValueError(f"model: expected an on-policy model (PPO), got {type(model).__name__}")
    old = model.rollout_buffer
    model.rollout_buffer = MaskedRolloutBuffer(
        old.buffer_size,
        old.observation_space,
        old.action_space,
        device=old.device,
        gae_lambda=old.gae_lambda,
        gamma=old.gamma,
        n_envs=old.n_envs,
        seed=seed,
    )
    return SlotMaskCallback()
