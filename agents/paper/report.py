"""``report.md``: the suite's numbers beside the paper's, one function per section.

Each section function returns its Markdown lines; :func:`write_report` joins them and
writes the file atomically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from abc_env.agents.paper.plan import ALGORITHMS, REFERENCE, RIVALS, SuiteConfig, SuitePlan
from abc_env.agents.paper.published import PAPER_E_RMS, PAPER_STEPS, PAPER_TRENDS
from abc_env.agents.paper.stats import (
    PATH_RESOLUTION,
    e_rms_against,
    paired_values,
    trend_text,
    wilcoxon_comparison,
)
from abc_env.agents.paper.summary import Summary, steps_of
from abc_env.evaluation import EvaluationResults
from abc_env.files import atomic_write_text

__all__ = ["write_report"]


def _md_row(*cells: object) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _ci(row: dict[str, Any], metric: str, digits: int = 1) -> str:
    mean, low, high = row[metric], row[f"{metric}_low"], row[f"{metric}_high"]
    if math.isnan(low):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def intro(summary: Summary, plan: SuitePlan, played_seconds: float) -> list[str]:
    """The title and what was played, with the caveats of comparing to the paper."""
    c = plan.config
    return [
        "# Paper suite: Bhattacharjee et al., NaBIC 2011, reproduced on our maps\n",
        f"{len(summary.results.records)} episodes, k = {c.runs} runs per setting (seeds "
        f"{c.seed}..{c.seed + c.runs - 1}, the same for every algorithm), speed "
        f"{c.speed:g} units/step unless swept; played in {played_seconds:.1f} s by this "
        "invocation (resumed runs are not re-timed). The paper's maps are not published: "
        "ours are the paper-style maps `paper_o2..paper_o10`, so compare trends, not exact "
        "values. Mean [95 % t-interval] over runs; a run in which not every robot arrived "
        "counts its full length in steps (a lower bound) and lowers the success rate.\n",
    ]


def headline(summary: Summary, plan: SuitePlan) -> list[str]:
    """Steps to goal on the final maps beside the paper's (Fig. 10-11)."""
    lines = [
        f"## Headline: steps to goal, {plan.config.final_robots} robots (paper Fig. 10-11)\n",
        "| map | obstacles | " + " | ".join(ALGORITHMS) + " | paper " + " / ".join(ALGORITHMS)
        + " |",
        "|---|---|" + "---|" * len(ALGORITHMS) + "---|",
    ]  # fmt: skip
    for map_name, label in plan.final_labels.items():
        cells = []
        for algorithm in ALGORITHMS:
            row = summary.row(algorithm, label)
            cells.append(f"{_ci(row, 'steps')} ({row['success_rate']:.0%} ok)")
        paper = PAPER_STEPS.get(map_name)
        paper_text = " / ".join(str(paper[a]) for a in ALGORITHMS) if paper else "-"
        lines.append(_md_row(map_name, summary.obstacles(label), *cells, paper_text))
    return [*lines, ""]


def e_rms(summary: Summary, plan: SuitePlan) -> list[str]:
    """E_rms of the rivals against ABC on ATPT and ATPD, beside the paper's (Fig. 7-8)."""
    c, labels = plan.config, plan.compare_labels
    atpt = {a: summary.values(a, labels, "atpt") for a in ALGORITHMS}
    atpd = {a: summary.values(a, labels, "atpd") for a in ALGORITHMS}
    e_atpt = e_rms_against(atpt, REFERENCE, RIVALS)
    e_atpd = e_rms_against(atpd, REFERENCE, RIVALS)
    rivals = [f"{rival} vs {REFERENCE}" for rival in RIVALS]
    lines = [
        f"## E_rms against {REFERENCE}, {list(c.robots)} robots, {c.compare_map} (Fig. 7-8)\n",
        "| | " + " | ".join(rivals) + " |",
        "|---|" + "---|" * len(RIVALS),
        _md_row("ours, ATPT (Fig. 7)", *(f"{e:.3f}" for e in e_atpt)),
        _md_row("ours, ATPD (Fig. 8)", *(f"{e:.3f}" for e in e_atpd)),
        _md_row("paper, ATPT", *(PAPER_E_RMS[rival][0] for rival in RIVALS)),
        _md_row("paper, second pair quoted", *(PAPER_E_RMS[rival][1] for rival in RIVALS)),
        "",
    ]
    if np.allclose(e_atpt, e_atpd):
        lines.append(
            "E_rms on ATPD equals E_rms on ATPT here: the ideal paths do not depend on the "
            "algorithm and no robot's APT falls below its ideal, so ATPD = ATPT - ideal.\n"
        )
    return lines


def atpt_table(summary: Summary, plan: SuitePlan) -> list[str]:
    """ATPT of every algorithm by robot count on the comparison map (Fig. 7's numbers)."""
    lines = [
        "ATPT (world units) by robots:\n",
        "| robots | " + " | ".join(ALGORITHMS) + " | ideal |",
        "|---|" + "---|" * (len(ALGORITHMS) + 1),
    ]
    for n, label in zip(plan.config.robots, plan.compare_labels, strict=True):
        rows = [summary.row(a, label) for a in ALGORITHMS]
        cells = [_ci(r, "atpt") for r in rows]
        lines.append(_md_row(n, *cells, f"{rows[0]['ideal_total']:.1f}"))
    return [*lines, ""]


_PAIRED_METRICS = (
    ("steps to goal", steps_of, 0.0),
    ("total path (world units)", lambda r: r["total_path"], PATH_RESOLUTION),
)
"""(name, per-run value, resolution) of each paired comparison."""


def wilcoxon(summary: Summary, plan: SuitePlan) -> list[str]:
    """Paired Wilcoxon tests of ABC against each rival in steps and total path."""
    labels = plan.paired_labels
    lines = [
        f"## Is {REFERENCE} better than {' and '.join(RIVALS)} at equal budget? "
        "(paired Wilcoxon signed-rank)\n",
        f"Pairs are (setting, seed) over {len(labels)} settings where all three played "
        f'({", ".join(labels)}); one-sided p for "{REFERENCE} smaller", two-sided p beside '
        f"it. Total paths are rounded to the nearest {PATH_RESOLUTION:g} world unit, the goal "
        "tolerance (smaller differences, such as float32 rounding of equal headings, are "
        "ties).\n",
        _md_row("metric", "rival", "pairs", f"{REFERENCE} wins / ties / losses",
                f"mean (median) {REFERENCE} - rival", f"p ({REFERENCE} smaller)",
                "p (two-sided)", "verdict"),
        "|---|---|---|---|---|---|---|---|",
    ]  # fmt: skip
    verdicts = []
    for metric, value, resolution in _PAIRED_METRICS:
        for rival in RIVALS:
            pair = paired_values(summary.results, labels, REFERENCE, rival, value)
            test = wilcoxon_comparison(*pair, resolution=resolution)
            verdicts.append(f"{metric}, vs {rival}: {test['verdict']}")
            lines.append(
                f"| {metric} | {rival} | {test['pairs']} | {test['wins']} / {test['ties']} / "
                f"{test['losses']} | {test['mean_difference']:.2f} "
                f"({test['median_difference']:.2f}) | {test['p_less']:.3g} | "
                f"{test['p_two_sided']:.3g} | {test['verdict']} |"
            )
    return [*lines, "", "Finding: " + "; ".join(verdicts) + ".\n"]


def trends(summary: Summary, plan: SuitePlan) -> list[str]:
    """Each figure's trend in our runs (Spearman) beside the paper's."""
    c, results, ref = plan.config, summary.results, REFERENCE
    speeds = [(ref, lab, v) for v, lab in zip(c.speeds, plan.speed_labels, strict=True)]
    robots = [(ref, lab, n) for n, lab in zip(c.robots, plan.robot_labels, strict=True)]
    grid = [
        (ref, label, n, count)
        for count, labels in plan.grid.items()
        for n, label in zip(c.robots, labels, strict=True)
    ]
    deviation = lambda r: r["path_deviation"]  # noqa: E731 - a one-line metric
    p = PAPER_TRENDS
    lines = [
        "## Trends beside the paper's figures\n",
        "| figure | what | paper's trend | ours |",
        "|---|---|---|---|",
        f"| 4 | {ref} steps to goal vs speed | {p['4']} | steps "
        + trend_text(results, speeds, steps_of) + " |",
        f"| 5 | {ref} uncovered distance (Σ_t UTD) vs robots | {p['5']} | "
        + trend_text(results, robots, lambda r: sum(r["utd"])) + " |",
        f"| 6a | {ref} path deviation vs robots | {p['6a']} | "
        + trend_text(results, [(a, lab, n) for a, lab, n, _ in grid], deviation) + " |",
        f"| 6b | {ref} path deviation vs obstacles | {p['6b']} | "
        + trend_text(results, [(a, lab, k) for a, lab, _, k in grid], deviation) + " |",
    ]  # fmt: skip
    for algorithm in ALGORITHMS:
        points = [(algorithm, lab, n) for n, lab in zip(c.robots, plan.compare_labels, strict=True)]
        lines.append(
            f"| 7 | {algorithm} total path vs robots | {p['7']} | "
            + trend_text(results, points, lambda r: r["total_path"])
            + " |"
        )
    return [*lines, *_rankings(summary, plan), ""]


def _rankings(summary: Summary, plan: SuitePlan) -> list[str]:
    """The trend table's ranking rows: ATPT, ATPD (Fig. 7-8) and AUTD area (Fig. 9)."""
    lines = []
    for figure, metric in (("7", "atpt"), ("8", "atpd")):
        means = {
            a: float(np.mean(summary.values(a, plan.compare_labels, metric))) for a in ALGORITHMS
        }
        ranking = sorted(ALGORITHMS, key=means.__getitem__)
        lines.append(
            f"| {figure} | {metric.upper()} ranking (mean over robot counts) | "
            f"{PAPER_TRENDS[figure + ' ranking']} | {' < '.join(ranking)} |"
        )
    area = {a: float(summary.results.autd(a, plan.compare_final).sum()) for a in ALGORITHMS}
    ranking = sorted(ALGORITHMS, key=area.__getitem__)
    lines.append(
        f"| 9 | AUTD area (Σ_t AUTD, {plan.config.final_robots} robots) | {PAPER_TRENDS['9']} | "
        + " < ".join(f"{a} {area[a]:.0f}" for a in ranking)
        + " |"
    )
    return lines


def every_setting(summary: Summary) -> list[str]:
    """One row per (algorithm, setting) with every aggregate."""
    header: tuple[str, ...] = (
        "algorithm", "setting", "obstacles", "robots", "speed", "success", "steps"
    )
    header += ("ATPT", "ATPD", "ideal", "contacts r/o/w", "ms/step", "evals/step")
    lines = ["## Every setting\n", _md_row(*header), "|---" * len(header) + "|"]
    for row in summary.rows:
        evaluations = row["evaluations_per_step"]
        lines.append(
            f"| {row['policy']} | {row['scenario']} | {row['n_obstacles']} | {row['n_robots']} | "
            f"{row['speed']:g} | {row['success_rate']:.0%} | {_ci(row, 'steps')} | "
            f"{_ci(row, 'atpt')} | {_ci(row, 'atpd')} | {row['ideal_total']:.1f} | "
            f"{row['contacts_robot']:.1f}/{row['contacts_obstacle']:.1f}/"
            f"{row['contacts_wall']:.1f} | "
            f"{row['plan_ms']:.1f} | {'-' if evaluations is None else f'{evaluations:.0f}'} |"
        )
    return [*lines, ""]


def planning_cost(summary: Summary) -> list[str]:
    """Mean planning time and objective evaluations per step of each algorithm."""
    lines = [
        "## Planning cost\n",
        "| algorithm | episodes | mean ms per step | objective evaluations per step |",
        "|---|---|---|---|",
    ]
    for algorithm in ALGORITHMS:
        records = summary.results.select(algorithm)
        evaluations = [
            r["evaluations_per_step"] for r in records if r["evaluations_per_step"] is not None
        ]
        plan_ms = np.mean([r["plan_ms_mean"] for r in records])
        used = np.mean(evaluations) if evaluations else float("nan")
        lines.append(_md_row(algorithm, len(records), f"{plan_ms:.1f}", f"{used:.0f}"))
    return [*lines, ""]


def figure_links(figure_paths: Sequence[Path]) -> list[str]:
    """Links to the PNG figures (nothing without figures)."""
    if not figure_paths:
        return []
    return ["## Figures\n", *(f"![{path.stem}]({path.name})" for path in figure_paths), ""]


def write_report(
    results: EvaluationResults,
    config: SuiteConfig,
    out: Path,
    played_seconds: float,
    figure_paths: Sequence[Path] = (),
    *,
    plan: SuitePlan | None = None,
) -> Path:
    """Write ``out/report.md`` (atomically): our numbers beside the paper's, and tests.

    Args:
        results: the suite's results.
        config: the sweeps played.
        out: output directory.
        played_seconds: wall time of playing (this invocation), seconds.
        figure_paths: PNG figures to link.
        plan: the labelled settings of ``config`` (built from it if not given).

    Returns:
        The report's path.
    """
    plan = plan or SuitePlan.from_config(config)
    summary = Summary(results)
    lines = [
        *intro(summary, plan, played_seconds),
        *headline(summary, plan),
        *e_rms(summary, plan),
        *atpt_table(summary, plan),
        *wilcoxon(summary, plan),
        *trends(summary, plan),
        *every_setting(summary),
        *planning_cost(summary),
        *figure_links(figure_paths),
    ]
    path = Path(out) / "report.md"
    atomic_write_text(path, "\n".join(lines))
    return path
