"""The files of a MAPPO / IPPO run: ``model.pt``, its sidecar, checkpoints.

The run directory has the stable-baselines3 runs' layout where it applies
(:mod:`abc_env.train.sb3.trainer`): ``model.pt`` + ``model.json`` (the sidecar
``RLPolicy`` reads: ``"algorithm"`` says MAPPO or IPPO, ``"model_kind"`` says
``torchrl``), ``episodes.csv``, ``learning_curve.png``, and ``checkpoint.json`` naming
the latest ``checkpoint-<t>.pt`` and ``checkpoint-<t>-episodes.csv``. Every file is
written whole (:mod:`abc_env.files`).

``model.pt`` is a ``torch.save`` of plain tensors (loadable with ``weights_only=True``):
``{"format", "algorithm", "actor": {"weights", "biases", "log_std"}, "actor_state",
"critic_state"}``; a checkpoint adds the optimizer and normalization states and the
samples done.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import torch

from abc_env.agents.rl.policy import SIDECAR_FORMAT, sidecar_path
from abc_env.files import atomic_write_bytes
from abc_env.train.config import MARL_ALGORITHMS, TrainConfig, jsonable
from abc_env.train.marl.normalize import RunningNormalization
from abc_env.train.sb3.run_files import write_json

__all__ = ["MODEL_KIND", "MODEL_NAME", "save_torch", "sidecar", "write_sidecar"]

MODEL_KIND = "torchrl"
"""The sidecar's ``model_kind`` of a MAPPO / IPPO model (RLPolicy loads ``model.pt``)."""

MODEL_NAME = "model.pt"
"""The final model's file name in the run directory."""


def save_torch(path: Path, data: dict[str, Any]) -> None:
    """``torch.save(data)`` to ``path``, written whole."""
    buffer = io.BytesIO()
    torch.save(data, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def sidecar(
    config: TrainConfig,
    normalization: RunningNormalization,
    timesteps: int,
    history: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The model's JSON sidecar (the SB3 sidecar's fields, plus ``model_kind``/``critic``)."""
    import torchrl

    return {
        "format": SIDECAR_FORMAT,
        "algorithm": MARL_ALGORITHMS[config.algo],
        "model_kind": MODEL_KIND,
        "critic": "centralized" if config.algo == "mappo" else "per robot",
        "n_robots": config.curriculum.robots_max,
        "timesteps": int(timesteps),
        "features": config.features,
        "env_kwargs": config.env_kwargs,
        "action": "heading = wrap(goal_bearing + pi * clip(a, -1, 1))",
        "normalization": normalization.normalizer().to_dict(),
        "train_config": jsonable(config),
        "history": history or [],
        "versions": {"torchrl": torchrl.__version__, "torch": torch.__version__},
    }


def write_sidecar(model_path: Path, data: dict[str, Any]) -> Path:
    """Write ``data`` as the sidecar of ``model_path``; returns its path."""
    path = sidecar_path(model_path)
    write_json(path, data)
    return path
