"""Paper-style matplotlib figures: maps with trajectories, AUTD curves, metric sweeps, GIFs.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas directly, so
nothing here touches pyplot's global state or the process-wide backend. Every writer
goes through :func:`abc_env.files.atomic_path`, so a killed run never leaves a
half-written figure. Robots have the colours of the env's frames
(:func:`abc_env.render.frames.robot_colours`). Nothing here knows which agent drew a
trajectory: panels and series are labelled by the caller.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from abc_env.files import atomic_path
from abc_env.render.frames import robot_colours
from abc_env.scenarios.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

__all__ = [
    "autd_figure",
    "episode_gif",
    "metric_figure",
    "new_figure",
    "plot_scenario",
    "save_figure",
    "trajectory_figure",
]

_STYLE: dict[RcKeyType, Any] = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "lines.linewidth": 1.4,
    "pdf.fonttype": 42,  # embed TrueType: text stays text in the PDF
}
_SERIES_STYLE = ("o-", "s--", "^-.", "D:", "v-", "P--", "X-.", "*:")
UNITS = "world units"
"""Lengths are in the world's units (the paper's pixels)."""


def new_figure(width: float = 3.5, height: float = 2.6) -> Figure:
    """A figure of ``width`` x ``height`` inches with the paper style, Agg canvas attached."""
    import matplotlib as mpl

    with mpl.rc_context(_STYLE):
        figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _styled(function):  # the rc context must be active while artists are created
    import functools

    import matplotlib as mpl

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with mpl.rc_context(_STYLE):
            return function(*args, **kwargs)

    return wrapper


def robot_color(index: int) -> str:
    """The colour of robot ``index`` in every figure and frame, as ``#rrggbb``."""
    red, green, blue = robot_colours(index + 1)[index].tolist()
    return f"#{red:02x}{green:02x}{blue:02x}"


@_styled
def plot_scenario(ax, scenario: Scenario, *, grown: bool = True, numbers: bool = True) -> None:
    """Draw the world box, obstacles (and their grown outline), starts and goals.

    Args:
        ax: a matplotlib Axes.
        scenario: the scenario to draw.
        grown: draw each obstacle grown by the robot radius as a dotted outline (the
            region a robot's centre must avoid).
        numbers: label each start with its robot index.
    """
    a = scenario.robot_radius
    ax.add_collection(
        PatchCollection(
            [Polygon(p, closed=True) for p in scenario.obstacles],
            facecolor="0.55",
            edgecolor="0.2",
            linewidth=0.8,
            zorder=1,
        )
    )
    if grown:
        for polygon in scenario.obstacles:
            outline = np.asarray(shapely.Polygon(polygon).buffer(a, quad_segs=16).exterior.coords)
            ax.plot(outline[:, 0], outline[:, 1], ":", color="0.4", linewidth=0.6, zorder=1)
    for index, (start, goal) in enumerate(zip(scenario.starts, scenario.goals, strict=True)):
        color = robot_color(index)
        ax.add_patch(Circle(start, a, facecolor="none", edgecolor=color, linewidth=1.0, zorder=3))
        ax.plot(
            *goal,
            marker="*",
            markersize=7,
            color=color,
            markeredgecolor="k",
            markeredgewidth=0.3,
            zorder=4,
            linestyle="none",
        )
        if numbers:
            ax.annotate(
                str(index),
                start,
                xytext=(0, a + 2),
                textcoords="offset points",
                ha="center",
                fontsize=6,
                color=color,
            )
    ax.set_xlim(0.0, scenario.width)
    ax.set_ylim(0.0, scenario.height)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({UNITS})")
    ax.set_ylabel(f"y ({UNITS})")


@_styled
def trajectory_figure(
    scenario: Scenario,
    panels: Mapping[str, tuple[np.ndarray, str]],
    *,
    ideal_paths: Sequence[np.ndarray] | None = None,
    columns: int | None = None,
    title: str | None = None,
) -> Figure:
    """Final maps with every robot's trajectory, one panel per agent (paper Fig. 10-11).

    Args:
        scenario: the scenario played.
        panels: panel title -> (trajectory (T + 1, n, 2) float64, subtitle such as
            "33 steps").
        ideal_paths: optional per-robot ideal paths, each (m, 2), drawn thin and dashed.
        columns: panels per row (default: all in one row, at most 3).
        title: a figure title.

    Returns:
        The figure.
    """
    count = max(1, len(panels))
    columns = columns or min(count, 3)
    rows = int(np.ceil(count / columns))
    figure = new_figure(3.3 * columns, 2.6 * rows + (0.3 if title else 0.0))
    axes = figure.subplots(rows, columns, squeeze=False, sharex=True, sharey=True)
    for ax, (name, (trajectory, subtitle)) in zip(axes.flat, panels.items(), strict=False):
        plot_scenario(ax, scenario)
        if ideal_paths is not None:
            for path in ideal_paths:
                if len(path):
                    ax.plot(path[:, 0], path[:, 1], "--", color="0.3", linewidth=0.5, zorder=2)
        trajectory = np.asarray(trajectory)
        for index in range(trajectory.shape[1]):
            ax.plot(
                trajectory[:, index, 0],
                trajectory[:, index, 1],
                ".-",
                color=robot_color(index),
                markersize=1.8,
                linewidth=0.9,
                zorder=2,
            )
        ax.set_title(f"{name}: {subtitle}" if subtitle else name)
    for ax in list(axes.flat)[count:]:
        ax.set_visible(False)
    for row in range(rows):
        for column in range(columns):
            ax = axes[row, column]
            below_empty = row + 1 >= rows or (row + 1) * columns + column >= count
            if below_empty:  # the lowest panel of its column carries the x axis
                ax.xaxis.set_tick_params(labelbottom=True)
            else:
                ax.set_xlabel("")
            if column > 0:
                ax.set_ylabel("")
    if title:
        figure.suptitle(title)
    return figure


@_styled
def autd_figure(
    curves: Mapping[str, np.ndarray],
    *,
    title: str | None = None,
    legend_title: str | None = None,
    max_step: int | None = None,
) -> Figure:
    """AUTD(t) against planning steps, one line per series (paper Fig. 4, 5, 9).

    Args:
        curves: series label -> (T + 1,) AUTD values, world units, at steps 0..T.
        title: axes title.
        legend_title: legend heading (e.g. "speed (units/step)").
        max_step: right end of the step axis (default: where the last curve reaches 0,
            plus a margin).

    Returns:
        The figure.
    """
    figure = new_figure(3.5, 2.6)
    ax = figure.subplots()
    end = 0
    for number, (label, curve) in enumerate(curves.items()):
        curve = np.asarray(curve, dtype=np.float64)
        steps = np.arange(len(curve))
        nonzero = np.flatnonzero(curve > 1e-9)
        end = max(end, int(nonzero[-1]) + 2 if len(nonzero) else 1)
        style = _SERIES_STYLE[number % len(_SERIES_STYLE)]
        ax.plot(
            steps,
            curve,
            style[1:],
            marker=style[0],
            markevery=max(1, len(curve) // 10),
            markersize=3.5,
            label=label,
        )
    ax.set_xlim(0, max_step if max_step is not None else max(1, int(end * 1.05)))
    ax.set_ylim(bottom=0)
    _finish_axes(ax, "planning step t", f"AUTD ({UNITS})", title, legend_title)
    return figure


@_styled
def metric_figure(
    x: Sequence[float] | np.ndarray,
    series: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    xlabel: str,
    ylabel: str,
    title: str | None = None,
    legend_title: str | None = None,
    incomplete: Mapping[str, np.ndarray] | None = None,
) -> Figure:
    """A metric against a swept parameter with 95 % confidence bars (paper Fig. 6-8).

    Args:
        x: (m,) values of the swept parameter (robots, obstacles...).
        series: label -> (mean, low, high), each (m,) float64; NaN bounds draw no bar.
        xlabel: x-axis label with units.
        ylabel: y-axis label with units.
        title: axes title.
        legend_title: legend heading.
        incomplete: label -> (m,) bool, points where some run did not finish (not every
            robot arrived); they are drawn with open markers and noted in the legend.

    Returns:
        The figure.
    """
    figure = new_figure(3.5, 2.6)
    ax = figure.subplots()
    x = np.asarray(x, dtype=np.float64)
    any_incomplete = False
    width = (x.max() - x.min()) if len(x) > 1 else 1.0
    shift = 0.012 * width * (np.arange(len(series)) - (len(series) - 1) / 2)
    for number, (label, (mean, low, high)) in enumerate(series.items()):
        mean, low, high = (np.asarray(v, dtype=np.float64) for v in (mean, low, high))
        error = np.stack([mean - low, high - mean])
        error = np.where(np.isfinite(error), error, 0.0)
        style = _SERIES_STYLE[number % len(_SERIES_STYLE)]
        bars = ax.errorbar(
            x + shift[number],
            mean,
            yerr=error,
            fmt=style,
            markersize=3.5,
            capsize=2,
            elinewidth=0.8,
            label=label,
        )
        flags = None if incomplete is None else incomplete.get(label)
        if flags is not None and np.any(flags):
            any_incomplete = True
            color = bars.lines[0].get_color()
            ax.plot(
                (x + shift[number])[flags],
                mean[flags],
                linestyle="none",
                marker=style[0],
                markersize=5.5,
                markerfacecolor="white",
                markeredgecolor=color,
                zorder=4,
            )
    if any_incomplete:
        ax.plot(
            [],
            [],
            linestyle="none",
            marker="o",
            markerfacecolor="white",
            markeredgecolor="0.3",
            label="open: a run\ndid not finish",
        )
    ax.set_xticks(x)
    _finish_axes(ax, xlabel, ylabel, title, legend_title)
    return figure


def _finish_axes(
    ax: Axes, xlabel: str, ylabel: str, title: str | None, legend_title: str | None
) -> None:
    """Labels, a light grid, the title if any and a frameless legend: every curve panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, linewidth=0.5)
    if title:
        ax.set_title(title)
    ax.legend(title=legend_title, frameon=False)


@_styled
def save_figure(
    figure: Figure, stem: str | Path, formats: Sequence[str] = ("pdf", "png"), dpi: int = 200
) -> list[Path]:
    """Save a figure as ``stem.<format>`` for each format, each atomically.

    Args:
        figure: the figure.
        stem: destination path without extension.
        formats: file formats ("pdf" is vector, "png" raster at ``dpi``).
        dpi: raster resolution, dots per inch.

    Returns:
        The written paths.
    """
    stem = Path(stem)
    written = []
    for extension in formats:
        path = stem.with_name(f"{stem.name}.{extension}")
        with atomic_path(path) as temporary:
            figure.savefig(temporary, format=extension, dpi=dpi)
        written.append(path)
    return written


@_styled
def episode_gif(
    scenario: Scenario,
    trajectory: np.ndarray,
    path: str | Path,
    *,
    title: str = "",
    fps: int = 10,
    width_px: int = 480,
    min_height_px: int = 240,
    max_frames: int = 120,
) -> Path:
    """Write an animated GIF of one episode: discs moving along their trails.

    Args:
        scenario: the scenario played.
        trajectory: (T + 1, n, 2) float64 positions, world units.
        path: destination ``.gif`` file (written atomically).
        title: shown above the map with the step counter.
        fps: frames per second.
        width_px: image width, pixels; widened so the map is at least ``min_height_px``
            high (a long thin map stays readable).
        min_height_px: the map's least height, pixels.
        max_frames: at most this many frames: every k-th step is drawn (the last
            always), k the smallest that fits.

    Returns:
        The written path.
    """
    from PIL import Image

    trajectory = np.asarray(trajectory, dtype=np.float64)
    aspect = scenario.height / scenario.width
    width_px = max(width_px, round(min_height_px / aspect))
    dpi = 100
    figure = new_figure(width_px / dpi, width_px / dpi * aspect + 0.35)
    ax = figure.subplots()
    plot_scenario(ax, scenario, numbers=False)
    ax.set_xlabel("")
    ax.set_ylabel("")
    ax.tick_params(labelsize=6)
    n = trajectory.shape[1]
    trails = [ax.plot([], [], "-", color=robot_color(i), linewidth=0.9)[0] for i in range(n)]
    discs = [
        Circle(trajectory[0, i], scenario.robot_radius, color=robot_color(i), zorder=5)
        for i in range(n)
    ]
    for disc in discs:
        ax.add_patch(disc)
    canvas = figure.canvas
    if not isinstance(canvas, FigureCanvasAgg):  # new_figure attaches one
        raise TypeError(f"episode_gif: needs an Agg canvas, got {type(canvas).__name__}")
    heading = ax.set_title(title)
    frames = []
    every = -(-len(trajectory) // max(1, max_frames))
    for step in sorted({*range(0, len(trajectory), every), len(trajectory) - 1}):
        for i in range(n):
            trails[i].set_data(trajectory[: step + 1, i, 0], trajectory[: step + 1, i, 1])
            discs[i].center = trajectory[step, i]
        heading.set_text(f"{title}  step {step}" if title else f"step {step}")
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3].copy()).quantize(colors=64))
    path = Path(path)
    duration = round(1000 / fps)
    durations = [duration] * (len(frames) - 1) + [max(duration, 1500)]  # pause at the end
    with atomic_path(path) as temporary:
        frames[0].save(
            temporary,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=durations,
            loop=0,
            optimize=True,
        )
    return path
