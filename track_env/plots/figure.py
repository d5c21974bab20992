"""Figure plumbing shared by every plot module: Agg figures, saving, shading the window.

Figures are built with :class:`matplotlib.figure.Figure` on an Agg canvas, so nothing touches
pyplot's global state or needs a screen, and importing the plot modules does not change the
user's matplotlib backend.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["DPI", "WINDOW_STYLE", "mark_window", "new_figure", "save"]

DPI = 120
"""Resolution of the written PNGs [dots per inch]."""

WINDOW_STYLE = {"color": "0.85", "zorder": 0}
"""Shading of the evaluation window."""


def new_figure(rows: int, height: float, width: float = 10.0) -> tuple[Figure, list[Axes]]:
    """A figure on an Agg canvas with ``rows`` stacked axes sharing x (sizes in inches)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def save(fig: Figure, out_dir: str | Path, name: str) -> Path:
    """Write ``fig`` as ``out_dir/name`` (creating the folder) and return the path."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    fig.savefig(path, dpi=DPI)
    return path


def mark_window(ax: Axes, window: tuple[float, float], *, label: bool) -> None:
    """Shade the evaluation window [m] on an axis whose x is the track position."""
    ax.axvspan(window[0], window[1], label="evaluation window" if label else None, **WINDOW_STYLE)
