"""Reading a baseline folder for its figures: rows, profiles, time axes, surveyed settlement.

Helpers of :mod:`track_env.plots.baseline_figures` (no drawing of curves here).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from track_env.io.results import RunFolder

N_CURVES = 8
"""Iterations drawn by the settlement-evolution figure (at most)."""


def as_folder(folder: RunFolder | str | Path) -> RunFolder:
    """``folder`` as a :class:`RunFolder`."""
    return folder if isinstance(folder, RunFolder) else RunFolder(folder)


def read_summary(folder: RunFolder) -> dict[str, Any]:
    """``summary.json`` of the run (empty if missing)."""
    if not folder.summary.is_file():
        return {}
    return json.loads(folder.summary.read_text(encoding="utf-8"))


def read_rows(folder: RunFolder) -> list[dict[str, float]]:
    """The rows of ``iterations.csv``; FileNotFoundError if there are none."""
    rows = folder.rows()
    if not rows:
        raise FileNotFoundError(f"no iterations in {folder.csv}")
    return rows


def column(rows: list[dict[str, float]], key: str) -> np.ndarray:
    """One column of the rows as floats (NaN where a row lacks it)."""
    return np.array([r.get(key, np.nan) for r in rows], dtype=float)


def title(summary: dict[str, Any], what: str) -> str:
    """Figure title: what is shown, the scenario and numerics, the horizon and progress."""
    parts = [what]
    if "scenario" in summary:
        parts.append(f"{summary['scenario']} ({summary.get('numerics', '?')} numerics)")
    if "horizon_years" in summary:
        done = "" if summary.get("finished") else f", unfinished at {summary['years']:.3g} y"
        parts.append(f"{summary['horizon_years']:g} y horizon{done}")
    return " — ".join(parts)


def years_label(years: float) -> str:
    """Service years for a legend: fixed notation from 0.01 y, scientific below."""
    if years >= 0.01:
        return f"{years:.3g} y"
    return f"{years:.1e} y"


def log_years_axis(ax: Axes, *, label: bool) -> None:
    """Make x a log axis in service years with grids (and its label, if ``label``)."""
    ax.set_xscale("log")
    ax.grid(True, which="major", alpha=0.3)
    ax.grid(True, which="minor", alpha=0.1)
    if label:
        ax.set_xlabel("service years (log scale, from one vehicle pass)")


def select_iterations(years: np.ndarray, n: int = N_CURVES) -> list[int]:
    """Indices of about ``n`` iterations spread over the years, log-spaced, first and last.

    The first iteration (≈ the initial profile) and the last are always included; the others
    are the iterations nearest (in log years) to targets spaced evenly in log years over the
    last three decades before the end (or from the first iteration, if that is later).

    Args:
        years: service years after each iteration (positive, increasing).
        n: the number of iterations wanted (at most; fewer if the run has fewer).

    Returns:
        Sorted, distinct indices into ``years``.
    """
    years = np.asarray(years, dtype=float)
    if len(years) <= n:
        return list(range(len(years)))
    lo = max(years[0], years[-1] * 1e-3)
    targets = np.geomspace(lo, years[-1], n - 1)
    log_y = np.log(np.maximum(years, 1e-300))
    picks = {0, len(years) - 1}
    for t in targets:
        picks.add(int(np.argmin(np.abs(log_y - np.log(t)))))
    return sorted(picks)


def active_span(x: np.ndarray, curves: list[np.ndarray], rel_tol: float) -> tuple[float, float]:
    """The x-range where any curve departs from its far-field (median) value by > rel_tol."""
    mask = np.zeros(len(x), dtype=bool)
    for y in curves:
        base = float(np.median(y))
        dev = np.abs(y - base)
        scale = float(np.max(dev, initial=0.0))
        if scale > 0:
            mask |= dev > rel_tol * scale
    if not np.any(mask):
        return float(x[0]), float(x[-1])
    idx = np.nonzero(mask)[0]
    return float(x[idx[0]]), float(x[idx[-1]])


def pass_years(rows: list[dict[str, float]]) -> np.ndarray:
    """Service years of the state each iteration's pass ran on (before its update)."""
    years = column(rows, "years")
    passes = column(rows, "passes")
    delta = column(rows, "delta_passes")
    per_pass = np.divide(years, passes, out=np.zeros_like(years), where=passes > 0)
    return np.maximum(years - delta * per_pass, 0.0)


def one_pass_years(rows: list[dict[str, float]]) -> float:
    """Service years of one vehicle pass (the left end of every time axis)."""
    last = rows[-1]
    return float(last["years"]) / float(last["passes"]) if last["passes"] > 0 else 0.0


def time_axis(ax: Axes, rows: list[dict[str, float]], t_end: float) -> None:
    """Log time axis from one pass (or the first update, if later) to past the end."""
    t_lo = max(float(rows[0]["years"]), one_pass_years(rows))
    ax.set_xlim(t_lo, max(t_end * 1.6, t_lo * 100))


def surveyed_settlement_m(profile: dict[str, np.ndarray], row: dict[str, float]) -> np.ndarray:
    """Settlement below the original level [m] (downward positive) after one iteration.

    Args:
        profile: the iteration's ``profiles/iter_NNNNN.npz`` (``settlement_m``: the model
            profile, relative to the undisturbed line).
        row: the same iteration's row of ``iterations.csv`` (``reference_settlement_mm``: the
            uniform settlement of the undisturbed line).

    Returns:
        ``settlement_m`` + the reference settlement, per subgrade spring.
    """
    return np.asarray(profile["settlement_m"]) + float(row["reference_settlement_mm"]) * 1e-3


def surveyed_max_mm(rows: list[dict[str, float]]) -> np.ndarray:
    """Largest surveyed settlement after each iteration [mm].

    The uniform part is the same everywhere, so it adds to the largest model settlement.
    """
    return column(rows, "max_settlement_mm") + column(rows, "reference_settlement_mm")
