"""The actor shared by every robot and the critic (centralized for MAPPO, not for IPPO).

Both are :class:`torchrl.modules.MultiAgentMLP` over the group ``"robot"``:

* actor: ``share_params=True, centralized=False``: each robot's mean offset from its own
  (F,) features; a state-independent log standard deviation (as stable-baselines3's
  ``MlpPolicy``) makes it a Gaussian; the env clips the sampled offset to [-1, 1];
* MAPPO critic: ``centralized=True, share_params=False``: robot i's value from the
  features of all N robots (input width N x F), one network per robot (a shared
  centralized MLP would give every robot the same value, and each robot has its own
  reward);
* IPPO critic: ``centralized=False, share_params=True``: each robot's value from its own
  features only, as the stable-baselines3 runs' value network.

Both are initialized as stable-baselines3 initializes its ``MlpPolicy`` (orthogonal,
gains sqrt(2) / 0.01 / 1), so the three algorithms of the comparison start alike.

:func:`actor_layers` exports the actor for :class:`agents.rl.NumpyActor`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.data import Composite
from torchrl.modules import IndependentNormal, MultiAgentMLP, ProbabilisticActor, ValueOperator

from abc_env.train.marl.env import GROUP

__all__ = ["CRITICS", "StateIndependentScale", "actor_layers", "make_actor", "make_critic"]

CRITICS = {"mappo": True, "ippo": False}
"""``--algo`` -> whether its critic is centralized."""


class StateIndependentScale(nn.Module):
    """``loc -> (loc, exp(log_std))``: a learned log std per action dimension.

    Args:
        action_dim: action length.
        log_std_init: initial log standard deviation.
    """

    def __init__(self, action_dim: int, log_std_init: float) -> None:
        super().__init__()
        self.log_std = nn.Parameter(torch.full((action_dim,), float(log_std_init)))

    def forward(self, loc: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(..., action_dim) means -> the means and their (...,  action_dim) scales."""
        return loc, self.log_std.exp().expand_as(loc)


def _orthogonal_init(mlp: MultiAgentMLP, head_gain: float) -> None:
    """stable-baselines3's initialization: orthogonal weights, zero biases.

    Hidden layers get gain sqrt(2), the last layer ``head_gain`` (SB3: 0.01 for the
    action mean, so a fresh policy drives nearly straight at the goal; 1 for values).
    Each robot's network of a non-shared MLP is initialized on its own.
    """
    layers = sorted({int(key[0]) for key in mlp.params.keys(True, True)})
    with torch.no_grad():
        for layer in layers:
            weight = mlp.params[str(layer), "weight"]
            gain = head_gain if layer == layers[-1] else float(np.sqrt(2.0))
            for matrix in weight.reshape(-1, *weight.shape[-2:]):
                nn.init.orthogonal_(matrix, gain=gain)
            mlp.params[str(layer), "bias"].zero_()


def _mlp(
    inputs: int, outputs: int, n_agents: int, arch: Sequence[int], *, centralized: bool,
    share_params: bool,
) -> MultiAgentMLP:  # fmt: skip
    return MultiAgentMLP(
        n_agent_inputs=inputs,
        n_agent_outputs=outputs,
        n_agents=n_agents,
        centralized=centralized,
        share_params=share_params,
        depth=len(arch),
        num_cells=list(arch),
        activation_class=nn.Tanh,
    )


def make_actor(
    action_spec: Composite, obs_dim: int, n_agents: int, arch: Sequence[int], log_std_init: float
) -> ProbabilisticActor:
    """The shared Gaussian actor: ``("robot", "observation")`` -> ``("robot", "action")``.

    Writes the action's log probability to ``("robot", "action_log_prob")``.

    Args:
        action_spec: the env's ``full_action_spec`` (its ``("robot", "action")`` entry).
        obs_dim: F, features per robot.
        n_agents: N, robots of the group.
        arch: hidden layer widths (Tanh between).
        log_std_init: initial log standard deviation of the offsets.
    """
    mlp = _mlp(obs_dim, 1, n_agents, arch, centralized=False, share_params=True)
    _orthogonal_init(mlp, head_gain=0.01)
    net = nn.Sequential(mlp, StateIndependentScale(1, log_std_init))
    module = TensorDictModule(
        net, in_keys=[(GROUP, "observation")], out_keys=[(GROUP, "loc"), (GROUP, "scale")]
    )
    return ProbabilisticActor(
        module,
        spec=action_spec[GROUP, "action"],
        in_keys=[(GROUP, "loc"), (GROUP, "scale")],
        out_keys=[(GROUP, "action")],
        distribution_class=IndependentNormal,
        return_log_prob=True,
        log_prob_key=(GROUP, "action_log_prob"),
    )


def make_critic(algo: str, obs_dim: int, n_agents: int, arch: Sequence[int]) -> ValueOperator:
    """The critic of ``algo``: ``("robot", "observation")`` -> ``("robot", "state_value")``.

    Raises:
        ValueError: for an ``algo`` other than ``mappo`` or ``ippo``.
    """
    if algo not in CRITICS:
        raise ValueError(f"algo: expected one of {sorted(CRITICS)}, got {algo!r}")
    centralized = CRITICS[algo]
    net = _mlp(obs_dim, 1, n_agents, arch, centralized=centralized, share_params=not centralized)
    _orthogonal_init(net, head_gain=1.0)
    return ValueOperator(net, in_keys=[(GROUP, "observation")], out_keys=[(GROUP, "state_value")])


def actor_layers(actor: ProbabilisticActor) -> dict[str, list[np.ndarray]]:
    """The actor's layers as arrays, for :class:`agents.rl.NumpyActor`.

    Returns:
        ``{"weights": [(in, out) float32...], "biases": [(out,) float32...],
        "log_std": [(1,) float32]}``; hidden layers are Tanh, the last one linear.
    """
    mlp, scale = actor.module[0].module  # TensorDictModule -> Sequential
    params = {name: value.detach().cpu().numpy() for name, value in mlp.params.items(True, True)}
    linear = sorted({int(key[0]) for key in params})  # keys ("0", "weight"), ...
    return {
        "weights": [params[(str(i), "weight")].T.astype(np.float32).copy() for i in linear],
        "biases": [params[(str(i), "bias")].astype(np.float32).copy() for i in linear],
        "log_std": [scale.log_std.detach().cpu().numpy().astype(np.float32).copy()],
    }
