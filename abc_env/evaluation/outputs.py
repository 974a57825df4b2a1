"""What an evaluation shows: the on-screen table and the figures of its results.

Agent-agnostic like the rest of :mod:`abc_env.evaluation`; the figures are drawn by
:mod:`abc_env.render` (imported when called, so a core install without matplotlib can
still print the table).
"""

from __future__ import annotations

import sys
from pathlib import Path

from abc_env.evaluation.results import EvaluationResults

__all__ = ["format_table", "write_figures"]


def format_table(results: EvaluationResults) -> str:
    """The on-screen table, one row per (agent, scenario).

    Columns: success, steps (mean and 95% half-interval), ATPT, ATPD (over the finished
    runs; ``-`` when none finished), contacts per episode and planning ms per step.
    """
    header = ("agent", "scenario", "success", "steps", "ATPT", "ATPD", "contacts", "ms/step")
    rows = [header]
    for row in results.aggregates():
        contacts = row["contacts_robot"] + row["contacts_obstacle"] + row["contacts_wall"]
        half = (row["steps_high"] - row["steps_low"]) / 2
        steps = f"{row['steps']:.1f}" + ("" if half != half else f" ± {half:.1f}")
        rows.append(
            (
                row["policy"],
                row["scenario"],
                f"{row['success_rate']:.0%}",
                steps,
                f"{row['atpt']:.1f}",
                "-" if row["atpd"] is None else f"{row['atpd']:.1f}",
                f"{contacts:.1f}",
                f"{row['plan_ms']:.1f}",
            )
        )
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(header))]
    lines = [
        "  ".join(
            str(c).rjust(w) if i > 1 else str(c).ljust(w)
            for i, (c, w) in enumerate(zip(r, widths, strict=True))
        )
        for r in rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def write_figures(
    results: EvaluationResults, out: Path, *, gifs: bool = True, progress: bool = False
) -> list[Path]:
    """Write each scenario's figures atomically into ``out``.

    Per scenario: the map with run 0 of every agent (Fig. 10-11), AUTD against steps
    (Fig. 9) and, with ``gifs``, one GIF per agent. ``progress`` prints a line per
    scenario to stderr.

    Needs the ``viz`` extra (matplotlib, pillow): raises ImportError without it.

    Returns:
        The written paths.
    """
    from abc_env.render import figures

    written = []
    for index, (label, scenario) in enumerate(results.scenarios.items()):
        if progress:
            print(f"figures: {label} ({index + 1}/{len(results.scenarios)})", file=sys.stderr)
        panels = {}
        curves = {}
        for agent in results.policies:
            records = results.select(agent, label)
            if not records:
                continue
            first = records[0]
            if first["steps"] is not None:
                subtitle = f"{first['steps']} steps"
            else:
                subtitle = f"{first['n_arrived']}/{first['n_robots']} arrived"
            panels[agent] = (results.trajectories(agent, label)[0], subtitle)
            curves[agent] = results.autd(agent, label)
            if not gifs:
                continue
            written.append(
                figures.episode_gif(
                    scenario,
                    panels[agent][0],
                    out / f"episode_{label}_{agent}.gif",
                    title=f"{agent}, {label}",
                )
            )
        if not panels:
            continue
        written += figures.save_figure(
            figures.trajectory_figure(scenario, panels, title=f"{label} (run 0)"),
            out / f"map_{label}",
        )
        written += figures.save_figure(
            figures.autd_figure(curves, title=label, legend_title="agent"), out / f"autd_{label}"
        )
    return written
