"""SlotVecEnv: the PettingZoo parallel env as a stable-baselines3 VecEnv, one slot per robot.

Why not SuperSuit. ``pettingzoo_env_to_vec_env_v1`` + ``black_death_v3`` never ends an
episode that ends by truncation and never sets ``TimeLimit.truncated``, so PPO cannot
bootstrap a robot cut off at ``max_steps``; it also feeds the learner the zero
observations of dead agents as if they were real transitions, and it needs every episode
to have the same agents. This adapter is written directly on
:class:`stable_baselines3.common.vec_env.VecEnv` instead.

Layout. The VecEnv holds ``n_copies`` independent worlds, each with ``max_robots``
slots, so ``num_envs = n_copies * max_robots`` is fixed while every episode may draw a
new scenario with any robot count up to ``max_robots`` (the curriculum varies 2 to 10).
Slot ``j`` of a copy drives ``robot_j`` of that copy's current episode; copies are
spread over ``n_workers`` subprocesses (0: in this process), each stepping its copies in
turn, so one pipe round trip serves many robots. Every robot runs the same policy on its
own observation (parameter sharing).

Slots without a robot. A slot is *live* while its robot moves. It is *idle* when its copy
has fewer robots than slots, and after its robot arrives (the robot parks and leaves
``env.agents``) until its copy's episode ends. SB3's rollout buffer stores every slot at
every step and cannot mask, so an idle slot is made harmless in three ways:

* it emits ``done=True`` on every step with reward 0 and no ``"episode"`` entry, so no
  value is bootstrapped across it and no real transition's advantage reaches into it;
  were it trained on, it would teach ``V(parked) = 0``, which is even true;
* ``infos[i]["slot_acted"]`` is False for it; :mod:`abc_env.train.sb3.masking` drops such entries
  from PPO's minibatches and from the VecNormalize statistics, so the learner sees
  exactly the real transitions;
* its observation is the robot's last one (or zeros), never a made-up state.

The alternative, resetting a slot onto a new robot the moment its robot arrives, is not
possible without resetting the whole world (robots of one world must step together), and
ending a world at its first arrival would change the task.

Episode ends. A robot's arrival is ``done=True`` with ``TimeLimit.truncated=False``; a
robot still moving at ``max_steps`` is ``done=True`` with ``TimeLimit.truncated=True``;
both carry ``terminal_observation``, ``"episode"`` ({"r", "l", "t"}, as Monitor writes it)
and ``"is_success"``, so SB3's ``ep_info_buffer`` and success rate work. When no robot
of a copy is left moving, the copy draws its next scenario and every slot of it returns
the new episode's first observation (all those slots report ``done=True`` that step).

Seeding. ``VecEnv.seed(s)`` gives slot ``i`` the seed ``s + i`` as usual; a copy takes
the seed of its first slot at the next :meth:`reset` and derives every scenario and
``env.reset`` seed of all its later episodes from it, so a seeded VecEnv replays exactly.

Actions. A slot's action is the goal-relative offset ``a`` in [-1, 1] of
:func:`agents.rl.offsets_to_headings` (the shared transform RLPolicy uses), turned into
the env's absolute heading from the copy's ``world_view()`` before stepping.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing as mp
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from abc_env.agents.rl.policy import EgocentricFeatures
from abc_env.scenarios.scenario import Scenario
from abc_env.train.envs.workers import LocalWorker, RemoteWorker
from abc_env.train.envs.world_copy import EnvFactory, ProximityShaping, ScenarioSampler, WorldCopy

__all__ = ["EnvFactory", "ProximityShaping", "ScenarioSampler", "SlotVecEnv"]


class SlotVecEnv(VecEnv):
    """The multi-robot env as an SB3 VecEnv: ``n_copies * max_robots`` robot slots.

    See the module docstring for the design. Slot ``c * max_robots + j`` is robot ``j``
    of world copy ``c``.

    Args:
        sampler: ``sampler(rng, progress) -> Scenario`` drawing each episode's scenario
            (:mod:`abc_env.train.envs.curriculum`); must be picklable when ``n_workers > 0``.
        n_copies: worlds stepped side by side.
        max_robots: slots per world; every drawn scenario must have at most this many.
        n_workers: subprocesses the copies are spread over; 0 steps them in this process.
        make_env: ``make_env(scenario) -> pettingzoo.ParallelEnv``; default
            :class:`EnvFactory` with ``env_kwargs``.
        env_kwargs: keyword arguments for ``abc_env.parallel_env`` (ignored with
            ``make_env``).
        features: the observation transform; default: the goal-frame features for the
            ``lidar_rays`` and ``k_nearest`` in ``env_kwargs`` (env defaults 16 and 4).
        shaping: training-only reward shaping added to the env's reward (default off).
        start_method: multiprocessing start method; default ``forkserver`` where
            available, else ``spawn`` (as SB3's SubprocVecEnv).

    Observation space: ``Box(-inf, inf, (features.dim,), float32)``, a robot's goal-frame
    features (:class:`agents.rl.EgocentricFeatures`). Action space:
    ``Box(-1, 1, (1,), float32)``, the goal-relative heading offset.
    """

    def __init__(
        self,
        sampler: ScenarioSampler,
        *,
        n_copies: int = 4,
        max_robots: int = 10,
        n_workers: int = 0,
        make_env: Callable[[Scenario], Any] | None = None,
        env_kwargs: dict[str, Any] | None = None,
        features: EgocentricFeatures | None = None,
        shaping: ProximityShaping | None = None,
        start_method: str | None = None,
    ) -> None:
        if n_copies < 1 or max_robots < 1 or n_workers < 0:
            raise ValueError(
                f"SlotVecEnv: need n_copies >= 1, max_robots >= 1, n_workers >= 0; got "
                f"{n_copies}, {max_robots}, {n_workers}"
            )
        env_kwargs = dict(env_kwargs or {})
        make_env = make_env if make_env is not None else EnvFactory(env_kwargs)
        if features is None:
            features = EgocentricFeatures(
                env_kwargs.get("lidar_rays", 16), env_kwargs.get("k_nearest", 4)
            )
        probe_env = make_env(sampler(np.random.default_rng(0), 0.0))
        raw_space = probe_env.observation_space(probe_env.possible_agents[0])
        probe_env.close()
        if not isinstance(raw_space, spaces.Box) or raw_space.shape != (features.raw_dim,):
            raise ValueError(
                f"SlotVecEnv: the env observes {raw_space}, the features expect "
                f"({features.raw_dim},) for {features}"
            )
        self.features = features
        self.n_copies = n_copies
        self.max_robots = max_robots
        shaping = shaping if shaping is not None else ProximityShaping()
        copies = [
            WorldCopy(sampler, make_env, features, max_robots, shaping) for _ in range(n_copies)
        ]
        n_chunks = min(n_workers, n_copies) if n_workers else 1
        bounds = np.linspace(0, n_copies, n_chunks + 1).round().astype(int)
        self._chunks = [list(range(lo, hi)) for lo, hi in itertools.pairwise(bounds)]
        if n_workers == 0:
            self._workers: list[Any] = [LocalWorker(copies)]
        else:
            if start_method is None:
                methods = mp.get_all_start_methods()
                start_method = "forkserver" if "forkserver" in methods else "spawn"
            context = mp.get_context(start_method)
            self._workers = [
                RemoteWorker(context, [copies[k] for k in chunk]) for chunk in self._chunks
            ]
        self._closed = False
        observation_space = spaces.Box(-np.inf, np.inf, (features.dim,), dtype=np.float32)
        action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        super().__init__(n_copies * max_robots, observation_space, action_space)

    # -- helpers ----------------------------------------------------------------------
    def _broadcast(
        self, command: str, per_copy: Sequence[Any] | None = None, common: Any = None
    ) -> list[Any]:
        """Send a command to every worker; returns the per-copy results in copy order."""
        for worker, chunk in zip(self._workers, self._chunks, strict=True):
            worker.send(command, [per_copy[k] for k in chunk] if per_copy is not None else common)
        results: list[Any] = []
        for worker in self._workers:
            result = worker.recv()
            if isinstance(result, list):
                results.extend(result)
        return results

    def _copies_of(self, indices: VecEnvIndices) -> list[int]:
        return [i // self.max_robots for i in self._get_indices(indices)]

    def _get_indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def _per_copy_call(
        self, command: str, make_data: Callable[[list[int]], Any], indices: VecEnvIndices
    ) -> list[Any]:
        """Run a copy-indexed command and return one result per requested slot."""
        copies = self._copies_of(indices)
        wanted = sorted(set(copies))
        values: dict[int, Any] = {}
        for worker, chunk in zip(self._workers, self._chunks, strict=True):
            local = [k for k in wanted if k in chunk]
            if not local:
                continue
            worker.send(command, make_data([chunk.index(k) for k in local]))
            result = worker.recv()
            if result is not None:
                values.update(zip(local, result, strict=True))
        return [values.get(k) for k in copies]

    # -- VecEnv API -------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        """Reset every copy (with the seeds/options set since the last reset)."""
        m = self.max_robots
        data = [(self._seeds[c * m], self._options[c * m]) for c in range(self.n_copies)]
        results = self._broadcast("reset", per_copy=data)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [info for _, infos in results for info in infos]
        return np.concatenate([obs for obs, _ in results]).astype(np.float32)

    def step_async(self, actions: np.ndarray) -> None:
        """Send every slot's action (``(num_envs, 1)`` offsets) to the workers."""
        actions = np.asarray(actions, dtype=np.float32).reshape(self.n_copies, self.max_robots, 1)
        for worker, chunk in zip(self._workers, self._chunks, strict=True):
            worker.send("step", [actions[k] for k in chunk])

    def step_wait(self) -> VecEnvStepReturn:
        """Collect ``(obs (N, features.dim), rewards (N,), dones (N,), infos)``."""
        results = [step for worker in self._workers for step in worker.recv()]
        obs = np.concatenate([r[0] for r in results]).astype(np.float32)
        rewards = np.concatenate([r[1] for r in results]).astype(np.float32)
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        return obs, rewards, dones, infos

    def set_progress(self, progress: float) -> None:
        """Tell the scenario samplers how far training is, in [0, 1]."""
        for worker in self._workers:
            worker.send("progress", float(progress))
        for worker in self._workers:
            worker.recv()

    def close(self) -> None:
        """Close the envs and stop the workers."""
        if self._closed:
            return
        for worker in self._workers:
            worker.send("close", None)
        for worker in self._workers:
            with contextlib.suppress(EOFError, OSError):
                worker.recv()
            worker.join()
        self._closed = True

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """An attribute of each slot's current env (``render_mode``, ``scenario``, ...)."""
        return self._per_copy_call("get_attr", lambda local: (attr_name, local), indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute on each selected slot's current env."""
        self._per_copy_call("set_attr", lambda local: (attr_name, value, local), indices)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call a method of each selected slot's current env."""
        return self._per_copy_call(
            "env_method", lambda local: (method_name, method_args, method_kwargs, local), indices
        )

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """The slots are not gymnasium envs, so nothing is wrapped."""
        return [False] * len(self._get_indices(indices))
