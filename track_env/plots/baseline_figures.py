"""Figures of a long-term baseline run, read from its result folder (PNG; no physics here).

Each function reads a run folder written by :func:`track_env.baseline.run_baseline`
(``iterations.csv``, ``profiles/iter_NNNNN.npz`` and, for the titles, ``summary.json``),
writes one PNG into an output folder (created if missing) and returns its path. Figures are
built with :class:`matplotlib.figure.Figure` on an Agg canvas (:mod:`track_env.plots.figure`);
the ``*_figure`` functions return the figure without writing it (for tests and notebooks).

Time axes are logarithmic in service years: the self-adaptive ΔN grows by many orders of
magnitude, so most iterations lie in the first hours of traffic. They start at one vehicle
pass (:func:`one_pass_years`): the first updates add fractions of a pass (ΔN from 1e-8), whose
"years" (1e-14) mean nothing to a reader and would stretch the axis over 14 decades.

Settlement is shown as a surveyor would measure it (:func:`surveyed_settlement_m`): the model
carries it relative to the pinned beam ends (the undisturbed line), so a trough that settles
less than the line around it seems to rise; adding back the uniform settlement of the line
(``reference_settlement_mm``) gives the settlement below the original level, which never
decreases without maintenance.

Two kinds of quantities are plotted against time, at different instants:

* what an update produced (settlement, static gap, unsupported length; the ``*_after_*``
  columns) is plotted at the years *after* the update (``years``);
* the indices of an iteration's vehicle pass (the ``pass_*`` columns) belong to the state
  *before* its update, so they are plotted at ``years − delta_passes / passes_per_year``; the
  first pass (on the untrafficked track, 0 years) is drawn as a dashed horizontal line, and
  the pass on the final state (``summary.json`` ``final_indices``) as the last point.

Sign convention: settlement and displacement are downward positive; profile figures invert
their y axis so that down is drawn down.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from track_env.io.results import RunFolder
from track_env.plots.baseline_data import (
    active_span,
    as_folder,
    column,
    log_years_axis,
    one_pass_years,
    pass_years,
    read_rows,
    read_summary,
    select_iterations,
    surveyed_max_mm,
    surveyed_settlement_m,
    time_axis,
    title,
    years_label,
)
from track_env.plots.figure import new_figure, save

__all__ = [
    "GAP_EVOLUTION_PNG",
    "INDICES",
    "INDICES_EVOLUTION_PNG",
    "SETTLEMENT_EVOLUTION_PNG",
    "gap_evolution_figure",
    "indices_evolution_figure",
    "one_pass_years",
    "plot_baseline",
    "plot_gap_evolution",
    "plot_indices_evolution",
    "plot_settlement_evolution",
    "select_iterations",
    "settlement_evolution_figure",
    "surveyed_settlement_m",
]

SETTLEMENT_EVOLUTION_PNG = "settlement_evolution.png"
"""File name written by :func:`plot_settlement_evolution`."""

GAP_EVOLUTION_PNG = "gap_evolution.png"
"""File name written by :func:`plot_gap_evolution`."""

INDICES_EVOLUTION_PNG = "indices_evolution.png"
"""File name written by :func:`plot_indices_evolution`."""

INDICES: tuple[tuple[str, str], ...] = (
    ("wheel_rail_force_max_kN", "max wheel–rail force [kN]"),
    ("wheel_unloading_rate", "wheel unloading rate [–]"),
    ("carbody_acceleration_max_ms2", "max car-body acceleration [m/s²]"),
    ("subgrade_stress_max_kPa", "max subgrade stress [kPa]"),
    ("fastener_force_max_kN", "max fastener force [kN]"),
    ("rail_chord10m_offset_max_mm", "max rail 10 m chord offset [mm]"),
)
"""Pass indices drawn by :func:`plot_indices_evolution` (name without ``pass_``, label)."""

_ZONE_STYLE = {"color": "0.94", "zorder": 0}


# --------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------


def settlement_evolution_figure(folder: RunFolder | str | Path) -> Figure:
    """The figure of :func:`plot_settlement_evolution`, not written."""
    folder = as_folder(folder)
    profiles = folder.load_profiles()
    if not profiles:
        raise FileNotFoundError(f"no profiles in {folder.profiles}")
    rows = read_rows(folder)
    profiles = profiles[: len(rows)]  # profile i and row i are both iteration i + 1
    years = np.array([float(p["years"]) for p in profiles])
    picks = select_iterations(years)
    xs = np.asarray(profiles[0]["spring_x_m"])
    xf = np.asarray(profiles[0]["fastener_x_m"])
    settle = [surveyed_settlement_m(profiles[i], rows[i]) * 1e3 for i in picks]
    rail = [
        np.asarray(profiles[i]["rail_profile_m"]) * 1e3 + float(rows[i]["reference_settlement_mm"])
        for i in picks
    ]

    fig, (ax_s, ax_r) = new_figure(2, 7.0, width=12.0)
    changed = np.abs(np.asarray(profiles[-1]["settlement_m"]) - profiles[0]["settlement_m"]) > 0
    if np.any(changed):
        idx = np.nonzero(changed)[0]
        half = 0.5 * float(np.min(np.diff(xs))) if len(xs) > 1 else 0.0
        for ax, lab in ((ax_s, True), (ax_r, False)):
            ax.axvspan(
                xs[idx[0]] - half,
                xs[idx[-1]] + half,
                label="settlement updated (evaluation zone)" if lab else None,
                **_ZONE_STYLE,
            )
    one_pass = one_pass_years(rows)
    colours = [colormaps["viridis"](v) for v in np.linspace(0.0, 0.9, len(picks))]
    for i, s, r, c in zip(picks, settle, rail, colours, strict=True):
        when = "< 1 pass" if years[i] < one_pass else years_label(float(years[i]))
        label = f"{when} (iteration {i + 1})"
        ax_s.plot(xs, s, color=c, lw=1.3, label=label)
        ax_r.plot(xf, r, color=c, lw=1.3, label=label)

    lo_s, hi_s = active_span(xs, settle, 1e-3)
    lo_r, hi_r = active_span(xf, rail, 2e-2)
    lo, hi = min(lo_s, lo_r), max(hi_s, hi_r)
    margin = max(0.1 * (hi - lo), 2.0)
    ax_s.invert_yaxis()
    ax_s.set_ylabel("settlement below the original\nlevel [mm] (surveyed; down +)")
    ax_s.legend(
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize="small",
        title="after",
        title_fontsize="small",
    )
    ax_s.grid(True, alpha=0.3)
    ax_s.set_title(title(read_summary(folder), "Settlement and static rail level over the years"))
    ax_r.invert_yaxis()
    ax_r.set_ylabel("static rail level below the\noriginal level [mm] (down +)")
    ax_r.set_xlabel(
        "position along the track x [m]  (both panels include the uniform settlement of the "
        "line, reference_settlement_mm)"
    )
    ax_r.grid(True, alpha=0.3)
    ax_r.set_xlim(max(lo - margin, min(xs[0], xf[0])), min(hi + margin, max(xs[-1], xf[-1])))
    return fig


def plot_settlement_evolution(folder: RunFolder | str | Path, out_dir: str | Path) -> Path:
    """Surveyed settlement and static rail level along x after selected iterations.

    About eight iterations spread (log-evenly) over the run are drawn, coloured from early
    (dark) to late (light), each labelled with its service years ("< 1 pass" for the first
    updates). Top panel: the settlement below the original level [mm]
    (:func:`surveyed_settlement_m`: the model profile plus the uniform settlement of the
    line); bottom panel: the static rail level under self-weight [mm], with the same uniform
    part added. Both are downward positive with the y axis inverted. The x range is trimmed
    to where the profiles depart from their far-field values, plus a margin. The shaded span
    is where the settlement changed during the run: the columns that the loop advances (the
    evaluation zone; columns outside it keep their initial settlement).

    Args:
        folder: the run folder (uses ``profiles/iter_*.npz``, ``iterations.csv`` and
            ``summary.json``).
        out_dir: folder to write ``settlement_evolution.png`` into (created if missing).

    Returns:
        The path of the PNG.

    Raises:
        FileNotFoundError: the folder holds no profiles or no iterations.
    """
    return save(settlement_evolution_figure(folder), out_dir, SETTLEMENT_EVOLUTION_PNG)


def gap_evolution_figure(folder: RunFolder | str | Path) -> Figure:
    """The figure of :func:`plot_gap_evolution`, not written."""
    folder = as_folder(folder)
    rows = read_rows(folder)
    years = column(rows, "years")
    length = column(rows, "unsupported_length_after_m")
    gap = column(rows, "gap_max_after_mm")
    fig, (ax_l, ax_s) = new_figure(2, 7.0)

    c_len, c_gap = "tab:blue", "tab:orange"
    ax_g = ax_l.twinx()
    ax_l.plot(years, length, color=c_len, lw=1.3, marker=".", ms=3, label="unsupported length")
    ax_g.plot(years, gap, color=c_gap, lw=1.3, marker=".", ms=3, label="max gap")
    first = rows[0]
    if "pass_unsupported_length_m" in first:
        ax_l.axhline(first["pass_unsupported_length_m"], color=c_len, ls="--", lw=0.8)
    if "pass_gap_max_mm" in first:
        ax_g.axhline(first["pass_gap_max_mm"], color=c_gap, ls="--", lw=0.8)
    ax_l.set_ylabel("unsupported length [m]", color=c_len)
    ax_g.set_ylabel("max gap layer–subgrade [mm]", color=c_gap)
    ax_l.tick_params(axis="y", colors=c_len)
    ax_g.tick_params(axis="y", colors=c_gap)
    ax_l.set_ylim(bottom=0.0, top=max(float(np.nanmax(length)) * 1.15, 1.0))
    ax_g.set_ylim(bottom=0.0, top=max(float(np.nanmax(gap)) * 1.15, 1e-3))
    handles = [
        *ax_l.get_lines()[:1],
        *ax_g.get_lines()[:1],
        Line2D([], [], color="0.4", ls="--", lw=0.8, label="untrafficked (0 y)"),
    ]
    ax_l.legend(handles=handles, loc="lower left", fontsize="small")
    log_years_axis(ax_l, label=False)
    ax_l.set_title(title(read_summary(folder), "Contact loss over the years"))

    curves = (
        (surveyed_max_mm(rows), {"color": "tab:brown", "lw": 1.3}, "max settlement (surveyed)"),
        (
            column(rows, "max_total_settlement_mm"),
            {"color": "tab:red", "lw": 1.0, "ls": "-."},
            "max settlement added by traffic",
        ),
        (
            column(rows, "reference_settlement_mm"),
            {"color": "k", "lw": 1.0, "ls": "--"},
            "uniform settlement of the undisturbed line",
        ),
    )
    for values, style, label in curves:
        ax_s.plot(years, values, label=label, **style)
    ax_s.set_ylabel("settlement below the\noriginal level [mm]")
    ax_s.set_ylim(bottom=0.0)
    ax_s.legend(loc="best", fontsize="small")
    log_years_axis(ax_s, label=True)
    time_axis(ax_s, rows, float(years[-1]))
    return fig


def plot_gap_evolution(folder: RunFolder | str | Path, out_dir: str | Path) -> Path:
    """Unsupported length, largest gap and settlements against service years (log).

    Top panel: the static unsupported length [m] (``unsupported_length_after_m``, left axis)
    and the largest static gap between concrete layer and subgrade [mm]
    (``gap_max_after_mm``, right axis) after each update; dashed lines give both on the
    untrafficked track (the first pass's ``unsupported_length_m`` and ``gap_max_mm``).
    Bottom panel [mm]: the largest surveyed settlement (model profile plus the uniform part),
    the largest settlement traffic added to a column (``max_total_settlement_mm``) and the
    uniform settlement of the undisturbed line (``reference_settlement_mm``). The time axis
    starts at one pass.

    Args:
        folder: the run folder (uses ``iterations.csv`` and ``summary.json``).
        out_dir: folder to write ``gap_evolution.png`` into (created if missing).

    Returns:
        The path of the PNG.

    Raises:
        FileNotFoundError: the folder holds no iterations.
    """
    return save(gap_evolution_figure(folder), out_dir, GAP_EVOLUTION_PNG)


def indices_evolution_figure(folder: RunFolder | str | Path) -> Figure:
    """The figure of :func:`plot_indices_evolution`, not written."""
    folder = as_folder(folder)
    rows = read_rows(folder)
    summary = read_summary(folder)
    final = summary.get("final_indices") or {}
    t_pass = pass_years(rows)
    t_end = float(summary.get("years", column(rows, "years")[-1]))
    later = t_pass > 0

    fig = Figure(figsize=(12.0, 6.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = list(fig.subplots(2, 3, sharex=True, squeeze=False).ravel())
    for ax, (name, label) in zip(axes, INDICES, strict=True):
        values = column(rows, f"pass_{name}")
        t, v = t_pass[later], values[later]
        end = final.get(name)
        if end is not None:
            t, v = np.append(t, t_end), np.append(v, end)
        ax.plot(t, v, color="tab:blue", lw=1.2, marker=".", ms=3, label="pass of an iteration")
        if np.isfinite(values[0]):
            ax.axhline(values[0], color="0.4", ls="--", lw=0.8, label="untrafficked (0 y)")
        if end is not None:
            ax.plot([t_end], [end], "s", color="tab:red", ms=4, zorder=3, label="final state")
        ax.set_title(label, fontsize="medium")
        log_years_axis(ax, label=ax in axes[3:])
    time_axis(axes[0], rows, t_end)  # the axes share x
    axes[0].legend(loc="best", fontsize="x-small")
    fig.suptitle(title(summary, "Dynamic indices of the passes over the years"))
    return fig


def plot_indices_evolution(folder: RunFolder | str | Path, out_dir: str | Path) -> Path:
    """The dynamic indices of each iteration's pass against service years (log), 2 × 3 panels.

    Each panel is one index of :data:`INDICES`. An iteration's pass ran on the state before
    its update, so it is drawn at those years; the first pass (untrafficked track, 0 years)
    is a dashed line, and the pass on the final state (``final_indices`` of
    ``summary.json``, if the run finished) is the last point, marked with a square. The time
    axis starts at one pass.

    Args:
        folder: the run folder (uses ``iterations.csv`` and ``summary.json``).
        out_dir: folder to write ``indices_evolution.png`` into (created if missing).

    Returns:
        The path of the PNG.

    Raises:
        FileNotFoundError: the folder holds no iterations.
    """
    return save(indices_evolution_figure(folder), out_dir, INDICES_EVOLUTION_PNG)


def plot_baseline(folder: RunFolder | str | Path, out_dir: str | Path) -> list[Path]:
    """All figures of a baseline run.

    Args:
        folder: the run folder.
        out_dir: folder to write the PNGs into (created if missing).

    Returns:
        The paths of ``settlement_evolution.png``, ``gap_evolution.png`` and
        ``indices_evolution.png``.
    """
    return [
        plot_settlement_evolution(folder, out_dir),
        plot_gap_evolution(folder, out_dir),
        plot_indices_evolution(folder, out_dir),
    ]
