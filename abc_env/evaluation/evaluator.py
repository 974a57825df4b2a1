"""``evaluate``: every policy on every scenario for paired seeds, resumable, any runner."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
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
    tag: str = "",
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
        tag: a label of the configuration stored in every record and part of its key.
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
    slots = _restore(tasks, done)
    index = {task.key(): number for number, task in enumerate(tasks)}
    todo = [task for task, slot in zip(tasks, slots, strict=True) if slot is None]

    from tqdm.auto import tqdm

    bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc="episodes", unit="ep",
               disable=not progress, dynamic_ncols=True)  # fmt: skip

    def on_done(record: dict[str, Any]) -> None:
        number = index[run_key(record)]
        if slots[number] is not None:
            return  # a run delivered twice (never expected) is recorded once
        slots[number] = record
        if on_record is not None:
            on_record(record)
        bar.update(1)

    try:
        runner.run(todo, on_done)
    finally:
        bar.close()
    return EvaluationResults(
        records=[slot for slot in slots if slot is not None],
        scenarios=resolved,
        policies=tuple(policies),
    )


def _restore(
    tasks: list[RunTask], done: Iterable[Mapping[str, Any]]
) -> list[dict[str, Any] | None]:
    """One slot per task: the matching record of ``done`` (a copy), or None to play."""
    wanted = {task.key(): number for number, task in enumerate(tasks)}
    slots: list[dict[str, Any] | None] = [None] * len(tasks)
    for record in done:
        number = wanted.get(run_key(record))
        if number is not None:
            slots[number] = dict(record)
    return slots
