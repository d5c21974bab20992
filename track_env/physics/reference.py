"""Plain dense-numpy reference implementation of one pass (for cross-checks and benchmarks).

The same model as :mod:`kernel`, written the obvious way: explicit modal-shape matrices at
the supports, ``np.sin`` at the wheels, a Python time loop. It is slow on purpose-free
grounds (no transforms, no fusion) and shares nothing with the kernel except the assembled
:class:`~track_env.physics.model.Model`, so agreement between the two checks the sine
transforms, the mode folding and the wheel recurrence.
"""

from __future__ import annotations

import math

import numpy as np

from track_env.physics.model import Model
from track_env.physics.params import GRAVITY
from track_env.physics.static import StaticState
from track_env.physics.system import IRREGULARITY_DX, TrackCondition, TrackSystem


def reference_pass(
    system: TrackSystem,
    speed_kmh: float,
    condition: TrackCondition | None = None,
    n_steps: int | None = None,
) -> dict[str, np.ndarray | float]:
    """Run a pass with dense numpy; returns wheel-force extremes, envelopes and final state.

    Args:
        system: the system (its model, layout and irregularity are used).
        speed_kmh: vehicle speed [km/h].
        condition: settlement and shims (default: the system's).
        n_steps: number of steps (default: the full pass as in ``TrackSystem.run_pass``).
    """
    m: Model = system.model
    lay = system.layout
    cond = system.condition if condition is None else condition
    dt = system.config.numerics.time_step
    speed = speed_kmh / 3.6
    x0 = lay.front_wheel_start
    if n_steps is None:
        n_steps = max(1, math.ceil((lay.front_wheel_end - x0) / (speed * dt)))
    start: StaticState = system.static_state(cond, vehicle_front_x=x0)
    yr_f = m.rail_shapes(lay.fastener_x)
    yb_f = m.slab_shapes(lay.fastener_x)
    yb_s = m.slab_shapes(lay.spring_x)
    kr = np.arange(1, lay.rail_modes + 1) * np.pi / lay.length
    eta_grid = IRREGULARITY_DX * np.arange(len(system.irregularity))
    rel = m.wheel_offsets - m.wheel_offsets[0]
    mass = m.vehicle_mass
    lc, lt = m.half_bogie_spacing, m.half_wheelbase
    settle, shims = np.asarray(cond.settlement), np.asarray(cond.shims)
    linear_gap = system.config.numerics.subgrade_contact == "linear_gap"
    # subgrade spring stiffness at each spring (a support stiffness profile, or all k_s)
    k_nodes = np.full(lay.n_springs, m.spring_k) if m.spring_factor is None else m.spring_stiffness
    w0, w1 = lay.window

    def accel(xv, vv, qr, vr, qb, vb, t):
        xw = x0 + rel + speed * t
        phi = m.rail_amp * np.sin(np.outer(xw, kr))
        z_rw = phi @ qr
        delta = xv[6:10] - z_rw - np.interp(xw, eta_grid, system.irregularity)
        p = np.where(delta > 0, np.abs(delta / m.hertz_g) ** 1.5, 0.0)
        rel_z = yr_f @ qr - yb_f @ qb + shims
        rel_v = yr_f @ vr - yb_f @ vb
        fp = m.fastener_k * rel_z + m.fastener_c * rel_v
        zb, vbs = yb_s @ qb, yb_s @ vb
        if linear_gap:
            fs = _linear_gap_forces(k_nodes, zb - settle, m.spring_c * vbs)
        else:
            fs = np.where(zb > settle, np.maximum(k_nodes * (zb - settle) + m.spring_c * vbs, 0), 0)
        ar = -m.rail_omega2 * qr + m.rail_weight - yr_f.T @ fp + phi.T @ p
        ab = -m.slab_omega2 * qb + m.slab_weight + yb_f.T @ fp - yb_s.T @ fs
        av = np.zeros(10)
        a_off = np.array([lc, -lc])
        f2 = m.secondary_k * (xv[0] + a_off * xv[1] - xv[[2, 4]]) + m.secondary_c * (
            vv[0] + a_off * vv[1] - vv[[2, 4]]
        )
        b_off = np.array([lt, -lt, lt, -lt])
        zt, bt = xv[[2, 2, 4, 4]], xv[[3, 3, 5, 5]]
        vt, wt = vv[[2, 2, 4, 4]], vv[[3, 3, 5, 5]]
        f1 = m.primary_k * (zt + b_off * bt - xv[6:10]) + m.primary_c * (vt + b_off * wt - vv[6:10])
        av[0] = (mass[0] * GRAVITY - f2.sum()) / mass[0]
        av[1] = -(a_off * f2).sum() / mass[1]
        for i in range(2):
            av[2 + 2 * i] = (mass[2] * GRAVITY + f2[i] - f1[2 * i] - f1[2 * i + 1]) / mass[2]
            av[3 + 2 * i] = -(b_off[2 * i] * f1[2 * i] + b_off[2 * i + 1] * f1[2 * i + 1]) / mass[3]
        av[6:10] = (mass[6] * GRAVITY + f1 - p) / mass[6]
        return np.concatenate([av, ar, ab]), p, fp, fs, yr_f @ qr, zb, xw

    nv, nr = 10, lay.rail_modes
    x = np.concatenate([start.vehicle, start.rail_modal, start.slab_modal])
    v = np.zeros_like(x)

    def split(y, w):
        return y[:nv], w[:nv], y[nv : nv + nr], w[nv : nv + nr], y[nv + nr :], w[nv + nr :]

    a, p, fp, fs, zr, zb, xw = accel(*split(x, v), 0.0)
    a_prev = np.zeros_like(a)
    p_max, p_min = np.full(4, -np.inf), np.full(4, np.inf)
    acc_max = 0.0
    env_fp = fp.copy()
    env_fs_max, env_fs_min = fs.copy(), fs.copy()

    def record(a, p, fp, fs, xw):
        nonlocal acc_max
        inside = (xw >= w0) & (xw <= w1)
        p_max[inside] = np.maximum(p_max[inside], p[inside])
        p_min[inside] = np.minimum(p_min[inside], p[inside])
        if w0 - lc <= xw[0] - m.wheel_offsets[0] <= w1 + lc:
            acc_max = max(acc_max, float(np.max(np.abs(a[0] + np.array([0, lc, -lc]) * a[1]))))
        np.maximum(env_fp, fp, out=env_fp)
        np.maximum(env_fs_max, fs, out=env_fs_max)
        np.minimum(env_fs_min, fs, out=env_fs_min)

    record(a, p, fp, fs, xw)
    for step in range(1, n_steps + 1):
        if step == 1:
            x = x + v * dt + 0.5 * a * dt**2
            v = v + a * dt
        else:
            x = x + v * dt + (1.0 * a - 0.5 * a_prev) * dt**2
            v = v + (1.5 * a - 0.5 * a_prev) * dt
        a_prev = a
        a, p, fp, fs, zr, zb, xw = accel(*split(x, v), step * dt)
        record(a, p, fp, fs, xw)
    return {
        "wheel_rail_force_max_N": float(np.max(p_max)),
        "wheel_rail_force_min_N": float(np.min(p_min)),
        "carbody_acceleration_max_ms2": acc_max,
        "fastener_force_max_N": env_fp,
        "subgrade_force_max_N": env_fs_max,
        "subgrade_force_min_N": env_fs_min,
        "final_state": x,
        "n_steps": n_steps,
    }


def _linear_gap_forces(k: np.ndarray, c: np.ndarray, damper: np.ndarray) -> np.ndarray:
    """``linear_gap`` spring forces [N] from the stiffness k_j, compression c_j and c_s·ċ_j.

    Written apart from :func:`track_env.physics.subgrade_contact.linear_gap_forces_profile`:
    each bay has the mean stiffness of its two springs, k_ab = (k_a + k_b)/2 (the half bays
    beyond the ends their end spring's), Q = k_ab·c + c_s·ċ linear in it; the part where both
    c and Q are positive is bounded by the roots of the two linear functions, and the
    products with the two hat functions (quadratics in t) are integrated by Simpson's rule on
    that part, which is exact for them.
    """
    n = len(c)
    fs = np.zeros(n)
    ends = np.array([0, n - 1])
    q_end = k[ends] * c[ends] + damper[ends]
    fs[ends] += 0.5 * np.where((c[ends] > 0) & (q_end > 0), q_end, 0.0)
    k_bay = 0.5 * (k[:-1] + k[1:])
    kca, kcb = k_bay * c[:-1], k_bay * c[1:]
    qa, qb = kca + damper[:-1], kcb + damper[1:]

    def positive(fa, fb):
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.clip(fa / (fa - fb), 0.0, 1.0)
        lo = np.where(fa > 0, 0.0, np.where(fb > 0, root, 1.0))
        hi = np.where(fb > 0, 1.0, np.where(fa > 0, root, 0.0))
        return lo, hi

    lo1, hi1 = positive(kca, kcb)
    lo2, hi2 = positive(qa, qb)
    lo, hi = np.maximum(lo1, lo2), np.minimum(hi1, hi2)
    width = np.maximum(hi - lo, 0.0)
    nodes = (lo, 0.5 * (lo + hi), hi)
    weights = (1 / 6, 4 / 6, 1 / 6)
    left = sum(w * (qa + (qb - qa) * t) * (1 - t) for w, t in zip(weights, nodes, strict=True))
    right = sum(w * (qa + (qb - qa) * t) * t for w, t in zip(weights, nodes, strict=True))
    fs[:-1] += width * left
    fs[1:] += width * right
    return fs
