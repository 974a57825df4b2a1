"""Playing many runs: in this process, in local worker processes, or as Ray tasks.

Every runner has one method, ``run(tasks, on_record)``: it plays each task with
:func:`abc_env.evaluation.tasks.play_task` and calls ``on_record`` in this process with
each finished record, whole, in the order runs finish. A record is handed over only once
its run has finished, so a failure never leaves a partial record behind: the runs
finished before it are delivered, the others are not, and an evaluation resumed from the
delivered records plays exactly the missing ones.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from abc_env.evaluation.tasks import RunTask, play_task

__all__ = [
    "BACKENDS",
    "ProcessRunner",
    "RayRunner",
    "RecordSink",
    "Runner",
    "SequentialRunner",
    "WorkerDied",
    "make_runner",
]

BACKENDS: tuple[str, ...] = ("local", "ray")
"""The ``backend`` names :func:`make_runner` accepts."""

RecordSink = Callable[[dict[str, Any]], None]
"""Receives each finished run's record, in the calling process."""


class Runner(Protocol):
    """Plays tasks and hands each finished record to ``on_record``."""

    def run(self, tasks: Sequence[RunTask], on_record: RecordSink) -> None:
        """Play every task; call ``on_record`` with each record as its run finishes."""


class WorkerDied(RuntimeError):
    """A worker process ended abruptly (killed by a signal, ``os._exit``, out of memory)."""


class SequentialRunner:
    """Plays the tasks one after another in this process."""

    def run(self, tasks: Sequence[RunTask], on_record: RecordSink) -> None:
        """Play every task in order."""
        for task in tasks:
            on_record(play_task(task))


class ProcessRunner:
    """Plays the tasks in ``workers`` local processes (spawned: clean interpreters).

    Tasks (policies, factories, ``env_fn``) must pickle. An exception raised while
    playing a run is re-raised here as it was raised there; a worker that dies
    abruptly raises :class:`WorkerDied` naming the runs in flight. Either way the runs
    not started are cancelled and nothing is delivered for the unfinished ones.

    Args:
        workers: processes, >= 1.
    """

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise ValueError(f"workers: must be >= 1, got {workers}")
        self.workers = workers

    def run(self, tasks: Sequence[RunTask], on_record: RecordSink) -> None:
        """Play every task in the pool; deliver records as runs finish."""
        if self.workers <= 1 or len(tasks) <= 1:
            SequentialRunner().run(tasks, on_record)
            return
        # spawn: a clean interpreter per worker, safe with threaded libraries (torch).
        context = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(
            max_workers=min(self.workers, len(tasks)),
            mp_context=context,
            initializer=_leave_interrupts_to_the_parent,
        )
        waiting = iter(tasks)
        futures: dict[Future, RunTask] = {}
        pending: set[Future] = set()

        def top_up() -> None:  # a few runs queued per worker, not all of them at once
            while len(pending) < _QUEUED_PER_WORKER * self.workers:
                task = next(waiting, None)
                if task is None:
                    return
                future = pool.submit(play_task, task)
                futures[future] = task
                pending.add(future)

        try:
            top_up()
            delivered = 0
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                # Deliver every run that did finish before reporting a failure.
                failed = [f for f in finished if f.exception() is not None]
                for future in finished:
                    if future.exception() is None:
                        on_record(future.result())
                        delivered += 1
                if failed:
                    raise _failure(failed, futures, delivered)
                top_up()
        except KeyboardInterrupt:
            # Ctrl-C: the runs in flight are dropped whole (never half recorded).
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


_QUEUED_PER_WORKER = 2
"""Runs submitted ahead per worker process."""


def _leave_interrupts_to_the_parent() -> None:
    """A worker ignores Ctrl-C: the parent stops the pool (no traceback per worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _failure(failed: list[Future], futures: dict[Future, RunTask], delivered: int) -> BaseException:
    """The exception to raise for failed futures (the first one's, or :class:`WorkerDied`)."""
    error = failed[0].exception()
    if error is not None and not isinstance(error, BrokenProcessPool):
        return error
    lost = sorted((futures[f] for f in failed), key=lambda t: t.key())
    died = WorkerDied(
        f"a worker process died abruptly (killed by a signal, os._exit or out of memory) "
        f"while playing one of {len(lost)} unfinished runs, e.g. {lost[0].describe()}; "
        f"{delivered} finished runs were delivered whole, nothing of the unfinished ones "
        "was recorded: evaluate again with the delivered records as `done` to resume (if "
        "every worker dies at once from a script, guard the script's call with "
        '`if __name__ == "__main__":`: worker processes import the main module)'
    )
    died.__cause__ = error
    return died


class RayRunner:
    """Plays the tasks as Ray tasks of one CPU each (``pip install 'abc_env[ray]'``).

    Args:
        workers: CPUs of the local Ray instance started when ``address`` is None.
        address: a Ray cluster address, or None for a local instance.
    """

    def __init__(self, workers: int = 1, address: str | None = None) -> None:
        self.workers = workers
        self.address = address

    def run(self, tasks: Sequence[RunTask], on_record: RecordSink) -> None:
        """Submit every task; deliver records as they finish."""
        try:
            import ray
        except ImportError as error:  # pragma: no cover - depends on the installation
            raise RuntimeError(
                "backend 'ray' needs Ray: pip install 'abc_env[ray]' (or 'ray[default]')"
            ) from error
        started = not ray.is_initialized()
        if started:
            self._init(ray)
        try:
            remote = ray.remote(num_cpus=1)(play_task)
            pending = [remote.remote(task) for task in tasks]
            while pending:
                finished, pending = ray.wait(pending, num_returns=1)
                for ref in finished:
                    on_record(ray.get(ref))
        finally:
            if started:
                ray.shutdown()

    def _init(self, ray: Any) -> None:
        if self.address is not None:
            ray.init(address=self.address, log_to_driver=False)
            return
        # Local workers import what this process imports (as spawned processes do).
        path = os.pathsep.join(p for p in sys.path if p)
        ray.init(
            num_cpus=max(1, self.workers),
            include_dashboard=False,
            log_to_driver=False,
            runtime_env={"env_vars": {"PYTHONPATH": path}},
        )


def make_runner(backend: str = "local", workers: int = 1, address: str | None = None) -> Runner:
    """The runner of a backend: "local" (this process, or ``workers`` processes) or "ray".

    Raises:
        ValueError: for ``workers < 1`` or an unknown backend.
    """
    if workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected 'local' or 'ray', got {backend!r}")
    if backend == "ray":
        return RayRunner(workers, address)
    return ProcessRunner(workers) if workers > 1 else SequentialRunner()
