"""Figures of an evaluation: ``comparison.png`` (policies side by side), ``interventions.png``.

Units. Costs are in the env config's cost unit, an *assumed* monetary unit (the figures of
``configs/env`` set orders of magnitude, not prices), labelled :data:`COST_UNIT`; the return
is −cost × ``reward_scale``, dimensionless. Costs cannot be negative and returns cannot be
positive, so the confidence bars of :func:`error_bars` are cut at 0 on that side.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.episodes import METRICS, EpisodeResult
from agents.stats import MetricSummary

__all__ = ["BOUNDS", "COST_UNIT", "UNITS", "error_bars", "plot_comparison", "plot_interventions"]

COST_UNIT = "cost units, assumed"
"""Axis-label unit of costs: the env's cost unit is an assumed monetary unit."""

UNITS: dict[str, str] = {
    "return": "−cost × reward_scale, dimensionless",
    "maintenance_cost": COST_UNIT,
    "ride_quality_cost": COST_UNIT,
    "safety_cost": COST_UNIT,
    "total_cost": COST_UNIT,
    "safety_violations": "per episode",
    "interventions": "segments per episode",
    "possessions": "steps per episode",
    "invalid_actions": "per episode",
    "steps": "per episode",
    "years": "year",
}
"""Unit of each metric of :data:`agents.episodes.METRICS`."""

BOUNDS: dict[str, tuple[float | None, float | None]] = {
    "return": (None, 0.0),
    **{m: (0.0, None) for m in METRICS if m != "return"},
}
"""Physical bounds of each metric (low, high); ``None``: unbounded."""

COMPARISON_PANELS = ("return", "maintenance_cost", "ride_quality_cost", "safety_cost")

_MARKERS = {1: ("tab:blue", "^"), 2: ("tab:orange", "s"), 3: ("tab:red", "D")}


def _pyplot() -> Any:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return plt


def error_bars(
    summaries: Sequence[MetricSummary], metric: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Means and asymmetric 95 % bars that stay within the metric's bounds.

    Args:
        summaries: one summary per policy.
        metric: the metric (its :data:`BOUNDS` apply).

    Returns:
        ``(means, below, above)``: bar heights and the bars' lengths below and above them
        (≥ 0; 0 where the interval is undefined, n = 1). ``mean - below`` is never under the
        metric's lower bound, ``mean + above`` never over its upper one.
    """
    lo, hi = BOUNDS.get(metric, (None, None))
    means = np.array([s.mean for s in summaries], dtype=np.float64)
    half = np.nan_to_num(np.array([s.half_width for s in summaries], dtype=np.float64))
    low, high = means - half, means + half
    if lo is not None:
        low = np.maximum(low, lo)
    if hi is not None:
        high = np.minimum(high, hi)
    return means, np.maximum(means - low, 0.0), np.maximum(high - means, 0.0)


def _bounded_ylim(ax: Any, metric: str, tops: np.ndarray, bottoms: np.ndarray) -> None:
    """No axis range beyond a metric's bound (a cost axis starts at 0, a return axis ends there)."""
    lo, hi = BOUNDS.get(metric, (None, None))
    if lo is not None:
        peak = float(np.max(tops, initial=lo))
        ax.set_ylim(lo, peak * 1.08 if peak > lo else lo + 1.0)
    elif hi is not None:
        low = float(np.min(bottoms, initial=hi))
        ax.set_ylim(low * 1.08 if low < hi else hi - 1.0, hi)


def plot_comparison(
    summary: Mapping[str, Mapping[str, MetricSummary]], n_episodes: int, path: str | Path
) -> Path:
    """Bar charts of return and the cost components per policy, with 95 % CI bars.

    Args:
        summary: per policy and metric, the summary (:meth:`EvaluationResults.summary`).
        n_episodes: episodes per policy (for the title).
        path: the PNG to write.

    Returns:
        ``path``.
    """
    plt = _pyplot()
    labels = list(summary)
    x = np.arange(len(labels))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    colours = [colours[i % len(colours)] for i in range(len(labels))]
    fig, axes = plt.subplots(
        1,
        len(COMPARISON_PANELS),
        figsize=(3.3 * len(COMPARISON_PANELS) + 1, 4.2),
        layout="constrained",
    )
    for ax, metric in zip(axes, COMPARISON_PANELS, strict=True):
        means, below, above = error_bars([summary[p][metric] for p in labels], metric)
        ax.bar(x, means, yerr=np.vstack([below, above]), capsize=4, color=colours)
        ax.set_xticks(x, labels, rotation=30, ha="right")
        ax.set_title(METRICS[metric], fontsize=10)
        ax.set_ylabel(f"{METRICS[metric]} [{UNITS[metric]}]", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        ax.axhline(0.0, color="k", lw=0.6)
        _bounded_ylim(ax, metric, means + above, means - below)
    fig.suptitle(
        f"{n_episodes} episodes per policy: mean and 95 % CI (Student t, cut at 0 where "
        "a cost cannot be negative or a return positive)",
        fontsize=10,
    )
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _heat_panel(ax: Any, fig: Any, ep: EpisodeResult, panel: tuple, x_of: Any, edges: Any) -> None:
    """One heat map (deviation or gap per segment and decision) with the work as markers."""
    values, label, cmap, shown = panel
    n = values.shape[1]
    vmax = max(float(np.max(values, initial=0.0)), 1.0)
    mesh = ax.pcolormesh(edges, np.arange(n + 1) - 0.5, values.T, cmap=cmap, vmin=0.0, vmax=vmax)
    fig.colorbar(mesh, ax=ax, label=f"{label}\nat decision", pad=0.01)
    for choice, name in shown.items():
        t_idx, seg = np.nonzero(ep.applied == choice)
        if not t_idx.size:
            continue
        colour, marker = _MARKERS[choice]
        ax.scatter(
            x_of(t_idx),
            seg,
            c=colour,
            marker=marker,
            s=26,
            edgecolors="k",
            linewidths=0.4,
            label=f"{name} ({t_idx.size})",
            zorder=3,
        )
    ax.set_ylabel("segment")
    ax.set_yticks(range(n))
    ax.set_ylim(-0.5, n - 0.5)


def _mark_safety(axes: Sequence[Any], ep: EpisodeResult, x_of: Any) -> int:
    """Red dashed lines at the steps with a safety cost (a limit exceeded); returns their count."""
    events = np.nonzero(ep.cost_safety > 0.0)[0]
    for k, t in enumerate(events):
        for j, ax in enumerate(axes):
            label = "safety limit exceeded" if k == 0 and j == 0 else None
            ax.axvline(float(x_of(np.array([t]))[0]), color="red", ls="--", lw=1.2, label=label)
    return int(events.size)


def _cost_panel(bx: Any, ep: EpisodeResult, x_cost: np.ndarray) -> None:
    total = ep.cost_maintenance + ep.cost_ride_quality + ep.cost_safety
    for values, label, colour in (
        (ep.cost_maintenance, "maintenance", "tab:blue"),
        (ep.cost_ride_quality, "ride quality", "tab:orange"),
        (ep.cost_safety, "safety", "tab:purple"),  # red is the safety-event marker
        (total, "total", "k"),
    ):
        cum = np.concatenate([[0.0], np.cumsum(values)])
        bx.step(
            x_cost, cum, where="post", label=label, color=colour, ls="--" if colour == "k" else "-"
        )
    bx.set_ylabel(f"cumulative cost\n[{COST_UNIT}]")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8, loc="upper left")


def _years_axis(ax: Any, edges: np.ndarray, t_years: np.ndarray, steps: int) -> None:
    """Service years on the top axis of a decision-indexed plot (labels kept apart)."""
    from matplotlib.ticker import FixedLocator  # noqa: PLC0415

    top = ax.secondary_xaxis(
        "top",
        functions=(lambda s: np.interp(s, edges, t_years), lambda y: np.interp(y, t_years, edges)),
    )
    nice = np.array([0, 1e-3, 1e-2, 0.1, 1, 2, 5, 10, 20, 50, 100], dtype=float)
    ticks: list[float] = []
    gap = max(steps / 14.0, 1e-9)  # labels at least this many decisions apart
    for y in [*(y for y in nice if y < t_years[-1]), float(t_years[-1])]:
        if ticks and np.interp(y, t_years, edges) - np.interp(ticks[-1], t_years, edges) < gap:
            if y != t_years[-1]:
                continue
            ticks.pop()  # keep the horizon's label
        ticks.append(float(y))
    top.xaxis.set_major_locator(FixedLocator(ticks))
    top.set_xticklabels([f"{y:g}" for y in ticks], fontsize=7)
    top.set_xlabel("service years", fontsize=8)


def _episode_title(ep: EpisodeResult, n_events: int) -> str:
    """Policy, seed, the drawn initial condition (wrapped to fit) and the episode's outcome."""
    draws = ", ".join(f"{k} {v:.3g}" for k, v in ep.draws.items() if isinstance(v, float))
    head = textwrap.fill(f"{ep.policy}, seed {ep.seed} ({draws})", width=100)
    m = ep.metrics
    if n_events:
        first = float(ep.years_after[np.nonzero(ep.cost_safety > 0.0)[0][0]])
        safety = (
            f"safety limit exceeded at {first:.3g} years (episode ended), "
            f"safety cost {m['safety_cost']:.3g} [{COST_UNIT}]"
        )
    else:
        safety = "no safety limit exceeded"
    return (
        f"{head}\nreturn {m['return']:.3g}, {m['interventions']:.0f} interventions in "
        f"{m['possessions']:.0f} possessions, {safety}"
    )


def plot_interventions(ep: EpisodeResult, path: str | Path, time_axis: str = "step") -> Path:
    """One episode: the work done per segment over the years, safety events and costs.

    Top two panels: the observed profile deviation and gap per segment at each decision as
    heat maps, with the work done (after masks) as markers: re-shimming over the deviation,
    grouting over the gap ("both" in both). Steps with a safety cost (a limit exceeded,
    which ends the episode) are red dashed lines in every panel. Bottom: cumulative
    maintenance, ride-quality, safety and total cost.

    Args:
        ep: the episode.
        path: the PNG to write.
        time_axis: ``"step"``: decisions evenly spaced, service years on the top axis
            (the self-adaptive intervals are very short early on); ``"years"``: linear in
            service years.

    Returns:
        ``path``.

    Raises:
        ValueError: an unknown ``time_axis``.
    """
    if time_axis not in ("step", "years"):
        raise ValueError(f"time_axis = {time_axis!r}; allowed: 'step', 'years'")
    plt = _pyplot()
    steps = ep.applied.shape[0]
    t_years = np.concatenate([ep.years_before, ep.years_after[-1:]])  # cell edges
    by_step = time_axis == "step"
    edges = np.arange(steps + 1.0) if by_step else t_years

    def x_of(t_idx: np.ndarray) -> np.ndarray:
        return t_idx + 0.5 if by_step else ep.years_before[t_idx]

    fig, axes = plt.subplots(
        3,
        1,
        figsize=(9, 8.5),
        sharex=True,
        gridspec_kw={"height_ratios": [2, 2, 1.6]},
        layout="constrained",
    )
    panels = (
        (ep.deviation_mm, "profile deviation [mm]", "Blues", {1: "adjust", 3: "both"}),
        (ep.gap_mm, "gap [mm]", "Oranges", {2: "grout", 3: "both"}),
    )
    for ax, panel in zip(axes, panels, strict=False):
        _heat_panel(ax, fig, ep, panel, x_of, edges)
    n_events = _mark_safety(axes, ep, x_of)
    for ax in axes[:2]:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    _cost_panel(axes[2], ep, edges)
    fig.suptitle(_episode_title(ep, n_events), fontsize=9)
    if by_step:
        axes[2].set_xlabel("decision")
        _years_axis(axes[0], edges, t_years, steps)
    else:
        axes[2].set_xlabel("service years")
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
