"""The trained actor as numpy, and loading a stable-baselines3 policy from its .zip.

:class:`NumpyActor` evaluates the mean of a trained Gaussian MLP policy with numpy, so
:class:`abc_env.agents.rl.policy.RLPolicy` acts without torch's per-call overhead;
:func:`load_torch_policy` reads the policy out of a model .zip written by ``train-rl``
(PPO or SAC) with torch, once, at construction; :func:`load_torchrl_actor` reads the actor
of a MAPPO / IPPO ``model.pt`` (``train-rl --algo mappo|ippo``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["NumpyActor", "load_torch_policy", "load_torchrl_actor"]


_ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "Tanh": np.tanh,
    "ReLU": lambda x: np.maximum(x, 0.0),
    "Identity": lambda x: x,
}


@dataclass(frozen=True, eq=False)
class NumpyActor:
    """The mean of a trained Gaussian MLP policy, evaluated with numpy.

    For a batch of a few robots torch's per-call overhead is most of the time of a
    step; the same layers in numpy take a fraction of it and need no torch at run time.

    Attributes:
        layers: ``(weight (in, out) float32, bias (out,) float32, activation name)``
            for each hidden layer, then the action head (activation ``"Identity"``).
        log_std: (action_dim,) float32, the policy's state-independent log std.
    """

    layers: tuple[tuple[np.ndarray, np.ndarray, str], ...]
    log_std: np.ndarray

    def __call__(self, observations: np.ndarray) -> np.ndarray:
        """(B, action_dim) float32 means for (B, obs_dim) normalized observations."""
        x = np.asarray(observations, dtype=np.float32)
        for weight, bias, activation in self.layers:
            x = _ACTIVATIONS[activation](x @ weight + bias)
        return x

    @classmethod
    def from_policy(cls, policy: Any) -> NumpyActor:
        """Copy the actor of an SB3 PPO ``ActorCriticPolicy`` or SAC policy (flat-input MLP).

        SAC's mean action is ``tanh(mu(latent))``; its log std depends on the state, so
        :attr:`log_std` is NaN for it (such a model acts deterministically only).

        Raises:
            ValueError: for a layer other than Linear, Tanh, ReLU (or a non-flat input).
        """
        actor = getattr(policy, "actor", None)  # SAC
        extractor = policy.pi_features_extractor if actor is None else actor.features_extractor
        if type(extractor).__name__ != "FlattenExtractor":
            raise ValueError("NumpyActor: needs the MlpPolicy's FlattenExtractor")
        if actor is None:
            modules = [*policy.mlp_extractor.policy_net, policy.action_net]
        else:
            modules = [*actor.latent_pi, actor.mu]
        layers: list[tuple[np.ndarray, np.ndarray, str]] = []
        for module in modules:
            kind = type(module).__name__
            if kind == "Linear":
                weight = module.weight.detach().cpu().numpy().T.astype(np.float32)
                bias = module.bias.detach().cpu().numpy().astype(np.float32)
                layers.append((weight, bias, "Identity"))
            elif kind in _ACTIVATIONS and layers and layers[-1][2] == "Identity":
                layers[-1] = (layers[-1][0], layers[-1][1], kind)
            else:
                raise ValueError(f"NumpyActor: unsupported layer {module}")
        if actor is not None:
            layers[-1] = (layers[-1][0], layers[-1][1], "Tanh")
            return cls(tuple(layers), np.full(len(layers[-1][1]), np.nan, dtype=np.float32))
        log_std = policy.log_std.detach().cpu().numpy().astype(np.float32)
        return cls(tuple(layers), log_std)


def load_torch_policy(model_path: Path, device: str) -> Any:
    """Load the policy network of a PPO or SAC ``.zip`` (no algorithm, env or optimizer).

    Building the whole PPO object would also allocate its rollout buffer and take
    ~100 times longer; the network is all inference needs.
    """
    from stable_baselines3.common.save_util import load_from_zip_file

    # Schedules are pickled closures; replacing them keeps a model loadable across
    # Python/SB3 versions, and inference never uses them.
    custom_objects = {
        "learning_rate": 0.0,
        "lr_schedule": _zero_schedule,
        "clip_range": _zero_schedule,
    }
    data, params, _ = load_from_zip_file(
        model_path, device=device, custom_objects=custom_objects, print_system_info=False
    )
    if data is None:
        raise ValueError(f"model: {model_path} holds no model data (not an SB3 model .zip?)")
    policy = data["policy_class"](
        data["observation_space"], data["action_space"], _zero_schedule, **data["policy_kwargs"]
    )
    policy.load_state_dict(params["policy"])
    policy.to(device)
    policy.set_training_mode(False)
    return policy


def load_torchrl_actor(model_path: Path) -> NumpyActor:
    """The actor of a MAPPO / IPPO ``model.pt``: Tanh hidden layers, a linear head.

    The file is read with ``torch.load(weights_only=True)`` (plain tensors only); its
    ``"actor"`` entry holds ``weights`` ((in, out) each), ``biases`` and ``log_std``.

    Raises:
        ValueError: naming the file, for one without an actor of that layout.
    """
    import torch

    data = torch.load(model_path, map_location="cpu", weights_only=True)
    actor = data.get("actor") if isinstance(data, dict) else None
    if not isinstance(actor, dict) or not {"weights", "biases", "log_std"} <= set(actor):
        raise ValueError(f"model: {model_path} holds no MAPPO/IPPO actor (weights, biases)")
    weights = [np.asarray(w, dtype=np.float32) for w in actor["weights"]]
    biases = [np.asarray(b, dtype=np.float32) for b in actor["biases"]]
    if not weights or len(weights) != len(biases):
        raise ValueError(f"model: {model_path}: {len(weights)} weights, {len(biases)} biases")
    for (w, b), following in zip(
        zip(weights, biases, strict=True), [*weights[1:], None], strict=True
    ):
        if (
            w.ndim != 2
            or b.shape != (w.shape[1],)
            or (following is not None and following.shape[0] != w.shape[1])
        ):
            raise ValueError(f"model: {model_path}: layer shapes {w.shape}, {b.shape} do not chain")
    activations = ["Tanh"] * (len(weights) - 1) + ["Identity"]
    layers = tuple(zip(weights, biases, activations, strict=True))
    return NumpyActor(layers, np.asarray(actor["log_std"][0], dtype=np.float32))


def _zero_schedule(_progress_remaining: float) -> float:
    return 0.0
