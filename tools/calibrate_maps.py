"""Print the calibration of the built-in maps against the paper's scale.

For each built-in map: the longest ideal path among its first 6 robots (the paper's
6-robot experiments: 33 steps at speed 12 with 4 obstacles, 35 with 2) and the ideal total
over the first n robots for n = 2..10 beside the 165-175 n band the paper's ATPT figures
imply. Ideal lengths are :func:`abc_env.metrics.ideal_path_lengths` (exact shortest
collision-free paths among the obstacles grown by the robot radius). See docs/maps.md.

Usage::

    python tools/calibrate_maps.py            # every built-in map
    python tools/calibrate_maps.py paper_o4   # some of them
"""

from __future__ import annotations

import sys

import numpy as np

import abc_env
from abc_env.metrics import ideal_path_lengths

BAND_PER_ROBOT: tuple[float, float] = (165.0, 175.0)
"""Ideal path per robot the paper's ATPT figures imply, world units (low, high)."""

SIX_ROBOTS = 6
"""Robot count of the paper's quoted step counts (Fig. 10 and Fig. 11)."""


def band_deviation(total: float, n_robots: int) -> float:
    """Relative distance of ``total`` from the band [165 n, 175 n]; 0 inside it.

    Args:
        total: the ideal total over the first ``n_robots`` robots, world units.
        n_robots: how many robots were summed.

    Returns:
        Signed fraction: negative below the band, positive above, 0 inside.
    """
    low, high = (bound * n_robots for bound in BAND_PER_ROBOT)
    if total < low:
        return total / low - 1.0
    if total > high:
        return total / high - 1.0
    return 0.0


def describe(name: str) -> list[str]:
    """The calibration lines printed for one map.

    Args:
        name: a built-in map name.

    Returns:
        Printable lines: longest 6-robot ideal path, then one line per n = 2..10.
    """
    scenario = abc_env.load_scenario(name)
    ideal = np.asarray(ideal_path_lengths(scenario))
    longest = float(ideal[:SIX_ROBOTS].max())
    lines = [
        f"{name}: {len(scenario.obstacles)} obstacles, world {scenario.width:g} x "
        f"{scenario.height:g}; longest ideal path of the first {SIX_ROBOTS} robots "
        f"{longest:.1f} (= {longest / float(scenario.speeds[0]):.1f} steps at speed "
        f"{float(scenario.speeds[0]):g})"
    ]
    worst = 0.0
    for n_robots in range(2, scenario.n_robots + 1):
        total = float(ideal[:n_robots].sum())
        deviation = band_deviation(total, n_robots)
        worst = max(worst, abs(deviation))
        low, high = (bound * n_robots for bound in BAND_PER_ROBOT)
        lines.append(
            f"  n={n_robots:2d}  ideal total {total:7.1f}  band {low:6.0f}-{high:6.0f}  "
            f"per robot {total / n_robots:6.1f}  outside band {100 * deviation:+5.1f}%"
        )
    lines.append(f"  largest deviation from the band: {100 * worst:.1f}%")
    return lines


def main(argv: list[str] | None = None) -> None:
    """Print the calibration of the named maps (every built-in map by default)."""
    names = (sys.argv[1:] if argv is None else argv) or list(abc_env.BUILTIN_SCENARIOS)
    for name in names:
        print("\n".join(describe(name)))


if __name__ == "__main__":
    main()
