"""``comparison.png`` of the paper-baseline study: profile change, unsupported length, stress."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from track_env.plots.figure import DPI
from track_env.studies.paper_baseline.collect import ScenarioResult

__all__ = ["COMPARISON_PNG", "comparison_figure", "plot_comparison"]

COMPARISON_PNG = "comparison.png"
"""File name the study writes :func:`plot_comparison` to."""


def comparison_figure(results: Sequence[ScenarioResult], numerics: str, years: float) -> Figure:
    """The figure of :func:`plot_comparison`, not written."""
    fig = Figure(figsize=(15, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax_p, ax_u, ax_s = fig.subplots(1, 3)
    positive = [y for r in results for y in r.series.years_after if y > 0]
    lin = min(positive) if positive else 1e-6
    for r in results:
        prof = r.profile
        inside = np.asarray(prof.in_window)
        x = np.asarray(prof.x_from_centre_m)[inside]
        (line,) = ax_p.plot(x, np.asarray(prof.change_mm)[inside], label=r.scenario)
        s = r.series
        ax_u.step(
            [0.0, *s.years_after],
            [r.initial["unsupported_length_m"], *s.unsupported_length_after_m],
            where="post",
            color=line.get_color(),
            label=r.scenario,
        )
        ax_s.plot(
            s.years_of_pass,
            s.subgrade_stress_max_kPa,
            marker=".",
            ms=3,
            color=line.get_color(),
            label=r.scenario,
        )
    ax_p.axhline(0.0, color="k", lw=0.5)
    ax_p.set_xlabel("x − wave centre [m]")
    ax_p.set_ylabel("settlement change, final − initial [mm] (down +)")
    ax_p.set_title(f"model settlement profile change after {years:g} years")
    ax_p.legend(fontsize=7)
    for ax in (ax_u, ax_s):
        ax.set_xscale("symlog", linthresh=lin)
        ax.set_xlim(0.0, years * 1.5)
        ax.set_xlabel(f"years (symmetric log; linear below {lin:.1e})")
        ax.grid(True, which="major", alpha=0.3)
    ax_u.set_ylabel("unsupported length (static) [m]")
    ax_u.set_title("unsupported length")
    ax_s.set_ylabel("peak subgrade stress of the pass [kPa]")
    ax_s.set_title("peak subgrade stress")
    fig.suptitle(f"No-maintenance baseline ({numerics} numerics)")
    return fig


def plot_comparison(
    path: Path, results: Sequence[ScenarioResult], numerics: str, years: float
) -> Path:
    """Profile change along x; unsupported length and peak stress versus years (symlog).

    Args:
        path: the PNG to write (its folder is created).
        results: the scenario results.
        numerics: numerics preset, for the title.
        years: horizon [years], for the title and the x range.

    Returns:
        ``path``.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    comparison_figure(results, numerics, years).savefig(path, dpi=DPI)
    return path
