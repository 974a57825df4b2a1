"""``run_paper_suite``: play the paper's sweeps (resumable), draw them, write the report."""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from abc_env.agents.paper.plan import ALGORITHMS, SuiteConfig, SuitePlan
from abc_env.agents.paper.report import write_report
from abc_env.agents.paper.summary import Summary
from abc_env.evaluation import EvaluationResults, PolicyLike, RecordLog, evaluate, write_csv

__all__ = ["run_paper_suite"]


def run_paper_suite(
    policies: Mapping[str, PolicyLike],
    out: str | Path,
    config: SuiteConfig | None = None,
    *,
    workers: int = 1,
    backend: str = "local",
    address: str | None = None,
    tag: str = "",
    figures: bool = True,
    progress: bool = True,
) -> tuple[EvaluationResults, Path]:
    """Play the suite (resuming from ``out/suite_runs.jsonl``), draw it, write the report.

    Args:
        policies: ``{"ABC": ..., "DE": ..., "PSO": ...}`` instances or factories at
            equal budget.
        out: output directory.
        config: the sweeps (default :class:`SuiteConfig`).
        workers: local processes, or CPUs of a local Ray instance.
        backend: "local" or "ray".
        address: Ray cluster address.
        tag: configuration label stored in every record (e.g. the budget); runs from a
            different tag are not reused.
        figures: draw the figures (PDF and PNG, the ``viz`` extra) besides the report.
        progress: show a progress bar.

    Returns:
        The results and the path of ``report.md``.

    Raises:
        ValueError: when ``policies`` lacks one of :data:`ALGORITHMS`.
    """
    config = config or SuiteConfig()
    missing = [name for name in ALGORITHMS if name not in policies]
    if missing:
        raise ValueError(f"policies: the suite needs {list(ALGORITHMS)}, missing {missing}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan = SuitePlan.from_config(config)
    start = time.perf_counter()
    with RecordLog(out / "suite_runs.jsonl") as log:
        results = evaluate(
            {name: policies[name] for name in ALGORITHMS},
            plan.scenarios,
            runs=config.runs,
            seed=config.seed,
            workers=workers,
            backend=backend,
            address=address,
            done=log.records,
            on_record=log,
            progress=progress,
            tag=tag,
            only=plan.pairs,
        )
    played_seconds = time.perf_counter() - start
    write_csv(out / "suite_aggregates.csv", _rounded(results.aggregates()))
    write_csv(out / "suite_runs.csv", results.table())
    figure_paths = []
    if figures:
        from abc_env.agents.paper.figures import write_figures  # matplotlib: the viz extra

        figure_paths = write_figures(Summary(results), plan, out)
    report = write_report(results, config, out, played_seconds, figure_paths, plan=plan)
    return results, report


def _rounded(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows with floats rounded to 6 decimals (CSV for reading, not for re-computing)."""
    return [{k: (round(v, 6) if isinstance(v, float) else v) for k, v in r.items()} for r in rows]
