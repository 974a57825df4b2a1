"""Held-out comparison of the RL policy with the planners, through the project's evaluator.

The held-out set is ``random_scenario(n_robots, n_obstacles, seed)`` for ``seed`` in
``first_seed .. first_seed + count - 1`` (default 50 scenarios with 6 robots and 4
obstacles, seeds 0..49). Training draws its scenario seeds from 10**6 upwards
(:data:`train.curriculum.TRAINING_SEED_OFFSET`), so none of these was seen in training.
Each scenario is played ``runs`` times by every agent with :func:`abc_env.evaluation.evaluate`
(paired seeds) and the table averages the evaluator's per-scenario aggregates:

* success: share of episodes in which every robot arrived;
* steps: steps until every robot arrived (a failed episode counts its full length, as in
  the evaluator's aggregates, so it is a lower bound);
* ATPD: Σ_i |APT_i - ideal_i|, world units;
* contacts: contacts begun per episode, all kinds and robots together;
* ms/step: wall time of one ``act`` call for all robots, milliseconds.

Agents are built by :func:`agents.registry.agent_factory`, exactly as ``evaluate-agents``
builds them (planners at their default budget of 2,000 evaluations per step).

Example::

    python -m abc_env.train.heldout --agents rl abc greedy --count 50 --out heldout.json
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from abc_env.evaluation import evaluate
from abc_env.random_scenarios import random_scenario
from abc_env.scenario import Scenario
from abc_env.train.curriculum import TRAINING_SEED_OFFSET

__all__ = ["evaluate_heldout", "heldout_scenarios", "main", "summarize"]


def heldout_scenarios(
    count: int = 50, n_robots: int = 6, n_obstacles: int = 4, first_seed: int = 0
) -> dict[str, Scenario]:
    """The held-out scenarios, labelled ``heldout_<seed>``.

    Raises:
        ValueError: if a seed reaches into the training seeds.
    """
    if first_seed + count > TRAINING_SEED_OFFSET:
        raise ValueError(f"held-out seeds must stay below {TRAINING_SEED_OFFSET}")
    seeds = range(first_seed, first_seed + count)
    return {f"heldout_{s}": random_scenario(n_robots, n_obstacles, s) for s in seeds}


def _factory(name: str, model: str | None) -> Any:
    """The agent as ``evaluate-agents`` builds it (``rl``, ``rl-shield`` from ``model``)."""
    from abc_env.agents.registry import agent_factory

    if name in ("rl", "rl-shield"):
        return agent_factory(name, model_path=model)
    return agent_factory(name)


def _model_env_kwargs(model: str | None) -> dict[str, Any]:
    """The env keyword arguments in an RL model's sidecar (default: the shipped model)."""
    from abc_env.agents.rl import DEFAULT_MODEL, sidecar_path

    sidecar = sidecar_path(DEFAULT_MODEL if model is None else model)
    return dict(json.loads(sidecar.read_text()).get("env_kwargs", {}))


def summarize(aggregates: list[dict[str, Any]], policies: Sequence[str]) -> list[dict]:
    """Average the evaluator's per-scenario aggregates over the scenarios, per policy."""
    rows = []
    for policy in policies:
        mine = [a for a in aggregates if a["policy"] == policy]
        contacts = [a["contacts_robot"] + a["contacts_obstacle"] + a["contacts_wall"] for a in mine]
        rows.append({
            "agent": policy,
            "scenarios": len(mine),
            "success": float(np.mean([a["success_rate"] for a in mine])),
            "steps": float(np.mean([a["steps"] for a in mine])),
            "atpd": float(np.mean([a["atpd"] for a in mine])),
            "contacts": float(np.mean(contacts)),
            "ms_per_step": float(np.mean([a["plan_ms"] for a in mine])),
        })  # fmt: skip
    return rows


def evaluate_heldout(
    policies: dict[str, Any], scenarios: dict[str, Scenario],
    env_kwargs: dict[str, Any] | None = None, *, runs: int = 1, seed: int = 0,
    workers: int = 1, progress: bool = False,
) -> list[dict]:  # fmt: skip
    """Play ``policies`` on ``scenarios`` and return :func:`summarize`'s rows.

    ``env_kwargs`` builds every env (an RL model's ``RLPolicy.env_kwargs``: they change
    only what the robots observe, so the planners play the same episodes).
    """
    results = evaluate(policies, scenarios, runs=runs, seed=seed, workers=workers,
                       progress=progress, env_kwargs=env_kwargs)  # fmt: skip
    return summarize(results.aggregates(), list(policies))


def markdown(rows: list[dict]) -> str:
    """The summary as a Markdown table."""
    lines = [
        "| agent | success | steps | ATPD | contacts / episode | ms / step |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['agent']} | {100 * r['success']:.0f}% | {r['steps']:.1f} | {r['atpd']:.1f} "
            f"| {r['contacts']:.2f} | {r['ms_per_step']:.2f} |"
        )
    return "\n".join(lines)


def main(args: Sequence[str] | None = None) -> list[dict]:
    """Run the held-out comparison, print the table and optionally write JSON."""
    parser = argparse.ArgumentParser(
        prog="python -m abc_env.train.heldout",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--agents", nargs="+", default=["rl", "abc", "greedy"],
                        help="agent names of agents.registry to compare (rl-shield is "
                        "RLPolicy(shield=True))")  # fmt: skip
    parser.add_argument("--model", default=None, help="RL model .zip (default: shipped)")
    parser.add_argument("--count", type=int, default=50, help="held-out scenarios")
    parser.add_argument("--robots", type=int, default=6, help="robots per scenario")
    parser.add_argument("--obstacles", type=int, default=4, help="obstacles per scenario")
    parser.add_argument("--first-seed", type=int, default=0, help="first scenario seed")
    parser.add_argument("--runs", type=int, default=1, help="runs per scenario")
    parser.add_argument("--seed", type=int, default=0, help="evaluator seed of run 0")
    parser.add_argument("--workers", type=int, default=1, help="evaluator processes")
    parser.add_argument("--out", type=Path, default=None, help="write the summary as JSON")
    options = parser.parse_args(args)
    scenarios = heldout_scenarios(options.count, options.robots, options.obstacles,
                                  options.first_seed)  # fmt: skip
    policies = {name: _factory(name, options.model) for name in options.agents}
    env_kwargs = _model_env_kwargs(options.model) if {"rl", "rl-shield"} & set(policies) else None
    rows = evaluate_heldout(policies, scenarios, env_kwargs, runs=options.runs,
                            seed=options.seed, workers=options.workers, progress=True)  # fmt: skip
    print(markdown(rows))
    if options.out is not None:
        record = {"args": {**vars(options), "out": str(options.out)}, "summary": rows}
        options.out.write_text(json.dumps(record, indent=2, default=str) + "\n")
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
