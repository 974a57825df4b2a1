"""The paper's experiments (NaBIC 2011, Fig. 4-11) from one call, with ``report.md``.

Bhattacharjee et al. run ABC (and DE, PSO) with k = 10 runs per setting, robots of
radius 6 moving at 12 units per step. This package lays out the same sweeps on our
paper-style maps, plays them with :func:`abc_env.evaluation.evaluate` (resumable,
local processes or Ray), draws each figure and writes a report that puts our numbers
beside the paper's. The maps are ours (the paper's are not published), so the report
compares trends, not exact values (``docs/model.md``, "Experiments").

The policies come from the caller (``{"ABC": factory, "DE": ..., "PSO": ...}``); the
suite builds from them every variant it plays
(:class:`~abc_env.agents.experiments.paper.plan.Variant`):
each algorithm under both budget protocols (equal evaluations, equal iterations) on the
comparison settings, and with the penalty weights c_team and c_obs exchanged on the
ablation's maps.

One job per module:

- :mod:`~abc_env.agents.experiments.paper.plan`: the sweeps, the variants and every setting's label,
  built once;
- :mod:`~abc_env.agents.experiments.paper.published`: the paper's own numbers and trends, cited;
- :mod:`~abc_env.agents.experiments.paper.summary`: the aggregates, looked up by (policy, setting);
- :mod:`~abc_env.agents.experiments.paper.stats`: paired Wilcoxon tests, Spearman trends, E_rms;
- :mod:`~abc_env.agents.experiments.paper.measures`: Fig. 7b's series, RMS and relative E_rms,
  signs, the normalized Fig. 5 statistics (pure functions);
- :mod:`~abc_env.agents.experiments.paper.figures`: Fig. 4-11 and 7b, one function each
  (``viz`` extra);
- :mod:`~abc_env.agents.experiments.paper.comparisons`: the report's protocol comparisons (headline,
  verdicts, E_rms and Fig. 7b, the weight-swap ablation);
- :mod:`~abc_env.agents.experiments.paper.recon`: the report's list of reconstructed settings;
- :mod:`~abc_env.agents.experiments.paper.markdown`: table cells;
- :mod:`~abc_env.agents.experiments.paper.report`: ``report.md``, one function per section;
- :mod:`~abc_env.agents.experiments.paper.run`: :func:`run_paper_suite`, :func:`suite_policies`.
"""

from abc_env.agents.experiments.paper.plan import (
    ALGORITHMS,
    PROTOCOLS,
    SuiteConfig,
    SuitePlan,
    Variant,
    setting_label,
    suite_plan,
)
from abc_env.agents.experiments.paper.published import PAPER_E_RMS, PAPER_STEPS, PAPER_TRENDS
from abc_env.agents.experiments.paper.report import write_report
from abc_env.agents.experiments.paper.run import run_paper_suite, suite_policies
from abc_env.agents.experiments.paper.stats import PATH_RESOLUTION, wilcoxon_comparison

__all__ = [
    "ALGORITHMS",
    "PAPER_E_RMS",
    "PAPER_STEPS",
    "PAPER_TRENDS",
    "PATH_RESOLUTION",
    "PROTOCOLS",
    "SuiteConfig",
    "SuitePlan",
    "Variant",
    "run_paper_suite",
    "setting_label",
    "suite_plan",
    "suite_policies",
    "wilcoxon_comparison",
    "write_report",
]
