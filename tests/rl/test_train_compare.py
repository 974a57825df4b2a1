"""train-rl compare: configurations, seed intervals (checked against scipy), figure, table."""

import json
import math

import numpy as np
import pytest
from scipy import stats

from abc_env.train import compare
from abc_env.train.compare import group_runs, load_run, t_interval
from abc_env.train.sb3.trainer import cli, main

TINY_RUN = [
    "--n-copies", "1", "--n-workers", "0", "--robots-max", "3", "--obstacles-max", "2",
    "--start-robots-max", "3", "--max-steps", "40", "--n-steps", "64", "--batch-size", "64",
    "--n-epochs", "1", "--checkpoint-every", "1000", "--net-arch", "16", "16",
    "--no-progress-bar", "--no-tensorboard", "--total-timesteps", "600",
]  # fmt: skip


def test_t_interval_is_scipys():
    values = np.array([[0.2, 1.0, np.nan], [0.6, 3.0, 5.0], [0.7, 2.0, np.nan]])
    mean, low, high, seeds = t_interval(values)
    assert seeds.tolist() == [3, 3, 1]
    for column in range(2):
        column_values = values[:, column]
        expected = stats.t.interval(0.95, 2, loc=column_values.mean(),
                                    scale=stats.sem(column_values))  # fmt: skip
        assert (low[column], high[column]) == pytest.approx(expected, rel=1e-12)
    # by hand: t(0.975, 2) = 4.302652729911275
    sd = np.std([0.2, 0.6, 0.7], ddof=1)
    assert high[0] - mean[0] == pytest.approx(4.302652729911275 * sd / math.sqrt(3))
    assert mean[2] == 5.0 and math.isnan(low[2]) and math.isnan(high[2])  # one seed: no band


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
    assert table.count("| observation=") == 2 and "95% t-interval" in table
    record = json.loads((tmp_path / "compare.json").read_text())

    # every interval is computed across the two seeds, by hand: t(0.975, 1) = 12.706...
    t = stats.t.ppf(0.975, 1)
    for label, runs in groups.items():
        row = next(r for r in record["heldout"] if r["configuration"] == label)
        for metric in ("success", "contacts", "steps", "atpd"):
            a, b = row[metric]["runs"]
            half = t * abs(a - b) / math.sqrt(2) / math.sqrt(2)  # sd of two = |a - b| / sqrt 2
            assert row[metric]["mean"] == pytest.approx((a + b) / 2)
            assert row[metric]["high"] - row[metric]["mean"] == pytest.approx(half, abs=1e-9)
        curve = record["curves"][label]
        edges = np.linspace(0.0, min(r.timesteps for r in runs), 5)
        per_seed = [compare.binned(r, edges)["success"] for r in runs]
        both = [k for k in range(4) if not np.isnan(per_seed[0][k] + per_seed[1][k])]
        assert both, "some bin holds episodes of both seeds"
        for k in both:
            a, b = per_seed[0][k], per_seed[1][k]
            assert curve["success"]["mean"][k] == pytest.approx((a + b) / 2)
            assert curve["success"]["high"][k] == pytest.approx(
                (a + b) / 2 + t * abs(a - b) / 2, abs=1e-9)  # fmt: skip


def test_compare_rejects_a_directory_that_is_no_run(tmp_path):
    with pytest.raises(ValueError, match="not a finished train-rl run"):
        load_run(tmp_path)
