import math

import numpy as np
import pytest

from abc_env.agents.paper import SuiteConfig, SuitePlan, setting_label, wilcoxon_comparison
from abc_env.agents.paper.plan import ALGORITHMS, REFERENCE, RIVALS
from abc_env.agents.paper.stats import e_rms_against, spearman

SMALL = SuiteConfig(runs=2, speeds=(12.0, 18.0), robots=(2, 3), obstacles=(2, 4),
                    robots_map="paper_o4", final_robots=2)  # fmt: skip


def test_plan_labels_every_setting_once_and_everyone_reads_the_same_labels():
    plan = SuitePlan.from_config(SMALL)
    groups = [*plan.speed_labels, *plan.robot_labels, *plan.compare_labels, plan.compare_final]
    groups += [label for labels in plan.grid.values() for label in labels]
    groups += list(plan.final_labels.values())
    assert set(groups) == set(plan.scenarios)  # every label names a scenario, none unused
    assert plan.speed_labels == ("paper_o5_n10_v12", "paper_o5_n10_v18")
    assert plan.grid[4] == plan.robot_labels == plan.compare_labels  # one setting, one label
    assert plan.final_labels == {"paper_o4": "paper_o4_n2_v12", "paper_o2": "paper_o2_n2_v12"}
    for label, scenario in plan.scenarios.items():
        assert scenario.name == label
    speed_18 = plan.scenarios[setting_label("paper_o5", 10, 18.0)]
    assert speed_18.n_robots == 10 and np.all(speed_18.speeds == 18.0)
    assert len(plan.pairs) == len(set(plan.pairs))
    assert {label for a, label in plan.pairs if a == REFERENCE} == set(plan.scenarios)
    for rival in RIVALS:
        assert {label for a, label in plan.pairs if a == rival} == set(plan.paired_labels)
    assert (REFERENCE, *RIVALS) == ALGORITHMS


def test_wilcoxon_comparison_counts_and_decides():
    better = wilcoxon_comparison(np.arange(10.0), np.arange(10.0) + 1.0)
    assert (better["wins"], better["ties"], better["losses"]) == (10, 0, 0)
    assert better["p_less"] < 0.05 < better["p_greater"]
    assert better["verdict"] == "ABC is better (p < 0.05)"
    worse = wilcoxon_comparison(np.arange(10.0) + 1.0, np.arange(10.0))
    assert worse["verdict"] == "ABC is worse (p < 0.05)"
    tied = wilcoxon_comparison(np.array([1.0, 2.0]), np.array([1.2, 2.3]), resolution=1.0)
    assert tied["ties"] == 2 and math.isnan(tied["p_two_sided"])
    assert tied["verdict"] == "no difference (every pair tied)"


def test_spearman_and_e_rms():
    assert all(math.isnan(v) for v in spearman([1, 1, 1], [1, 2, 3]))
    rho, p = spearman([1, 2, 3, 4, 5], [2, 4, 6, 8, 11])
    assert rho == pytest.approx(1.0) and p < 0.05
    series = {"ABC": np.array([1.0, 2.0]), "DE": np.array([2.0, 4.0]), "PSO": np.array([1.0, 2.0])}
    assert e_rms_against(series, "ABC", ["DE", "PSO"]) == pytest.approx([math.sqrt(2.5), 0.0])
