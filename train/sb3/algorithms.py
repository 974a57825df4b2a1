"""The learning algorithms ``train-rl --algo`` can use: one registry entry each.

Each entry says how to build a fresh stable-baselines3 model from a
:class:`train.config.TrainConfig`, which class loads a saved one, and how its learning is
kept off the idle slots of :class:`abc_env.train.envs.vec_env.SlotVecEnv`:

* ``ppo`` (on-policy): :func:`abc_env.train.sb3.masking.install_masking` swaps in a rollout buffer
whose
  minibatches skip idle entries, and returns the callback that marks them;
* ``sac`` (off-policy): the model is built with
  :class:`abc_env.train.sb3.masking.MaskedReplayBuffer`, which never stores an idle slot's
  transition, so no callback is needed.

Checkpoints hold the model and the VecNormalize state, not SAC's replay buffer: a resumed
SAC run starts from an empty buffer (and, being past ``learning_starts``, updates at once).
Both normalize observations with :class:`abc_env.train.sb3.masking.MaskedVecNormalize` (statistics
from
live slots only). Another algorithm is one more :class:`Algorithm` in :data:`ALGORITHMS`
(its actor must be an MLP that :class:`agents.rl.NumpyActor` can copy for ``RLPolicy``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecEnv

from abc_env.train.sb3.masking import MaskedReplayBuffer, install_masking

__all__ = ["ALGORITHMS", "Algorithm"]


@dataclass(frozen=True)
class Algorithm:
    """How ``train-rl`` builds, loads and masks one algorithm.

    Attributes:
        name: the algorithm's name in the sidecar (``"PPO"``).
        model_class: the stable-baselines3 class (its ``load`` reads checkpoints).
        build: ``build(config, env, tensorboard_log) -> model``, a fresh model.
        masking: ``masking(model, seed) -> callback or None``, called after building or
            loading, before ``learn``; keeps idle slots out of the updates.
    """

    name: str
    model_class: type[BaseAlgorithm]
    build: Callable[[Any, VecEnv, str | None], BaseAlgorithm]
    masking: Callable[[BaseAlgorithm, int | None], BaseCallback | None]


def _learning_rate(config: Any) -> LinearSchedule:
    return LinearSchedule(config.learning_rate, config.final_learning_rate, 1.0)


def _build_ppo(config: Any, env: VecEnv, tensorboard_log: str | None) -> PPO:
    arch = list(config.net_arch)
    return PPO(
        "MlpPolicy",
        env,
        learning_rate=_learning_rate(config),
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        vf_coef=config.vf_coef,
        max_grad_norm=config.max_grad_norm,
        target_kl=config.target_kl or None,
        policy_kwargs={"net_arch": {"pi": arch, "vf": arch}, "log_std_init": config.log_std_init},
        tensorboard_log=tensorboard_log,
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def _build_sac(config: Any, env: VecEnv, tensorboard_log: str | None) -> SAC:
    """SAC with its entropy weight tuned automatically (target entropy -1 per action)."""
    arch = list(config.net_arch)
    return SAC(
        "MlpPolicy",
        env,
        learning_rate=_learning_rate(config),
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        batch_size=config.batch_size,
        tau=config.tau,
        gamma=config.gamma,
        train_freq=(config.train_freq, "step"),
        gradient_steps=config.gradient_steps,
        replay_buffer_class=MaskedReplayBuffer,
        ent_coef="auto",
        policy_kwargs={"net_arch": {"pi": arch, "qf": arch}},
        tensorboard_log=tensorboard_log,
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def _no_callback(model: BaseAlgorithm, seed: int | None) -> None:
    """The buffer masks itself (:class:`~abc_env.train.sb3.masking.MaskedReplayBuffer`)."""


ALGORITHMS: dict[str, Algorithm] = {
    "ppo": Algorithm("PPO", PPO, _build_ppo, install_masking),
    "sac": Algorithm("SAC", SAC, _build_sac, _no_callback),
}
"""``--algo`` name -> :class:`Algorithm`."""
