r"""``train-rl``: PPO with one policy shared by every robot, on a curriculum of random maps.

Every robot of every world copy is one slot of a :class:`train.vec_env.SlotVecEnv`; the
slots that have no moving robot are masked out of learning (:mod:`train.masking`).
Observations are the goal-frame features of :class:`agents.rl.EgocentricFeatures`,
normalized by a running mean and variance (VecNormalize, saved with the model); actions
are goal-relative heading offsets in [-1, 1]; rewards are normalized by the running
standard deviation of the discounted return.

Outputs in ``--out-dir``:

* ``model.zip`` and ``model.json``: the trained model and its sidecar (this config, the
  observation normalization, the env keyword arguments), loadable by
  ``agents.RLPolicy("<out-dir>/model.zip")``;
* ``vecnormalize.pkl``: the full VecNormalize state (observation and return statistics);
* ``episodes.csv``: one row per robot episode (timesteps, return, length, success,
  contacts, robots in the world);
* ``learning_curve.png``: episode return and success rate against timesteps;
* ``tb/``: TensorBoard logs, when tensorboard is installed;
* ``checkpoint.json`` naming the latest ``checkpoint-<t>.zip``, its VecNormalize state
  and its episode log. Every file is written whole through :mod:`abc_env.files`,
  and the manifest last, so a run killed at any moment leaves a complete checkpoint that
  ``--resume`` continues from.

The shipped model (``agents/models/ppo_shared.*``) was trained in two stages, the second
resumed from the first with proximity shaping switched on (36 + 10 min on 2 shared cores)::

    train-rl --total-timesteps 15000000 --contact-weight 8 --seed 0 --out-dir runs/ppo_shared
    train-rl --resume --total-timesteps 20000000 --contact-weight 8 --proximity-weight 2 \
        --seed 0 --out-dir runs/ppo_shared
    cp runs/ppo_shared/model.zip agents/models/ppo_shared.zip
    cp runs/ppo_shared/model.json agents/models/ppo_shared.json
"""

from __future__ import annotations

import argparse
import ast
import csv
import dataclasses
import importlib.util
import inspect
import itertools
import json
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import LinearSchedule
from tqdm import tqdm

from abc_env.agents.rl import (
    SIDECAR_FORMAT,
    EgocentricFeatures,
    ObservationNormalizer,
    sidecar_path,
)
from abc_env.files import atomic_open, atomic_write_bytes, atomic_write_text
from abc_env.rewards import RewardWeights
from abc_env.train.curriculum import Curriculum
from abc_env.train.masking import MaskedVecNormalize, install_masking
from abc_env.train.vec_env import ProximityShaping, SlotVecEnv

__all__ = ["TrainConfig", "cli", "main", "parse_args", "write_learning_curve"]

EPISODE_COLUMNS = ("timesteps", "return", "length", "success", "contacts", "n_robots")


@dataclass
class TrainConfig:
    """Everything ``train-rl`` needs; each field is a ``--flag`` (underscores as dashes).

    The curriculum's fields are flags too (``--robots-max``...), declared once in
    :class:`train.curriculum.Curriculum`.
    """

    total_timesteps: int = 15_000_000
    """Slot steps to train for, idle slots included (SB3's ``num_timesteps``)."""
    seed: int = 0
    """Seeds the env copies (through ``VecEnv.seed``), torch and the minibatch shuffling."""
    out_dir: str = "runs/ppo_shared"
    """Directory for the model, sidecar, checkpoints, curves and logs."""
    resume: bool = False
    """Continue from ``<out_dir>/checkpoint.json`` instead of starting afresh."""

    n_copies: int = 8
    """World copies stepped side by side; the VecEnv has ``n_copies * robots_max`` slots."""
    n_workers: int = 2
    """Subprocesses the copies are spread over (0: step them in the training process)."""
    torch_threads: int = 1
    """Threads torch may use (the workers take the other cores)."""

    curriculum: Curriculum = field(default_factory=Curriculum)
    """The random training scenarios: each field of train.curriculum.Curriculum is a flag."""
    lidar_rays: int = 16
    """``lidar_rays`` of the env (fixes the observation layout)."""
    k_nearest: int = 4
    """``k_nearest`` of the env (fixes the observation layout)."""
    contact_weight: float = 8.0
    """Training reward: penalty per step touching anything (env default 1)."""
    arrival_weight: float = 10.0
    """Training reward: bonus on arrival (env default 10)."""
    proximity_weight: float = 0.0
    """Training reward: extra penalty for nearing another robot, at contact (0: off)."""
    proximity_margin: float = 12.0
    """Training reward: clearance at which the proximity penalty starts, world units."""

    n_steps: int = 256
    """Steps per slot in one rollout; a rollout is ``n_steps * n_copies * robots_max`` entries."""
    batch_size: int = 1024
    """Minibatch size, in acted (unmasked) transitions."""
    n_epochs: int = 8
    """Passes over each rollout."""
    learning_rate: float = 3e-4
    """Adam step size at the start of training."""
    final_learning_rate: float = 5e-5
    """Adam step size at the end; it decays linearly in between."""
    gamma: float = 0.99
    """Discount factor per step."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO's probability-ratio clip."""
    ent_coef: float = 0.0
    """Entropy bonus weight."""
    vf_coef: float = 0.5
    """Value-loss weight."""
    max_grad_norm: float = 0.5
    """Gradient-norm clip."""
    target_kl: float = 0.05
    """Stop a rollout's epochs early when the approximate KL exceeds this (0: never)."""
    log_std_init: float = -1.0
    """Initial log standard deviation of the Gaussian over offsets (offset 1 = half turn)."""
    net_arch: tuple[int, ...] = (128, 128)
    """Hidden layer widths of the policy and of the value network (separate networks)."""
    norm_reward: bool = True
    """Divide rewards by the running standard deviation of the discounted return."""
    clip_obs: float = 10.0
    """Clip normalized observations to [-clip_obs, clip_obs]."""

    checkpoint_every: int = 250_000
    """Timesteps between checkpoints."""
    progress_bar: bool = True
    """Show a tqdm progress bar."""
    tensorboard: bool = True
    """Write TensorBoard logs to ``<out_dir>/tb`` when tensorboard is installed."""

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``abc_env.parallel_env`` that RLPolicy's env needs."""
        return {"lidar_rays": self.lidar_rays, "k_nearest": self.k_nearest}

    @property
    def train_env_kwargs(self) -> dict[str, Any]:
        """:attr:`env_kwargs` plus the training reward weights."""
        weights = RewardWeights(contact=self.contact_weight, arrival=self.arrival_weight)
        return {**self.env_kwargs, "reward_weights": weights}


def _field_docs(cls: type) -> dict[str, str]:
    """The docstring under each dataclass field (for ``--help``)."""
    tree = ast.parse(inspect.getsource(cls))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs: dict[str, str] = {}
    for node, after in itertools.pairwise(body):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = after.value.value
    return docs


def _add_flags(parser: argparse.ArgumentParser, cls: type, skip: tuple[str, ...] = ()) -> None:
    """One ``--flag`` per dataclass field of ``cls``, its docstring as the help."""
    docs = _field_docs(cls)
    for f in fields(cls):
        if f.name in skip:
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default
        if isinstance(default, bool):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=default,
                                help=docs.get(f.name))  # fmt: skip
        elif isinstance(default, tuple):
            parser.add_argument(flag, type=int, nargs="+", default=default, help=docs.get(f.name))
        else:
            parser.add_argument(flag, type=type(default), default=default, help=docs.get(f.name))


def parse_args(args: Sequence[str] | None = None) -> TrainConfig:
    """Parse ``train-rl`` arguments into a :class:`TrainConfig` (one flag per field)."""
    parser = argparse.ArgumentParser(
        prog="train-rl",
        description="Train a PPO policy shared by every robot on random abc_env scenarios.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    _add_flags(parser, TrainConfig, skip=("curriculum",))
    _add_flags(parser.add_argument_group("curriculum"), Curriculum)  # type: ignore[arg-type]
    values = vars(parser.parse_args(args))
    values["net_arch"] = tuple(values["net_arch"])
    curriculum = {f.name: values.pop(f.name) for f in fields(Curriculum)}
    return TrainConfig(**values, curriculum=Curriculum(**curriculum))


# -- files ---------------------------------------------------------------------------


def _write_json(path: Path, data: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def _write_episodes(path: Path, episodes: list[tuple]) -> None:
    with atomic_open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(EPISODE_COLUMNS)
        writer.writerows(episodes)


def _read_episodes(path: Path) -> list[tuple]:
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))[1:]
    return [(int(t), float(r), int(n), int(s), int(c), int(k)) for t, r, n, s, c, k in rows]


def _sidecar(
    config: TrainConfig,
    vec_normalize: MaskedVecNormalize,
    timesteps: int,
    history: list[dict] | None = None,
) -> dict:
    rms = vec_normalize.obs_rms
    normalizer = ObservationNormalizer(
        np.asarray(rms.mean, dtype=np.float64),
        np.asarray(rms.var, dtype=np.float64),
        float(vec_normalize.clip_obs),
        float(vec_normalize.epsilon),
    )
    import stable_baselines3

    return {
        "format": SIDECAR_FORMAT,
        "algorithm": "PPO",
        "timesteps": int(timesteps),
        "features": {"lidar_rays": config.lidar_rays, "k_nearest": config.k_nearest},
        "env_kwargs": config.env_kwargs,
        "action": "heading = wrap(goal_bearing + pi * clip(a, -1, 1))",
        "normalization": normalizer.to_dict(),
        "train_config": _jsonable(config),
        "history": history or [],
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
        },
    }


def write_learning_curve(episodes: list[tuple], path: Path, window: int = 500) -> None:
    """Plot episode return and success rate against timesteps (rolling means).

    Args:
        episodes: rows of :data:`EPISODE_COLUMNS`, one per robot episode.
        path: the PNG to write.
        window: robot episodes per rolling mean.
    """
    from abc_env.render.learning import write_learning_curve as draw

    data = np.asarray(episodes, dtype=np.float64).reshape(-1, len(EPISODE_COLUMNS))
    draw(
        path,
        data[:, 0],
        data[:, 1],
        {"arrived": data[:, 3], "touched anything": np.minimum(data[:, 4], 1.0)},
        title="PPO, shared policy (per robot episode)",
        window=window,
    )


# -- callbacks -----------------------------------------------------------------------


class _TrainingMonitor(BaseCallback):
    """Curriculum progress, the episode log, checkpoints and the progress bar."""

    def __init__(self, config: TrainConfig, vec_env: SlotVecEnv, episodes: list[tuple],
                 save_checkpoint: Callable[[], None]) -> None:  # fmt: skip
        super().__init__()
        self.config = config
        self.vec_env = vec_env
        self.episodes = episodes
        self.save_checkpoint = save_checkpoint
        self.recent: deque[tuple] = deque(maxlen=500)
        self.bar: tqdm | None = None
        self.next_checkpoint = 0
        self._shown = 0

    def _on_training_start(self) -> None:
        done = self.model.num_timesteps
        self.next_checkpoint = done + self.config.checkpoint_every
        if self.config.progress_bar:
            self.bar = tqdm(total=self.config.total_timesteps, initial=done, unit="step",
                            dynamic_ncols=True, smoothing=0.05)  # fmt: skip
        self._shown = done

    def _on_rollout_start(self) -> None:
        self.vec_env.set_progress(self.model.num_timesteps / self.config.total_timesteps)

    def _on_step(self) -> bool:
        t = self.model.num_timesteps
        for info in self.locals["infos"]:
            episode = info.get("episode")
            if episode is None:
                continue
            row = (t, round(episode["r"], 4), episode["l"], int(info["is_success"]),
                   int(info.get("contacts", 0)), int(info.get("n_robots", 0)))  # fmt: skip
            self.episodes.append(row)
            self.recent.append(row)
        if self.bar is not None and t - self._shown >= 2000:
            self.bar.update(t - self._shown)
            self._shown = t
            if self.recent:
                recent = np.asarray(self.recent, dtype=np.float64)
                self.bar.set_postfix(
                    ret=f"{recent[:, 1].mean():.1f}", succ=f"{recent[:, 3].mean():.2f}",
                    contacts=f"{recent[:, 4].mean():.2f}",
                )  # fmt: skip
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer
        self.logger.record("rollout/acted_fraction", getattr(buffer, "valid_fraction", 1.0))
        if self.recent:
            recent = np.asarray(self.recent, dtype=np.float64)
            self.logger.record("rollout/contacts_mean", float(recent[:, 4].mean()))
            self.logger.record("rollout/robot_success", float(recent[:, 3].mean()))
        robots, obstacles = self.config.curriculum.bounds(
            self.model.num_timesteps / self.config.total_timesteps
        )
        self.logger.record("curriculum/robots_max", robots)
        self.logger.record("curriculum/obstacles_max", obstacles)
        if self.model.num_timesteps >= self.next_checkpoint:
            self.save_checkpoint()
            self.next_checkpoint = self.model.num_timesteps + self.config.checkpoint_every

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.update(self.model.num_timesteps - self._shown)
            self.bar.close()


# -- main ----------------------------------------------------------------------------


def _build_model(config: TrainConfig, env: MaskedVecNormalize, out_dir: Path) -> PPO:
    tensorboard_log = None
    if config.tensorboard and importlib.util.find_spec("tensorboard") is not None:
        tensorboard_log = str(out_dir / "tb")
    arch = list(config.net_arch)
    return PPO(
        "MlpPolicy",
        env,
        learning_rate=LinearSchedule(config.learning_rate, config.final_learning_rate, 1.0),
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


def _resume(
    config: TrainConfig, vec_env: SlotVecEnv, out_dir: Path, manifest_path: Path
) -> tuple[MaskedVecNormalize, PPO, list[tuple], list[dict[str, Any]]]:
    """Load the latest checkpoint: ``(env, model, episodes, history)``.

    ``history`` lists the earlier stages of the run: ``[{"from", "to", "config"}]``.
    """
    manifest = json.loads(manifest_path.read_text())
    env = MaskedVecNormalize.load(str(out_dir / manifest["vecnormalize"]), vec_env)
    env.training = True
    model = PPO.load(out_dir / manifest["model"], env=env, device="cpu")
    episodes = _read_episodes(out_dir / manifest["episodes"])
    history = [*manifest.get("history", [])]
    history.append({
        "from": history[-1]["to"] if history else 0,
        "to": model.num_timesteps,
        "config": manifest["config"],
    })  # fmt: skip
    # New scenario seeds for the rest of the run: replaying the first episodes
    # after a resume would repeat data the model has already learned from.
    env.seed(config.seed + 7919 * (model.num_timesteps // 1000 + 1))
    model._last_obs = None  # make learn() reset the (re-seeded) env
    print(f"train-rl: resuming from {manifest['model']} at {model.num_timesteps} steps")
    return env, model, episodes, history


def _start(
    config: TrainConfig, vec_env: SlotVecEnv, out_dir: Path
) -> tuple[MaskedVecNormalize, PPO]:
    """A fresh normalized env and PPO model."""
    env = MaskedVecNormalize(
        vec_env,
        norm_obs=True,
        norm_reward=config.norm_reward,
        clip_obs=config.clip_obs,
        gamma=config.gamma,
    )
    return env, _build_model(config, env, out_dir)


def _save_model(path: Path, model: PPO) -> None:
    with atomic_open(path, "wb") as handle:
        model.save(handle)


def _save_state(
    out_dir: Path,
    names: dict[str, str],
    model: PPO,
    env: MaskedVecNormalize,
    episodes: list[tuple],
) -> None:
    """Write the model, VecNormalize state and episode log under ``names`` in ``out_dir``."""
    _save_model(out_dir / names["model"], model)
    atomic_write_bytes(out_dir / names["vecnormalize"], _pickled(env))
    _write_episodes(out_dir / names["episodes"], episodes)


def _checkpointer(
    config: TrainConfig,
    out_dir: Path,
    model: PPO,
    env: MaskedVecNormalize,
    episodes: list[tuple],
    history: list[dict[str, Any]],
) -> Callable[[], None]:
    """A function that writes a complete checkpoint, the manifest last, and prunes older."""

    def save_checkpoint() -> None:
        t = model.num_timesteps
        names = {
            "model": f"checkpoint-{t}.zip",
            "vecnormalize": f"checkpoint-{t}-vecnormalize.pkl",
            "episodes": f"checkpoint-{t}-episodes.csv",
        }
        _save_state(out_dir, names, model, env, episodes)
        _write_json(
            out_dir / "checkpoint.json",
            {"timesteps": t, **names, "config": _jsonable(config), "history": history},
        )
        for old in out_dir.glob("checkpoint-*"):
            if old.name not in names.values():
                old.unlink()

    return save_checkpoint


def _write_outputs(
    config: TrainConfig,
    out_dir: Path,
    model: PPO,
    env: MaskedVecNormalize,
    episodes: list[tuple],
    history: list[dict[str, Any]],
) -> dict[str, Path]:
    """Write the final model, sidecar, VecNormalize state, episode log and curve."""
    paths = {
        "model": out_dir / "model.zip",
        "sidecar": sidecar_path(out_dir / "model.zip"),
        "vecnormalize": out_dir / "vecnormalize.pkl",
        "episodes": out_dir / "episodes.csv",
        "curve": out_dir / "learning_curve.png",
        "checkpoint": out_dir / "checkpoint.json",
    }
    _save_model(paths["model"], model)
    _write_json(paths["sidecar"], _sidecar(config, env, model.num_timesteps, history))
    atomic_write_bytes(paths["vecnormalize"], _pickled(env))
    _write_episodes(paths["episodes"], episodes)
    write_learning_curve(episodes, paths["curve"])
    return paths


def main(args: Sequence[str] | TrainConfig | None = None) -> dict[str, Path]:
    """Train (or resume) and write every output; returns the paths written.

    Args:
        args: command-line arguments, a ready :class:`TrainConfig`, or None for
            ``sys.argv[1:]``.

    Returns:
        ``{"model", "sidecar", "vecnormalize", "episodes", "curve", "checkpoint"}`` paths.
    """
    config = args if isinstance(args, TrainConfig) else parse_args(args)
    out_dir = Path(config.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(max(1, config.torch_threads))
    manifest_path = out_dir / "checkpoint.json"
    if config.resume and not manifest_path.is_file():
        raise FileNotFoundError(f"--resume: no checkpoint at {manifest_path}")

    vec_env = SlotVecEnv(
        config.curriculum,
        n_copies=config.n_copies,
        max_robots=config.curriculum.robots_max,
        n_workers=config.n_workers,
        env_kwargs=config.train_env_kwargs,
        features=EgocentricFeatures(config.lidar_rays, config.k_nearest),
        shaping=ProximityShaping(config.proximity_weight, config.proximity_margin),
    )
    try:
        if config.resume:
            env, model, episodes, history = _resume(config, vec_env, out_dir, manifest_path)
        else:
            (env, model), episodes, history = _start(config, vec_env, out_dir), [], []
        mask_callback = install_masking(model, seed=config.seed)
        save_checkpoint = _checkpointer(config, out_dir, model, env, episodes, history)
        monitor = _TrainingMonitor(config, vec_env, episodes, save_checkpoint)
        remaining = max(0, config.total_timesteps - model.num_timesteps)
        interrupted = False
        started = time.perf_counter()
        try:
            model.learn(
                remaining,
                callback=CallbackList([mask_callback, monitor]),
                reset_num_timesteps=not config.resume,
                tb_log_name="ppo",
            )
        except KeyboardInterrupt:
            interrupted = True
            print("train-rl: interrupted; saving a checkpoint", file=sys.stderr)
        save_checkpoint()
        paths = _write_outputs(config, out_dir, model, env, episodes, history)
        minutes = (time.perf_counter() - started) / 60.0
        status = "interrupted" if interrupted else "done"
        print(f"train-rl: {status} at {model.num_timesteps} steps in {minutes:.1f} min; "
              f"wrote {paths['model']}")  # fmt: skip
        return paths
    finally:
        vec_env.close()


def _pickled(env: MaskedVecNormalize) -> bytes:
    import pickle

    return pickle.dumps(env)


def _jsonable(config: TrainConfig) -> dict[str, Any]:
    """The config as flat JSON data (the curriculum's fields beside the others, as flags)."""
    data = dataclasses.asdict(config)
    data.update(data.pop("curriculum"))
    data["net_arch"] = list(config.net_arch)
    return data


def cli() -> None:
    """Console-script entry point of ``train-rl``."""
    main(sys.argv[1:])


if __name__ == "__main__":
    cli()
