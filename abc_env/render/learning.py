"""Learning curves: one run's return and outcome rates, and several runs' seed bands.

Training code (``abc_env.train``) hands over plain arrays; drawing stays here, with the
other matplotlib users, so training needs no plotting code of its own.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from abc_env.files import atomic_open

__all__ = ["write_band_figure", "write_learning_curve"]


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
            bottom.plot(
                x, _rolling(np.asarray(values, dtype=np.float64), width), color=colour, label=label
            )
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


def write_band_figure(
    path: str | Path,
    curves: dict[str, dict],
    metrics: dict[str, str],
    *,
    title: str,
) -> None:
    """One panel per metric, one curve per configuration: mean and band against samples.

    Algorithm-agnostic: it draws whatever curves it is given (``train-rl compare``
    gives the mean and 95% percentile-bootstrap interval across seeds).

    Args:
        path: the PNG to write (atomically).
        curves: label -> ``{"samples": (B,), "seeds": int, metric: {"mean", "low",
            "high"}}``, each of those (B,) arrays; NaN leaves a gap (no band where the
            interval is undefined).
        metrics: metric key -> y-axis label, in panel order (top to bottom).
        title: the figure title.
    """
    figure = Figure(figsize=(7.0, 2.4 * len(metrics) + 0.6), tight_layout=True)
    FigureCanvasAgg(figure)
    panels = figure.subplots(len(metrics), 1, sharex=True, squeeze=False)[:, 0]
    for colour, (label, curve) in enumerate(curves.items()):
        x = np.asarray(curve["samples"], dtype=np.float64)
        for axes, metric in zip(panels, metrics, strict=True):
            band = curve[metric]
            axes.plot(
                x, band["mean"], color=f"C{colour}", label=f"{label} ({curve['seeds']} seeds)"
            )
            axes.fill_between(
                x, band["low"], band["high"], color=f"C{colour}", alpha=0.25, linewidth=0
            )
    for axes, ylabel in zip(panels, metrics.values(), strict=True):
        axes.set_ylabel(ylabel)
        axes.grid(alpha=0.3)
    panels[0].set_title(f"{title}: mean and 95% bootstrap interval across seeds")
    panels[0].legend(loc="best", fontsize="small")
    panels[-1].set_xlabel("samples (slot steps)")
    with atomic_open(path, "wb") as handle:
        figure.savefig(handle, format="png", dpi=110)
