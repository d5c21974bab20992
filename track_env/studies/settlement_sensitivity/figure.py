"""``sensitivity.png``: finding 1's ratio per combination and scenario, finding 3's counts."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from track_env.plots.figure import DPI
from track_env.studies.paper_baseline import SCENARIOS, SMALL_RATIO

__all__ = ["SENSITIVITY_PNG", "plot_sensitivity", "sensitivity_figure"]

SENSITIVITY_PNG = "sensitivity.png"
"""File name the study writes :func:`plot_sensitivity` to."""


def sensitivity_figure(summaries: Sequence[dict[str, Any]]) -> Figure:
    """Heat map of max |Δ profile| / initial amplitude (log colour, the 5 % bound marked).

    Cells are annotated with the ratio and, for gapped cases, responses down/up; a runaway
    (stopped before the horizon) is shown hatched-grey.
    """
    names = [s for s in SCENARIOS if s != "flat"]
    ratio = np.full((len(summaries), len(names)), np.nan)
    fig = Figure(
        figsize=(2.0 + 1.5 * len(names), 1.2 + 0.42 * len(summaries)), layout="constrained"
    )
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for i, s in enumerate(summaries):
        for j, n in enumerate(names):
            v = s["verdicts"].get(n)
            if v is None:
                text = "runaway" if n in s.get("unfinished_years", {}) else "–"
            else:
                ratio[i, j] = v["f1_ratio"]
                text = f"{v['f1_ratio']:.3f}"
                if "f3_down" in v:
                    text += f"\n{v['f3_down']}↓ {v['f3_up']}↑"
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_facecolor("0.85")
    image = ax.imshow(
        np.ma.masked_invalid(ratio), cmap="RdYlGn_r", norm=LogNorm(0.01, 2.0), aspect="auto"
    )
    bar = fig.colorbar(image, ax=ax, label="max |Δ profile| / initial amplitude")
    bar.ax.axhline(SMALL_RATIO, color="k", lw=1.5)
    ax.set_xticks(range(len(names)), [n.replace("cosine_", "") for n in names], fontsize=8)
    ax.set_yticks(range(len(summaries)), [s["name"] for s in summaries], fontsize=8)
    ax.set_title("finding 1 (≤ 0.05: small) and finding 3 (responses ↓/↑), calibrated laws")
    return fig


def plot_sensitivity(path: Path, summaries: Sequence[dict[str, Any]]) -> Path:
    """Write :func:`sensitivity_figure` to ``path`` and return it."""
    sensitivity_figure(summaries).savefig(path, dpi=DPI)
    return path
