"""Figures of one vehicle pass (PNG, matplotlib's Agg renderer; no physics here).

Each function takes a :class:`~track_env.physics.PassResult` (optionally the
:class:`~track_env.physics.ScenarioConfig`, for the title) and an output folder, writes one
PNG there (created if missing) and returns its path (see :mod:`track_env.plots.figure`).

Sign convention of the model: vertical displacement is downward positive; the profile figure
inverts its y axis so that down is drawn down.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from track_env.plots.figure import WINDOW_STYLE, mark_window, new_figure, save

if TYPE_CHECKING:
    from track_env.physics import PassResult, ScenarioConfig

__all__ = [
    "ENVELOPES_PNG",
    "STATIC_PROFILE_PNG",
    "WHEEL_FORCES_PNG",
    "plot_envelopes",
    "plot_pass",
    "plot_static_profile",
    "plot_wheel_forces",
    "static_profile_figure",
]

WHEEL_FORCES_PNG = "wheel_forces.png"
"""File name written by :func:`plot_wheel_forces`."""

STATIC_PROFILE_PNG = "static_profile.png"
"""File name written by :func:`plot_static_profile`."""

ENVELOPES_PNG = "envelopes.png"
"""File name written by :func:`plot_envelopes`."""


def _title(
    result: PassResult, config: ScenarioConfig | None, what: str, *, speed: bool = True
) -> str:
    """Figure title: what is shown, the scenario (if known) and, for the pass, the speed."""
    parts = [what]
    if config is not None:
        parts.append(f"{config.name} ({config.numerics.name} numerics)")
    if speed:
        parts.append(f"{result.speed_kmh:g} km/h")
    return " — ".join(parts)


def plot_wheel_forces(
    result: PassResult, out_dir: str | Path, config: ScenarioConfig | None = None
) -> Path:
    """Wheel–rail forces of the four wheelsets and car-body acceleration against time.

    The top panel shows the four contact forces [kN] with the static wheel load as a dashed
    line; the bottom panel the car-body vertical acceleration [m/s²]. The time span in which
    the front wheelset is inside the evaluation window is shaded.

    The bottom panel shows the car body's acceleration at its centre and above both bogie
    pivots (bounce ± l_c × pitch); the index ``carbody_acceleration_max_ms2`` is the largest
    of these three while either bogie is inside the evaluation window.

    Args:
        result: the pass (uses ``history`` ``time_s``, ``x_front_m``, ``wheel_rail_force_N``,
            ``carbody_acceleration_ms2`` and ``indices["static_wheel_load_kN"]``).
        out_dir: folder to write ``wheel_forces.png`` into (created if missing).
        config: the scenario, for the title (optional).

    Returns:
        The path of the PNG.
    """
    h = result.history
    t = np.asarray(h["time_s"])
    forces_kn = np.asarray(h["wheel_rail_force_N"]) / 1e3
    acc = np.asarray(h["carbody_acceleration_ms2"])
    fig, (ax_f, ax_a) = new_figure(2, 6.5)

    x_front = np.asarray(h["x_front_m"])
    if len(t) > 1 and np.all(np.diff(x_front) > 0):
        t0, t1 = np.interp(result.window, x_front, t)
        if t1 > t0:
            for ax, lab in ((ax_f, True), (ax_a, False)):
                ax.axvspan(
                    t0, t1, label="front wheelset in window" if lab else None, **WINDOW_STYLE
                )

    for j in range(forces_kn.shape[1]):
        ax_f.plot(t, forces_kn[:, j], lw=1.0, label=f"wheelset {j + 1}")
    p0 = result.indices["static_wheel_load_kN"]
    ax_f.axhline(p0, color="k", ls="--", lw=1.0, label=f"static wheel load {p0:.1f} kN")
    ax_f.set_ylabel("wheel–rail force [kN]")
    ax_f.legend(loc="best", fontsize="small", ncol=3)
    ax_f.grid(True, alpha=0.3)
    ax_f.set_title(_title(result, config, "Wheel–rail forces"))

    ax_a.plot(t, acc, color="tab:purple", lw=1.0, label="car body, at its centre")
    if "carbody_pitch_acceleration_rads2" in h and config is not None:
        pitch = np.asarray(h["carbody_pitch_acceleration_rads2"])
        lc = config.vehicle.half_bogie_spacing
        ax_a.plot(t, acc + lc * pitch, lw=0.8, color="tab:green", label="above front bogie")
        ax_a.plot(t, acc - lc * pitch, lw=0.8, color="tab:olive", label="above rear bogie")
        ax_a.legend(loc="best", fontsize="small", ncol=3)
    ax_a.axhline(0.0, color="k", lw=0.5)
    ax_a.set_xlabel("time [s]")
    ax_a.set_ylabel("car-body acceleration\n[m/s²] (downward positive)")
    ax_a.grid(True, alpha=0.3)
    if len(t) > 1:
        ax_a.set_xlim(t[0], t[-1])
    return save(fig, out_dir, WHEEL_FORCES_PNG)


def static_profile_figure(result: PassResult, config: ScenarioConfig | None = None) -> Figure:
    """The figure of :func:`plot_static_profile`, not written."""
    e = result.envelopes
    xs = np.asarray(e["spring_x_m"])
    xf = np.asarray(e["fastener_x_m"])
    settle = np.asarray(e["settlement_m"]) * 1e3
    rail = np.asarray(e["static_rail_m"]) * 1e3
    slab = np.asarray(e["static_slab_m"]) * 1e3
    gap = np.asarray(e["static_gap_m"]) * 1e3
    lost = gap > 0.0
    fig, (ax_p, ax_r, ax_g) = new_figure(3, 8.0)
    for ax, lab in ((ax_p, True), (ax_r, False), (ax_g, False)):
        mark_window(ax, result.window, label=lab)

    ax_p.plot(xs, settle, color="tab:brown", lw=1.5, label="settlement s(x)")
    ax_p.plot(xs, slab, color="tab:blue", lw=1.0, ls="--", label="concrete layer (static)")
    if np.any(lost):
        ax_p.fill_between(
            xs, slab, settle, where=lost, color="tab:orange", alpha=0.5, label="gap (contact lost)"
        )
    ax_p.invert_yaxis()
    ax_p.set_ylabel("displacement [mm]\n(downward positive,\ndown is down)")
    ax_p.legend(loc="best", fontsize="small")
    ax_p.grid(True, alpha=0.3)
    ax_p.set_title(_title(result, config, "Static state under self-weight", speed=False))

    # the layer is given at the springs; the rail at the fasteners
    compression = rail - np.interp(xf, xs, slab)
    ax_r.plot(xf, compression, color="tab:red", lw=1.0, label="rail − concrete layer")
    ax_r.axhline(0.0, color="k", lw=0.5)
    ax_r.invert_yaxis()
    ax_r.set_ylabel("rail relative to layer [mm]\n(fastener compression,\ndownward positive)")
    ax_r.legend(loc="best", fontsize="small")
    ax_r.grid(True, alpha=0.3)

    ax_g.fill_between(xs, 0.0, gap, color="tab:orange", alpha=0.7, step="mid")
    ax_g.plot(xs, gap, color="tab:orange", lw=1.0, drawstyle="steps-mid")
    ax_g.set_ylim(bottom=0.0, top=max(float(np.max(gap, initial=0.0)) * 1.1, 1e-3))
    ax_g.set_ylabel("gap layer–subgrade [mm]")
    ax_g.set_xlabel("position along the track x [m]")
    ax_g.grid(True, alpha=0.3)
    ax_g.set_xlim(min(xs[0], xf[0]), max(xs[-1], xf[-1]))
    return fig


def plot_static_profile(
    result: PassResult, out_dir: str | Path, config: ScenarioConfig | None = None
) -> Path:
    """The static state under self-weight along the track: layer, rail, gap (three panels).

    Settlement and layer displacement are ~10 mm while the rail sits a fraction of a
    millimetre above the layer (the fastener compression), so one shared scale shows three
    overlapping lines. Each panel therefore gets the scale of what it shows:

    * top: settlement s(x) and the static concrete-layer (slab) displacement [mm], downward
      positive with the y axis inverted (down is down); the gap between layer and settled
      subgrade is shaded where contact is lost;
    * middle: the rail relative to the layer, rail − layer at each fastener [mm] (downward
      positive: > 0 where the fastener is compressed);
    * bottom: the gap layer–subgrade [mm].

    The title names no speed: the static state does not depend on it.

    Args:
        result: the pass (uses ``envelopes`` ``spring_x_m``, ``fastener_x_m``,
            ``settlement_m``, ``static_rail_m``, ``static_slab_m``, ``static_gap_m`` and
            ``window``).
        out_dir: folder to write ``static_profile.png`` into (created if missing).
        config: the scenario, for the title (optional).

    Returns:
        The path of the PNG.
    """
    return save(static_profile_figure(result, config), out_dir, STATIC_PROFILE_PNG)


def plot_envelopes(
    result: PassResult, out_dir: str | Path, config: ScenarioConfig | None = None
) -> Path:
    """Envelopes over the pass along the track: subgrade pressure and fastener force.

    Top panel: the largest and smallest subgrade pressure [kPa] at each subgrade spring
    (compression positive; zero where contact is lost). Bottom panel: the largest fastener
    force [kN] at each fastener. The evaluation window is shaded.

    Args:
        result: the pass (uses ``envelopes`` ``spring_x_m``, ``fastener_x_m``,
            ``subgrade_pressure_max_Pa``, ``subgrade_pressure_min_Pa``,
            ``fastener_force_max_N`` and ``window``).
        out_dir: folder to write ``envelopes.png`` into (created if missing).
        config: the scenario, for the title (optional).

    Returns:
        The path of the PNG.
    """
    e = result.envelopes
    xs = np.asarray(e["spring_x_m"])
    xf = np.asarray(e["fastener_x_m"])
    p_max = np.asarray(e["subgrade_pressure_max_Pa"]) / 1e3
    p_min = np.asarray(e["subgrade_pressure_min_Pa"]) / 1e3
    f_max = np.asarray(e["fastener_force_max_N"]) / 1e3
    fig, (ax_p, ax_f) = new_figure(2, 6.5)
    for ax, lab in ((ax_p, True), (ax_f, False)):
        mark_window(ax, result.window, label=lab)

    ax_p.fill_between(xs, p_min, p_max, color="tab:green", alpha=0.2)
    ax_p.plot(xs, p_max, color="tab:green", lw=1.2, label="max over the pass")
    ax_p.plot(xs, p_min, color="tab:olive", lw=1.0, ls="--", label="min over the pass")
    ax_p.set_ylabel("subgrade pressure [kPa]")
    ax_p.legend(loc="best", fontsize="small")
    ax_p.grid(True, alpha=0.3)
    ax_p.set_title(_title(result, config, "Envelopes over the pass"))

    ax_f.plot(xf, f_max, color="tab:red", lw=1.2, label="max fastener force")
    ax_f.set_ylabel("fastener force [kN]")
    ax_f.set_xlabel("position along the track x [m]")
    ax_f.legend(loc="best", fontsize="small")
    ax_f.grid(True, alpha=0.3)
    ax_f.set_xlim(min(xs[0], xf[0]), max(xs[-1], xf[-1]))
    return save(fig, out_dir, ENVELOPES_PNG)


def plot_pass(result: PassResult, config: ScenarioConfig | None, out_dir: str | Path) -> list[Path]:
    """All figures of one pass.

    Args:
        result: the pass.
        config: the scenario, for the titles (``None`` leaves the scenario name out).
        out_dir: folder to write the PNGs into (created if missing).

    Returns:
        The paths of ``wheel_forces.png``, ``static_profile.png`` and ``envelopes.png``.
    """
    return [
        plot_wheel_forces(result, out_dir, config),
        plot_static_profile(result, out_dir, config),
        plot_envelopes(result, out_dir, config),
    ]
