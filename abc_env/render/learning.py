"""Learning curves of a training run: return and outcome rates against samples.

Training code (``abc_env.train``) hands over plain arrays; drawing stays here, with the
other matplotlib users, so training needs no plotting code of its own.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from abc_env.files import atomic_open

__all__ = ["write_learning_curve"]


def _rolling(values: np.ndarray, width: int) -> np.ndarray:
    """Rolling mean over ``width`` consecutive values (``len - width + 1`` of them)."""
    return np.convolve(values, np.ones(width) / width, mode="valid")


def write_learning_curve(
    path: str | Path,
    timesteps: np.ndarray,
    returns: np.ndarray,
    rates: dict[str, np.ndarray],
    *,
    title: str,
    window: int = 500,
) -> None:
    """Plot episode return (top) and outcome rates (bottom) against timesteps, as PNG.

    Args:
        path: the PNG to write (atomically).
        timesteps: (E,) the training timestep at which each episode ended.
        returns: (E,) each episode's return.
        rates: label -> (E,) values in [0, 1] per episode (e.g. arrived, touched anything).
        title: the figure title; the rolling window is appended.
        window: episodes per rolling mean (shrunk for short runs).
    """
    figure = Figure(figsize=(7.0, 5.5), tight_layout=True)
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, sharex=True)
    if len(timesteps):
        width = max(1, min(window, len(timesteps) // 5 or 1))
        x = np.asarray(timesteps, dtype=np.float64)[width - 1 :]
        smoothed = _rolling(np.asarray(returns, dtype=np.float64), width)
        top.plot(x, smoothed, color="C0")
        # an episode pinned against another robot scores far below the rest;
        # frame the bulk of the returns, not the outliers
        low, high = np.percentile(returns, [5, 95])
        top.set_ylim(min(low, smoothed.min()) - 1.0, max(high, smoothed.max()) + 1.0)
        for colour, (label, values) in zip(("C2", "C3", "C4", "C5"), rates.items(), strict=False):
            bottom.plot(x, _rolling(np.asarray(values, dtype=np.float64), width), color=colour,
                        label=label)  # fmt: skip
        bottom.legend(loc="center right")
        top.set_title(f"{title}: rolling mean over {width} episodes")
    top.set_ylabel("episode return")
    bottom.set_ylabel("fraction of episodes")
    bottom.set_ylim(-0.02, 1.02)
    bottom.set_xlabel("timesteps")
    for axes in (top, bottom):
        axes.grid(alpha=0.3)
    with atomic_open(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
