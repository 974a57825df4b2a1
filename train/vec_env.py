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
* ``infos[i]["slot_acted"]`` is False for it; :mod:`train.masking` drops such entries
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
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import (
    CloudpickleWrapper,
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from abc_env.agents.rl import EgocentricFeatures, offsets_to_headings
from abc_env.scenario import Scenario

__all__ = ["EnvFactory", "ProximityShaping", "SlotVecEnv"]

ScenarioSampler = Callable[[np.random.Generator, float], Scenario]


@dataclass(frozen=True)
class EnvFactory:
    """Builds the PettingZoo parallel env for one episode's scenario (picklable).

    Attributes:
        env_kwargs: keyword arguments of ``abc_env.parallel_env`` besides ``scenario``
            (e.g. ``lidar_rays``, ``k_nearest``).
    """

    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def __call__(self, scenario: Scenario) -> Any:
        """Return ``abc_env.parallel_env(scenario=scenario, **env_kwargs)``."""
        import abc_env

        return abc_env.parallel_env(scenario=scenario, **self.env_kwargs)


@dataclass(frozen=True)
class ProximityShaping:
    """A training-only penalty for coming close to another robot (moving or parked).

    The env penalizes a contact only once it happens, and a robot usually cannot turn
    away within one step of it; this term warns earlier. After each step a robot whose
    nearest other robot is at centre distance ``d`` loses
    ``weight * clip((2a + margin - d) / margin, 0, 1)``: nothing beyond ``margin`` of
    clearance, ``weight`` at contact. It is added to the slot's reward (and to the
    episode return) only; the env and the evaluation never see it.

    Attributes:
        weight: penalty at contact; 0 turns the shaping off.
        margin: clearance at which the penalty starts, world units.
    """

    weight: float = 0.0
    margin: float = 12.0

    def __call__(self, view: Any, rows: np.ndarray) -> np.ndarray:
        """(len(rows),) penalties (>= 0) for the robots at ``rows`` of ``view``."""
        if self.weight == 0.0 or view.n_robots < 2:
            return np.zeros(len(rows))
        positions = np.asarray(view.positions, dtype=np.float64)
        gaps = np.linalg.norm(positions[rows, None, :] - positions[None, :, :], axis=-1)
        gaps[np.arange(len(rows)), rows] = np.inf
        closest = gaps.min(axis=1)
        reach = 2.0 * view.radius + self.margin
        return self.weight * np.clip((reach - closest) / self.margin, 0.0, 1.0)


class _WorldCopy:
    """One world and its ``max_robots`` slots; lives in a worker process."""

    def __init__(
        self,
        sampler: ScenarioSampler,
        make_env: Callable[[Scenario], Any],
        features: EgocentricFeatures,
        max_robots: int,
        shaping: ProximityShaping,
    ) -> None:
        self.sampler = sampler
        self.make_env = make_env
        self.features = features
        self.shaping = shaping
        self.max_robots = max_robots
        self.render_mode = None
        self.progress = 0.0
        self.rng: np.random.Generator | None = None
        self.env: Any = None
        self.scenario: Scenario | None = None
        self.agents: list[str | None] = [None] * max_robots
        self.live = np.zeros(max_robots, dtype=bool)
        self.raw_obs = np.zeros((max_robots, features.raw_dim), dtype=np.float32)
        self.bearings = np.zeros(max_robots)  # of raw_obs, kept by _features()
        self.ep_return = np.zeros(max_robots)
        self.ep_length = np.zeros(max_robots, dtype=np.int64)
        self.ep_start = time.perf_counter()

    def reset(self, seed: int | None, options: dict | None) -> tuple[np.ndarray, list[dict]]:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        elif self.rng is None:
            self.rng = np.random.default_rng()
        return self._new_episode(options or None)

    def _new_episode(self, options: dict | None = None) -> tuple[np.ndarray, list[dict]]:
        assert self.rng is not None
        scenario = self.sampler(self.rng, self.progress)
        if scenario.n_robots > self.max_robots:
            raise ValueError(
                f"SlotVecEnv: scenario {scenario.name} has {scenario.n_robots} robots, "
                f"more than max_robots={self.max_robots}"
            )
        if self.env is not None:
            self.env.close()
        self.scenario = scenario
        self.env = self.make_env(scenario)
        obs, _ = self.env.reset(seed=int(self.rng.integers(2**31)), options=options)
        names = list(self.env.possible_agents)
        self.agents = names + [None] * (self.max_robots - len(names))
        self.live[:] = False
        self.raw_obs[:] = 0.0
        for j, name in enumerate(names):
            if name in obs:
                self.live[j] = True
                self.raw_obs[j] = obs[name]
        self.ep_return[:] = 0.0
        self.ep_length[:] = 0
        self.ep_start = time.perf_counter()
        infos = [{"slot_live": bool(live)} for live in self.live]
        return self._features(), infos

    def _features(self, slot: int | None = None) -> np.ndarray:
        """Goal-frame features of every slot's last observation (zeros for empty slots)."""
        raw = self.raw_obs if slot is None else self.raw_obs[slot : slot + 1]
        features, bearings = self.features(raw)
        if slot is None:  # step() turns the next actions with them: no second transform
            self.bearings = bearings
        empty = ~raw.any(axis=1)
        features[empty] = 0.0
        return features if slot is None else features[0]

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        m = self.max_robots
        slots = np.flatnonzero(self.live)
        names = [self.agents[j] for j in slots]
        headings = offsets_to_headings(actions[slots, 0], self.bearings[slots])
        obs, rewards, terminations, truncations, env_infos = self.env.step(
            {name: headings[i : i + 1] for i, name in enumerate(names)}
        )
        slot_rewards = np.zeros(m, dtype=np.float32)
        dones = np.ones(m, dtype=bool)
        infos: list[dict[str, Any]] = [{"slot_acted": False} for _ in range(m)]
        unwrapped = self.env.unwrapped
        penalties = self.shaping(
            unwrapped.world_view(), np.array([unwrapped.agent_index(n) for n in names])
        )
        for j, name, penalty in zip(slots.tolist(), names, penalties, strict=True):
            reward = float(rewards[name]) - float(penalty)
            slot_rewards[j] = reward
            self.ep_return[j] += reward
            self.ep_length[j] += 1
            if name in obs:
                self.raw_obs[j] = obs[name]
            info = infos[j]
            info["slot_acted"] = True
            terminated, truncated = bool(terminations[name]), bool(truncations[name])
            if not (terminated or truncated):
                dones[j] = False
                continue
            self.live[j] = False
            robot_info = env_infos.get(name, {})
            info["terminal_observation"] = self._features(j)
            info["TimeLimit.truncated"] = truncated and not terminated
            info["is_success"] = bool(robot_info.get("arrived", terminated))
            info["episode"] = {
                "r": float(self.ep_return[j]),
                "l": int(self.ep_length[j]),
                "t": round(time.perf_counter() - self.ep_start, 6),
            }
            info["contacts"] = self._robot_contacts(self.env.unwrapped.agent_index(name))
            info["n_robots"] = len(self.env.possible_agents)
        if not self.env.agents:
            new_obs, reset_infos = self._new_episode()
            for info, reset_info in zip(infos, reset_infos, strict=True):
                info["slot_live"] = reset_info["slot_live"]
            return new_obs, slot_rewards, dones, infos
        for j, info in enumerate(infos):
            info["slot_live"] = bool(self.live[j])
        return self._features(), slot_rewards, dones, infos

    def _robot_contacts(self, index: int) -> int:
        contacts = getattr(self.env.unwrapped, "contacts", None)
        if not contacts:
            return 0
        return int(sum(int(np.asarray(counts)[index]) for counts in contacts.values()))

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None

    def get(self, name: str) -> Any:
        if name in ("render_mode", "progress", "scenario", "max_robots"):
            return getattr(self, name)
        return getattr(self.env, name)


def _serve(copies: list[_WorldCopy], command: str, data: Any) -> Any:
    """Run one command on a worker's copies (shared by in-process and subprocess)."""
    if command == "step":
        return [copy.step(actions) for copy, actions in zip(copies, data, strict=True)]
    if command == "reset":
        pairs = zip(copies, data, strict=True)
        return [copy.reset(seed, options) for copy, (seed, options) in pairs]
    if command == "progress":
        for copy in copies:
            copy.progress = float(data)
        return None
    if command == "get_attr":
        name, which = data
        return [copies[k].get(name) for k in which]
    if command == "set_attr":
        name, value, which = data
        for k in which:
            setattr(copies[k].env, name, value)
        return None
    if command == "env_method":
        name, args, kwargs, which = data
        return [getattr(copies[k].env, name)(*args, **kwargs) for k in which]
    if command == "close":
        for copy in copies:
            copy.close()
        return None
    raise NotImplementedError(f"SlotVecEnv worker: unknown command {command!r}")


def _worker_main(remote: Any, parent_remote: Any, build: CloudpickleWrapper) -> None:
    parent_remote.close()
    copies: list[_WorldCopy] = build.var
    while True:
        try:
            command, data = remote.recv()
        except (EOFError, KeyboardInterrupt):
            break
        try:
            result = _serve(copies, command, data)
        except Exception as error:  # the parent re-raises it with the worker's traceback
            import traceback

            remote.send(("error", f"{error!r}\n{traceback.format_exc()}"))
            continue
        remote.send(("ok", result))
        if command == "close":
            remote.close()
            break


class _LocalWorker:
    """The worker interface for copies that live in this process."""

    def __init__(self, copies: list[_WorldCopy]) -> None:
        self.copies = copies
        self._result: Any = None

    def send(self, command: str, data: Any) -> None:
        self._result = _serve(self.copies, command, data)

    def recv(self) -> Any:
        return self._result

    def join(self) -> None:
        """Nothing to wait for."""


class _RemoteWorker:
    """The worker interface for copies in a subprocess."""

    def __init__(self, context: Any, copies: list[_WorldCopy]) -> None:
        self.remote, worker_remote = context.Pipe()
        payload = CloudpickleWrapper(copies)
        self.process = context.Process(
            target=_worker_main, args=(worker_remote, self.remote, payload), daemon=True
        )
        self.process.start()
        worker_remote.close()

    def send(self, command: str, data: Any) -> None:
        self.remote.send((command, data))

    def recv(self) -> Any:
        status, result = self.remote.recv()
        if status == "error":
            raise RuntimeError(f"SlotVecEnv worker failed: {result}")
        return result

    def join(self) -> None:
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.terminate()


class SlotVecEnv(VecEnv):
    """The multi-robot env as an SB3 VecEnv: ``n_copies * max_robots`` robot slots.

    See the module docstring for the design. Slot ``c * max_robots + j`` is robot ``j``
    of world copy ``c``.

    Args:
        sampler: ``sampler(rng, progress) -> Scenario`` drawing each episode's scenario
            (:mod:`train.curriculum`); must be picklable when ``n_workers > 0``.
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
            _WorldCopy(sampler, make_env, features, max_robots, shaping) for _ in range(n_copies)
        ]
        n_chunks = min(n_workers, n_copies) if n_workers else 1
        bounds = np.linspace(0, n_copies, n_chunks + 1).round().astype(int)
        self._chunks = [list(range(lo, hi)) for lo, hi in itertools.pairwise(bounds)]
        if n_workers == 0:
            self._workers: list[Any] = [_LocalWorker(copies)]
        else:
            if start_method is None:
                methods = mp.get_all_start_methods()
                start_method = "forkserver" if "forkserver" in methods else "spawn"
            context = mp.get_context(start_method)
            self._workers = [
                _RemoteWorker(context, [copies[k] for k in chunk]) for chunk in self._chunks
            ]
        self._closed = False
        observation_space = spaces.Box(-np.inf, np.inf, (features.dim,), dtype=np.float32)
        action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        super().__init__(n_copies * max_robots, observation_space, action_space)

    # -- helpers ----------------------------------------------------------------------
    def _broadcast(self, command: str, per_copy: Sequence[Any] | None = None,
                   common: Any = None) -> list[Any]:  # fmt: skip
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

    def _per_copy_call(self, command: str, make_data: Callable[[list[int]], Any],
                       indices: VecEnvIndices) -> list[Any]:  # fmt: skip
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

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:  # fmt: skip
        """Call a method of each selected slot's current env."""
        return self._per_copy_call(
            "env_method", lambda local: (method_name, method_args, method_kwargs, local), indices
        )

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """The slots are not gymnasium envs, so nothing is wrapped."""
        return [False] * len(self._get_indices(indices))
