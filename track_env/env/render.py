"""Rendering of the maintenance environment: an RGB image (matplotlib, off-screen) or text.

Both read the environment's public attributes only: ``sim``, ``state``, ``profile`` (static
rail and gap), ``design``, ``segments`` and ``last_pass``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["render_rgb", "render_text"]


def render_rgb(env: Any) -> np.ndarray:
    """Rail profile deviation, gap and peak subgrade stress along x as an (H, W, 3) uint8 image.

    Deviation = static rail − design, downward positive (the axis is inverted so a sag points
    down).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415 (only if asked)
    from matplotlib.figure import Figure  # noqa: PLC0415

    lay = env.sim.system.layout
    fig = Figure(figsize=(8, 5), dpi=80)
    canvas = FigureCanvasAgg(fig)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    dev = (env.profile.rail_displacement - env.design) * 1e3
    ax1.plot(lay.fastener_x, dev, color="tab:red", lw=1)
    ax1.invert_yaxis()
    ax1.set_ylabel("rail dev. [mm]")
    ax2.fill_between(lay.spring_x, 0, env.profile.gap * 1e3, color="tab:orange", step="mid")
    ax2.set_ylabel("gap [mm]")
    ax3.plot(lay.spring_x, env.last_pass.envelopes["subgrade_pressure_max_Pa"] / 1e3, lw=1)
    ax3.set_ylabel("stress [kPa]")
    ax3.set_xlabel("x [m]")
    for edge in env.segments.edges:
        for ax in (ax1, ax2, ax3):
            ax.axvline(edge, color="0.8", lw=0.5)
    ax1.set_xlim(env.segments.edges[0] - 5, env.segments.edges[-1] + 5)
    ax1.set_title(f"year {env.sim.years(env.state.passes):.2f}, iteration {env.state.iteration}")
    fig.tight_layout()
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def render_text(env: Any, segment_rows: np.ndarray) -> str:
    """A text summary: the last pass's indices and one row of features per segment.

    Args:
        env: the environment.
        segment_rows: ``(n_segments, 5)`` segment features (deviation, gap [mm], unsupported
            fraction, adjustment left [mm], stress [kPa]).
    """
    ind = env.last_pass.indices
    lines = [
        f"year {env.sim.years(env.state.passes):7.3f}  iteration {env.state.iteration}  "
        f"P_max {ind['wheel_rail_force_max_kN']:.1f} kN  unloading "
        f"{ind['wheel_unloading_rate']:.3f}  a_cb {ind['carbody_acceleration_max_ms2']:.2f} "
        "m/s²",
        "seg  dev[mm] gap[mm] unsup  left[mm] stress[kPa]",
    ]
    for k, row in enumerate(segment_rows):
        lines.append(
            f"{k:3d} {row[0]:8.2f} {row[1]:7.2f} {row[2]:5.2f} {row[3]:8.1f} {row[4]:10.1f}"
        )
    return "\n".join(lines)
