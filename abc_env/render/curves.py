"""Log-log curves of costs against a size (e.g. milliseconds per step against robots).

Algorithm-agnostic: the caller labels every series. Built like :mod:`abc_env.render.figures`
(Agg canvas, no pyplot state); write it with :func:`abc_env.render.figures.save_figure`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from abc_env.render.figures import new_figure

__all__ = ["loglog_figure"]

_STYLES = ("o-", "s--", "^-.", "D:", "v-", "P--", "X-.", "*:")


def loglog_figure(
    x: Sequence[float],
    series: Mapping[str, Sequence[float]],
    *,
    xlabel: str,
    ylabel: str,
    title: str | None = None,
) -> Figure:
    """One curve per series on log-log axes; NaN or non-positive points are left out.

    Args:
        x: (m,) positive sizes (robots...).
        series: label -> (m,) values (with their unit in the label or ``ylabel``).
        xlabel: x-axis label with units.
        ylabel: y-axis label with units.
        title: axes title.

    Returns:
        The figure.

    Raises:
        ValueError: if a series' length differs from ``x``'s.
    """
    import matplotlib as mpl

    sizes = np.asarray(x, dtype=np.float64)
    figure = new_figure(6.4, 3.2)
    with mpl.rc_context({"font.size": 9, "legend.fontsize": 7}):
        ax = figure.subplots()
        for number, (label, values) in enumerate(series.items()):
            curve = np.asarray(values, dtype=np.float64)
            if curve.shape != sizes.shape:
                raise ValueError(
                    f"series[{label!r}]: expected {sizes.shape[0]} values, got shape {curve.shape}"
                )
            keep = np.isfinite(curve) & (curve > 0)
            if keep.any():
                ax.plot(
                    sizes[keep],
                    curve[keep],
                    _STYLES[number % len(_STYLES)],
                    markersize=3.5,
                    label=label,
                )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(sizes, [f"{v:g}" for v in sizes])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, linewidth=0.5, which="both")
        if title:
            ax.set_title(title)
        ax.legend(frameon=False, loc="center left", bbox_to_anchor=(1.0, 0.5))
    return figure
