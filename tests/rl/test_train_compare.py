"""train-rl compare: configurations, seed intervals, figure, table."""

import json
import math

import numpy as np
import pytest

from abc_env.train import compare
from abc_env.train.compare import group_runs, load_run, seed_interval
from abc_env.train.sb3.trainer import cli, main

TINY_RUN = [
    "--n-copies", "1", "--n-workers", "0", "--robots-max", "3", "--obstacles-max", "2",
    "--start-robots-max", "3", "--max-steps", "40", "--n-steps", "64", "--batch-size", "64",
    "--n-epochs", "1", "--checkpoint-every", "1000", "--net-arch", "16", "16",
    "--no-progress-bar", "--no-tensorboard", "--total-timesteps", "600",
]  # fmt: skip


def test_seed_interval_stays_within_the_metrics_range():
    values = np.array([[0.2, 1.0, np.nan], [0.6, 3.0, 5.0], [0.7, 2.0, np.nan]])
    mean, low, high, seeds = seed_interval(values)
    assert seeds.tolist() == [3, 3, 1]
    assert mean[:2] == pytest.approx([0.5, 2.0])
    assert 0.2 <= low[0] < mean[0] < high[0] <= 0.7  # resampled means of the seeds
    assert mean[2] == 5.0 and math.isnan(low[2]) and math.isnan(high[2])  # one seed: no band
    # a success rate of 0, 1, 1: a t-interval would reach 2.1; the bootstrap stays in [0, 1]
    mean, low, high, _ = seed_interval(np.array([[0.0], [1.0], [1.0]]))
    assert low[0] >= 0.0 and high[0] <= 1.0
    again = seed_interval(np.array([[0.0], [1.0], [1.0]]))
    assert (again[1][0], again[2][0]) == (low[0], high[0])  # a fixed generator


def test_two_runs_of_one_seed_are_not_two_seeds(tmp_path):
    first = compare.Run(tmp_path / "a", {"algo": "ppo", "seed": 0}, 100, np.zeros((0, 6)))
    second = compare.Run(tmp_path / "b", {"algo": "ppo", "seed": 0}, 200, np.zeros((0, 6)))
    with pytest.raises(ValueError, match="two runs of seed 0 in one configuration"):
        group_runs([first, second])


@pytest.fixture(scope="module")
def four_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    for observation in ("base", "neighbour_goals"):
        main([*TINY_RUN, "--observation", observation, "--seeds", "0", "1",
              "--out-dir", str(root / observation)])  # fmt: skip
    return root


@pytest.mark.slow
def test_compare_two_configurations_of_two_seeds(four_runs, tmp_path, capsys):
    dirs = sorted(str(p) for p in four_runs.glob("*/seed_*"))
    assert len(dirs) == 4
    groups = group_runs([load_run(d) for d in dirs])
    assert set(groups) == {"observation=base", "observation=neighbour_goals"}
    assert all(len(runs) == 2 for runs in groups.values())

    cli(["compare", *dirs, "--out-dir", str(tmp_path), "--bins", "4", "--heldout-count", "2"])
    assert "| observation=base | 2 |" in capsys.readouterr().out
    assert (tmp_path / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = (tmp_path / "compare.md").read_text()
    assert table.count("| observation=") == 2 and "95% bootstrap interval" in table
    record = json.loads((tmp_path / "compare.json").read_text())

    # every interval is across the two seeds: resampled means of two lie in [min, max]
    for label, runs in groups.items():
        row = next(r for r in record["heldout"] if r["configuration"] == label)
        for metric in ("success", "contacts", "steps", "atpd"):
            a, b = row[metric]["runs"]
            if math.isnan(a + b):
                continue  # ATPD of a model that finished no held-out map
            assert row[metric]["mean"] == pytest.approx((a + b) / 2)
            assert min(a, b) <= row[metric]["low"] <= row[metric]["high"] <= max(a, b)
        curve = record["curves"][label]
        common = min(r.timesteps for group in groups.values() for r in group)
        edges = np.linspace(0.0, common, 5)
        per_seed = [compare.binned(r, edges)["success"] for r in runs]
        both = [k for k in range(4) if not np.isnan(per_seed[0][k] + per_seed[1][k])]
        assert both, "some bin holds episodes of both seeds"
        for k in both:
            a, b = per_seed[0][k], per_seed[1][k]
            assert curve["success"]["mean"][k] == pytest.approx((a + b) / 2)
            assert min(a, b) <= curve["success"]["high"][k] <= max(a, b)


def test_compare_rejects_a_directory_that_is_no_run(tmp_path):
    with pytest.raises(ValueError, match="not a finished train-rl run"):
        load_run(tmp_path)
