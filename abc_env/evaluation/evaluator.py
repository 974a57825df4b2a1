"""``evaluate``: every policy on every scenario for paired seeds, resumable, any runner."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from abc_env.evaluation.records import run_key
from abc_env.evaluation.results import EvaluationResults
from abc_env.evaluation.runners import Runner, make_runner
from abc_env.evaluation.tasks import (
    PolicyLike,
    RunTask,
    ScenariosLike,
    plan_tasks,
    resolve_scenarios,
)

__all__ = ["evaluate"]


def evaluate(
    policies: Mapping[str, PolicyLike],
    scenarios: ScenariosLike,
    runs: int = 10,
    seed: int = 0,
    workers: int = 1,
    *,
    backend: str = "local",
    address: str | None = None,
    done: Iterable[Mapping[str, Any]] = (),
    on_record: Callable[[dict[str, Any]], None] | None = None,
    progress: bool = False,
    tag: str | Mapping[str, str] = "",
    env_fn: Callable[..., Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    only: Iterable[tuple[str, str]] | None = None,
    runner: Runner | None = None,
) -> EvaluationResults:
    """Run every policy on every scenario for ``runs`` paired seeds.

    Args:
        policies: name -> a Policy instance (deep-copied per run) or a zero-argument
            factory returning one (a class, a ``functools.partial``...). With
            ``workers > 1`` or Ray they must pickle (module-level factories do).
        scenarios: built-in names, scenario files or :class:`Scenario` objects (labelled
            by their ``name``), or a mapping label -> any of those.
        runs: number of runs k per (policy, scenario).
        seed: run r is played with seed ``seed + r`` by every policy on every scenario.
        workers: local processes (1 plays in this process); with Ray, the CPUs of a
            local Ray instance.
        backend: "local" (processes) or "ray" (Ray tasks; ``pip install abc_env[ray]``).
        address: Ray cluster address (None starts a local Ray with ``workers`` CPUs).
        done: records already played (e.g. read back from a JSON-lines file); a task
            whose :func:`run_key` matches one is not played again.
        on_record: called in this process with each new record as soon as it finishes
            (e.g. to append it to a file); once per run, never with a partial record.
        progress: show a tqdm progress bar.
        tag: a label of the configuration stored in every record and part of its key;
            or policy name -> its own label.
        env_fn: ``env_fn(scenario, **env_kwargs)`` builds the environment (default
            :func:`abc_env.parallel_env`); must pickle for parallel runs.
        env_kwargs: keyword arguments for ``env_fn``.
        only: if given, play just these (policy name, scenario label) pairs instead of
            every combination (a sweep where not every policy plays every scenario).
        runner: plays the runs (see :mod:`abc_env.evaluation.runners`); default
            ``make_runner(backend, workers, address)``.

    Returns:
        The :class:`EvaluationResults` of every requested run, in the canonical order
        (policies, then scenarios, then runs, as given).

    Raises:
        ValueError: for an empty policy mapping, ``runs < 1``, ``workers < 1``, an
            unknown backend or unloadable scenarios.
        WorkerDied: when a worker process ends abruptly (the records of the runs
            finished before it were delivered to ``on_record``).
    """
    if not policies:
        raise ValueError("policies: need at least one policy")
    if runs < 1:
        raise ValueError(f"runs: must be >= 1, got {runs}")
    runner = runner or make_runner(backend, workers, address)
    resolved = resolve_scenarios(scenarios)
    tasks = plan_tasks(
        policies, resolved, runs, seed, tag=tag, env_fn=env_fn, env_kwargs=env_kwargs, only=only
    )
    slots = _Slots(tasks, done)
    with _progress_bar(len(tasks), len(tasks) - len(slots.todo), progress) as bar:

        def on_done(record: dict[str, Any]) -> None:
            if slots.fill(record):
                if on_record is not None:
                    on_record(record)
                bar.update(1)

        runner.run(slots.todo, on_done)
    return EvaluationResults(records=slots.records(), scenarios=resolved, policies=tuple(policies))


@contextmanager
def _progress_bar(total: int, initial: int, enabled: bool) -> Iterator[Any]:
    """A tqdm bar over the runs (hidden unless ``enabled``), closed on exit."""
    from tqdm.auto import tqdm

    bar = tqdm(
        total=total,
        initial=initial,
        desc="episodes",
        unit="ep",
        disable=not enabled,
        dynamic_ncols=True,
    )
    try:
        yield bar
    finally:
        bar.close()


class _Slots:
    """One slot per task, in the canonical order: its record once known, else None.

    Args:
        tasks: every requested run.
        done: records already played; those matching a task fill its slot (a copy).
    """

    def __init__(self, tasks: list[RunTask], done: Iterable[Mapping[str, Any]]) -> None:
        self._index = {task.key(): number for number, task in enumerate(tasks)}
        self._slots: list[dict[str, Any] | None] = [None] * len(tasks)
        for record in done:
            number = self._index.get(run_key(record))
            if number is not None:
                self._slots[number] = dict(record)
        self.todo = [task for task, slot in zip(tasks, self._slots, strict=True) if slot is None]
        """The tasks still to play."""

    def fill(self, record: dict[str, Any]) -> bool:
        """Keep a new record; False (and nothing kept) if its run already has one."""
        number = self._index[run_key(record)]
        if self._slots[number] is not None:
            return False  # a run delivered twice (never expected) is recorded once
        self._slots[number] = record
        return True

    def records(self) -> list[dict[str, Any]]:
        """The known records, in the canonical order."""
        return [slot for slot in self._slots if slot is not None]
