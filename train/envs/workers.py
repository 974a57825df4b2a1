"""Where the SlotVecEnv's world copies step: in this process or in worker subprocesses.

A worker holds several :class:`abc_env.train.envs.world_copy.WorldCopy` objects and serves one
command at a time for all of them (``reset``, ``step``, ``get``, ...), so one pipe round
trip serves many robots. :class:`LocalWorker` and :class:`RemoteWorker` share that
``send``/``recv``/``join`` interface.
"""

from __future__ import annotations

import signal
from typing import Any

from stable_baselines3.common.vec_env.base_vec_env import (
    CloudpickleWrapper,
)

from abc_env.train.envs.world_copy import WorldCopy

__all__ = ["LocalWorker", "RemoteWorker"]


def _serve(copies: list[WorldCopy], command: str, data: Any) -> Any:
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
    # Ctrl-C is the trainer's: it saves a checkpoint through these workers, then closes them.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    copies: list[WorldCopy] = build.var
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


class LocalWorker:
    """The worker interface for copies that live in this process."""

    def __init__(self, copies: list[WorldCopy]) -> None:
        self.copies = copies
        self._result: Any = None

    def send(self, command: str, data: Any) -> None:
        """Serve ``command`` for every copy now; :meth:`recv` returns the result."""
        self._result = _serve(self.copies, command, data)

    def recv(self) -> Any:
        """The result of the last command, one entry per copy."""
        return self._result

    def join(self) -> None:
        """Nothing to wait for."""


class RemoteWorker:
    """The worker interface for copies in a subprocess."""

    def __init__(self, context: Any, copies: list[WorldCopy]) -> None:
        self.remote, worker_remote = context.Pipe()
        payload = CloudpickleWrapper(copies)
        self.process = context.Process(
            target=_worker_main, args=(worker_remote, self.remote, payload), daemon=True
        )
        self.process.start()
        worker_remote.close()

    def send(self, command: str, data: Any) -> None:
        """Send ``command`` to the subprocess; :meth:`recv` waits for its result."""
        self.remote.send((command, data))

    def recv(self) -> Any:
        """The subprocess's result; RuntimeError with its traceback if it failed."""
        status, result = self.remote.recv()
        if status == "error":
            raise RuntimeError(f"SlotVecEnv worker failed: {result}")
        return result

    def join(self) -> None:
        """Wait up to 10 s for the subprocess to end, then terminate it."""
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.terminate()
