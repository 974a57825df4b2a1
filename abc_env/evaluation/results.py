"""Aggregating an evaluation: per-run records, the paper's aggregates and AUTD curves."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from abc_env import metrics
from abc_env.evaluation.records import SCALAR_FIELDS
from abc_env.scenarios.scenario import Scenario

__all__ = ["EvaluationResults"]


@dataclass
class EvaluationResults:
    """Per-run records of an evaluation and the paper's aggregates over them.

    Attributes:
        records: one dict per run (see :func:`episode_record`), canonical order.
        scenarios: label -> the scenario played.
        policies: policy names in the order given.
    """

    records: list[dict[str, Any]]
    scenarios: dict[str, Scenario]
    policies: tuple[str, ...]

    def select(self, policy: str | None = None, scenario: str | None = None) -> list[dict]:
        """Records of one policy and/or scenario, in run order."""
        return [
            r
            for r in self.records
            if (policy is None or r["policy"] == policy)
            and (scenario is None or r["scenario"] == scenario)
        ]

    def table(self) -> list[dict[str, Any]]:
        """The tidy per-run table: one row per run, the :data:`SCALAR_FIELDS` columns."""
        return [{key: r.get(key) for key in SCALAR_FIELDS} for r in self.records]

    def aggregates(self, confidence: float = 0.95) -> list[dict[str, Any]]:
        """Per-(policy, scenario) aggregates with Student-t confidence intervals.

        Columns: policy, scenario, runs, n_robots, n_obstacles, speed, success_rate;
        steps (mean over runs, a failed run counting its full episode length, a lower
        bound), atpt (Σ_i APT_i), atpd (Σ_i |APT_i - ideal_i| over the finished runs
        only, ``atpd_runs`` of them: a run that did not finish is never ranked by its
        path; None when no run finished or a goal is unreachable), each with
        ``_low``/``_high`` bounds; ideal_total (None for an unreachable goal);
        contacts_* (mean per run);
        min_clearance (the smallest over runs); plan_ms (mean planning wall time per
        step); evaluations_per_step (mean, None if not reported). The ATPD interval
        is the t-interval of the finished runs' signed deviation Σ_i (L_i - ideal_i),
        centred on ATPD (the two means agree whenever no APT_i is below ideal_i).

        Args:
            confidence: coverage of the intervals (0.95 for 95 %).
        """
        rows = []
        for policy in self.policies:
            for label in self.scenarios:
                records = self.select(policy, label)
                if records:
                    rows.append(self._aggregate(policy, label, records, confidence))
        return rows

    def _aggregate(
        self, policy: str, label: str, records: list[dict], confidence: float
    ) -> dict[str, Any]:
        lengths = np.array([r["path_lengths"] for r in records])
        ideal = np.array(
            [np.inf if x is None else x for x in records[0]["ideal_lengths"]], dtype=float
        )
        steps = [r["steps"] if r["steps"] is not None else r["episode_steps"] for r in records]
        steps_ci = metrics.mean_confidence_interval(steps, confidence)
        totals = metrics.mean_confidence_interval(lengths.sum(axis=1), confidence)
        finished = lengths[[bool(r["success"]) for r in records]]
        deviation: float | None = None
        half = 0.0
        if len(finished) and np.isfinite(ideal).all():
            signed = (finished - ideal).sum(axis=1)
            low, high = metrics.mean_confidence_interval(signed, confidence)[1:]
            deviation, half = metrics.atpd(finished, ideal), (high - low) / 2.0
        evaluations = [r["evaluations_per_step"] for r in records]
        clearances = [r["min_clearance"] for r in records if r["min_clearance"] is not None]
        first = records[0]
        return {
            "policy": policy,
            "scenario": label,
            "runs": len(records),
            "n_robots": first["n_robots"],
            "n_obstacles": first["n_obstacles"],
            "speed": first["speed"],
            "success_rate": float(np.mean([r["success"] for r in records])),
            "steps": steps_ci[0],
            "steps_low": steps_ci[1],
            "steps_high": steps_ci[2],
            "atpt": metrics.atpt(lengths),
            "atpt_low": totals[1],
            "atpt_high": totals[2],
            "atpd": deviation,
            "atpd_low": None if deviation is None else deviation - half,
            "atpd_high": None if deviation is None else deviation + half,
            "atpd_runs": len(finished),
            "ideal_total": float(ideal.sum()) if np.isfinite(ideal).all() else None,
            "contacts_robot": float(np.mean([r["contacts_robot"] for r in records])),
            "contacts_obstacle": float(np.mean([r["contacts_obstacle"] for r in records])),
            "contacts_wall": float(np.mean([r["contacts_wall"] for r in records])),
            "min_clearance": min(clearances) if clearances else None,
            "plan_ms": float(np.mean([r["plan_ms_mean"] for r in records])),
            "evaluations_per_step": (
                float(np.mean(evaluations)) if None not in evaluations else None
            ),
        }

    def autd(self, policy: str, scenario: str, length: int | None = None) -> np.ndarray:
        """AUTD(t) of one policy on one scenario: (length,) float64, world units.

        Args:
            policy: the policy's name.
            scenario: the scenario's label.
            length: number of steps (default: the longest run + 1).
        """
        records = self.select(policy, scenario)
        if not records:
            raise KeyError(f"no runs of policy {policy!r} on scenario {scenario!r}")
        return metrics.autd([np.array(r["utd"]) for r in records], length)

    def trajectories(self, policy: str, scenario: str) -> list[np.ndarray]:
        """Every run's trajectory of one policy on one scenario, each (T + 1, n, 2)."""
        return [np.array(r["trajectory"]) for r in self.select(policy, scenario)]

    def path_lengths(self, policy: str, scenario: str) -> np.ndarray:
        """(k, n) float64 path lengths L(P_i^r) of one policy on one scenario."""
        return np.array([r["path_lengths"] for r in self.select(policy, scenario)])
