"""Production time-stepping kernel of one vehicle pass (numba).

The expensive products of every step are the modal sums at the uniformly spaced supports,
z(x_i) = a·Σ_k q_k sin(kπx_i/l), and their transposes. On the grids of :mod:`layout` these
are type-I discrete sine transforms; modes beyond the grid fold back onto it
(:func:`model.fold_modes`). Two real DST-Is cost one complex FFT of length 2(n+1)
(:func:`_dst_pair`), so each step needs three FFTs (rail displacement+velocity, slab
displacement+velocity, fastener+subgrade back-projection) instead of six dense
matrix–vector products. Wheel mode shapes come from the Chebyshev recurrence
sin((k+1)θ) = 2cosθ·sin(kθ) − sin((k−1)θ) instead of thousands of ``sin`` calls.

Equations (downward positive; F_p compression of the fastener pad; F_s subgrade reaction):
  q̈_rk = −ω_rk² q_rk − Σ_i F_pi Y_rk(x_i) + Σ_j p_j Y_rk(x_wj) + C_rk
  q̈_bk = −ω_bk² q_bk + Σ_i F_pi Y_bk(x_i) − Σ_j F_sj Y_bk(x_j) + C_bk
  F_pi = k_p (z_r − z_b + h_i) + c_p (ż_r − ż_b)
  F_sj = max(0, k_s (z_b − s_j) + c_s ż_b) while z_b > s_j, else 0
  (or, with ``Supports.linear_gap``, that pressure integrated over each spring's tributary
  length with the gap linear between springs: :mod:`subgrade_contact`)
  (or, with ``Supports.layer``, the contact force on a soil mass: :mod:`soil_layer`)
  p_j = ((z_wj − z_r(x_wj) − η(x_wj)) / G)^{3/2}, 0 on lift-off
Zhai's explicit two-step scheme (ψ = φ = 0.5) advances all DOFs; its first step drops the
A_{n−1} terms.

Interface: :func:`simulate` ``(state, inputs, records) -> rows``. The constant inputs come
bundled by meaning in named tuples (:class:`Vehicle`, two :class:`Beam`, :class:`Supports`,
:class:`Contact`, :class:`Motion`, together :class:`Inputs`), the DOFs in :class:`State`
and the outputs in :class:`Records` (all in :mod:`kernel_data`, re-exported here; the modal
sums in :mod:`modal_sums`); ``TrackSystem.kernel_inputs`` fills the inputs.
A pass of 0.0 m/s and Δt = 1 s run for one step leaves the accelerations of the start state
in the velocities (v₁ = v₀ + a₀·Δt with v₀ = 0), which is how the tests read them.
"""

from __future__ import annotations

import numba
import numpy as np

from track_env.physics.kernel_data import (  # noqa: F401  (re-exported: kernel.State, …)
    E_FORCE_MAX,
    E_FORCE_MIN,
    H_CARBODY_ACC,
    H_CARBODY_PITCH_ACC,
    H_FORCE,
    H_RAIL,
    H_SLAB,
    H_TIME,
    H_XFRONT,
    N_HISTORY,
    NO_LAYER,
    Beam,
    Contact,
    Inputs,
    Motion,
    Records,
    State,
    Supports,
    Vehicle,
    new_records,
)
from track_env.physics.modal_sums import _dst_pair, _fold, _four_wheel_sines, _interp, _wheel_sines
from track_env.physics.soil_layer import soil_contact_profile
from track_env.physics.subgrade_contact import linear_gap_forces_profile

GRAVITY = 9.81
PSI = 0.5
PHI = 0.5

# --- the equations of motion, in steps -----------------------------------------------------
# The helpers take plain arrays and scalars. A tuple argument makes numba increment and
# decrement the reference count of every array inside it on each call: passing the bundles
# down into the loop cost 8-25 % per pass. ``simulate`` unpacks them once, before the loop.


@numba.njit(cache=True)
def _wheel_forces(t, motion, offsets, length, amp, xv, qr, eta, eta_dx, hertz_g15, loads,
                  use_loads, wheel_x, inside, wheel_sin, wheel_zr, force, load):  # fmt: skip
    """Wheel positions, rail mode shapes under them and Hertz forces p_j (or moving loads).

    ``load`` receives p_j · rail amplitude, the wheel's modal load factor.
    """
    for j in range(4):
        wheel_x[j] = motion.x_front0 + (offsets[j] - offsets[0]) + motion.speed * t
        inside[j] = 0.0 < wheel_x[j] < length
    _four_wheel_sines(wheel_x, length, wheel_sin, qr, wheel_zr)
    for j in range(4):
        p = 0.0
        if inside[j]:
            if use_loads:
                p = loads[j]
            else:
                delta = xv[6 + j] - wheel_zr[j] * amp - _interp(wheel_x[j], eta, eta_dx)
                if delta > 0.0:
                    p = delta * np.sqrt(delta) / hertz_g15
        force[j] = p
        load[j] = p * amp


@numba.njit(cache=True)
def _at_supports(q, v, fold_index, fold_sign, amp, fold_q, fold_v, buf, z, zdot):
    """Displacement ``z`` and velocity ``zdot`` of a beam on its support grid (one DST pair)."""
    _fold(q, fold_index, fold_sign, fold_q)
    _fold(v, fold_index, fold_sign, fold_v)
    _dst_pair(fold_q, fold_v, buf, z, zdot)
    for i in range(z.shape[0]):
        z[i] *= amp
        zdot[i] *= amp


@numba.njit(cache=True)
def _support_forces(k_p, c_p, k_s, c_s, n_sub, settlement, shims, rz, rv, bz, bv, fp, fs, gs,
                    winkler, linear_gap, factor):  # fmt: skip
    """Subgrade reactions F_s (no tension), fastener forces F_p and net slab loads ``gs``.

    Without ``winkler`` the soil layer has already filled ``fs`` and ``gs``; with
    ``linear_gap`` the subgrade pressure is integrated over each spring's tributary length
    (:func:`subgrade_contact.linear_gap_forces_profile`) instead of taken at the spring.
    ``factor``: support stiffness factor per spring (empty: uniform k_s).
    """
    uniform = factor.shape[0] == 0
    if winkler and linear_gap:
        linear_gap_forces_profile(k_s, factor, c_s, settlement, bz, bv, fs)
        for j in range(bz.shape[0]):
            gs[j] = -fs[j]
    elif winkler:
        for j in range(bz.shape[0]):
            d = bz[j] - settlement[j]
            f = 0.0
            if d > 0.0:
                k_j = k_s if uniform else k_s * factor[j]
                f = k_j * d + c_s * bv[j]
                if f < 0.0:
                    f = 0.0  # the subgrade damper must not pull
            fs[j] = f
            gs[j] = -f
    for i in range(rz.shape[0]):
        js = (i + 1) * n_sub - 1
        f = k_p * (rz[i] - bz[js] + shims[i]) + c_p * (rv[i] - bv[js])
        fp[i] = f
        gs[js] += f


@numba.njit(cache=True)
def _modal_forces(n_sub, fp, gs, buf_f, buf_s, qf, qg, zf, zs):
    """Fastener forces and slab loads back to modal forces (DSTs into ``qf`` and ``qg``)."""
    if n_sub == 1:
        _dst_pair(fp, gs, buf_f, qf, qg)
    else:
        zf[:] = 0.0
        zs[:] = 0.0
        _dst_pair(fp, zf, buf_f, qf, zf)
        _dst_pair(gs, zs, buf_s, qg, zs)


@numba.njit(cache=True)
def _rail_accelerations(q, omega2, weight, amp, fold_index, fold_sign, qf, wheel_load,
                        wheel_sin, out):  # fmt: skip
    """q̈_rk = −ω_rk² q_rk + C_rk − Σ_i F_pi Y_rk(x_i) + Σ_j p_j Y_rk(x_wj)."""
    p0, p1, p2, p3 = wheel_load[0], wheel_load[1], wheel_load[2], wheel_load[3]
    for k in range(q.shape[0]):
        out[k] = (
            -omega2[k] * q[k]
            + weight[k]
            - amp * fold_sign[k] * qf[fold_index[k]]
            + p0 * wheel_sin[0, k]
            + p1 * wheel_sin[1, k]
            + p2 * wheel_sin[2, k]
            + p3 * wheel_sin[3, k]
        )


@numba.njit(cache=True)
def _slab_accelerations(q, omega2, weight, amp, fold_index, fold_sign, qg, out):
    """q̈_bk = −ω_bk² q_bk + C_bk + Σ_i F_pi Y_bk(x_i) − Σ_j F_sj Y_bk(x_j)."""
    for k in range(q.shape[0]):
        out[k] = -omega2[k] * q[k] + weight[k] + amp * fold_sign[k] * qg[fold_index[k]]


@numba.njit(cache=True)
def _vehicle_accelerations(xv, vv, mass, susp, wheel_force, av):
    """Car body, bogies and wheelsets: gravity, suspensions and the wheel–rail forces.

    ``susp`` = (k_1, c_1, k_2, c_2, l_c, l_t): primary and secondary suspension [N/m, N·s/m],
    half bogie spacing and half wheelbase [m].
    """
    kp1, cp1, ks2, cs2, lc, lt = susp
    fz_c = mass[0] * GRAVITY
    m_c = 0.0
    for i in range(2):
        a_i = lc if i == 0 else -lc
        zt, bt = 2 + 2 * i, 3 + 2 * i
        f2 = ks2 * (xv[0] + a_i * xv[1] - xv[zt]) + cs2 * (vv[0] + a_i * vv[1] - vv[zt])
        fz_c -= f2
        m_c -= a_i * f2
        fz_t = mass[zt] * GRAVITY + f2
        m_t = 0.0
        for k in range(2):
            b_w = lt if k == 0 else -lt
            jw = 2 * i + k
            f1 = kp1 * (xv[zt] + b_w * xv[bt] - xv[6 + jw]) + cp1 * (
                vv[zt] + b_w * vv[bt] - vv[6 + jw]
            )
            fz_t -= f1
            m_t -= b_w * f1
            av[6 + jw] = (mass[6 + jw] * GRAVITY + f1 - wheel_force[jw]) / mass[6 + jw]
        av[zt] = fz_t / mass[zt]
        av[bt] = m_t / mass[bt]
    av[0] = fz_c / mass[0]
    av[1] = m_c / mass[1]


@numba.njit(cache=True)
def _zhai(x, v, a, a_prev, dt, first):
    if first:
        for i in range(x.shape[0]):
            x[i] += v[i] * dt + 0.5 * a[i] * dt * dt
            v[i] += a[i] * dt
    else:
        for i in range(x.shape[0]):
            x[i] += v[i] * dt + ((0.5 + PSI) * a[i] - PSI * a_prev[i]) * dt * dt
            v[i] += ((1.0 + PHI) * a[i] - PHI * a_prev[i]) * dt


# --- recording -------------------------------------------------------------------------------


@numba.njit(cache=True)
def _record_extremes(t, motion, car_centre0, lc, wheel_x, force, av, extremes, acc_max):
    """Wheel-force extremes and car-body acceleration while inside the evaluation window."""
    w0, w1 = motion.window_start, motion.window_end
    for j in range(4):
        if w0 <= wheel_x[j] <= w1:
            p = force[j]
            if p > extremes[E_FORCE_MAX, j]:
                extremes[E_FORCE_MAX, j] = p
            if p < extremes[E_FORCE_MIN, j]:
                extremes[E_FORCE_MIN, j] = p
    xc = car_centre0 + motion.speed * t
    if w0 - lc <= xc <= w1 + lc:  # either bogie inside the window
        for a_off in (0.0, lc, -lc):
            acc = abs(av[0] + a_off * av[1])
            if acc > acc_max[0]:
                acc_max[0] = acc


@numba.njit(cache=True)
def _envelope_max(values, env):
    for i in range(values.shape[0]):
        if values[i] > env[i]:
            env[i] = values[i]


@numba.njit(cache=True)
def _envelope_min(values, env):
    for i in range(values.shape[0]):
        if values[i] < env[i]:
            env[i] = values[i]


@numba.njit(cache=True)
def _compression_min(bz, settlement, env):
    for j in range(bz.shape[0]):
        d = bz[j] - settlement[j]
        if d < env[j]:
            env[j] = d


@numba.njit(cache=True)
def _record_row(h, t, wheel_x, force, inside, wheel_zr, av, qb, length, amps, slab_sin):
    """One history row (channels H_*); ``amps`` = (rail amp, slab amp)."""
    h[H_TIME] = t
    h[H_XFRONT] = wheel_x[0]
    h[H_CARBODY_ACC] = av[0]
    h[H_CARBODY_PITCH_ACC] = av[1]
    for j in range(4):
        h[H_FORCE + j] = force[j]
        zr = 0.0
        zb = 0.0
        if inside[j]:
            zr = wheel_zr[j]  # already summed for the contact at this state
            _wheel_sines(wheel_x[j], length, slab_sin)
            for k in range(qb.shape[0]):
                zb += qb[k] * slab_sin[k]
        h[H_RAIL + j] = zr * amps[0]
        h[H_SLAB + j] = zb * amps[1]


# --- the pass ----------------------------------------------------------------------------


@numba.njit(cache=True)
def simulate(state, inputs, rec):
    """Run ``inputs.motion.n_steps`` Zhai steps from ``state`` (modified in place).

    Args:
        state: a :class:`State`, advanced in place.
        inputs: an :class:`Inputs`.
        rec: a :class:`Records` (see :func:`new_records`), filled in place: every
            ``record_every`` steps a row of ``history`` (channels H_*); the wheel-force
            extremes of each wheelset while it is inside the evaluation window; the largest
            car-body acceleration (centre and above both bogies) while either bogie centre
            is inside the window; envelopes along the track over the whole pass.

    Returns:
        The number of history rows written.
    """
    # by name, never by position: a reordered field must not shift the others
    xv, vv, qr, vr, qb, vb = state.xv, state.vv, state.qr, state.vr, state.qb, state.vb
    veh, rail, slab, sup = inputs.vehicle, inputs.rail, inputs.slab, inputs.supports
    con, motion = inputs.contact, inputs.motion
    mass, offsets = veh.mass, veh.offsets
    susp = (veh.primary_k, veh.primary_c, veh.secondary_k, veh.secondary_c,
            veh.half_bogie_spacing, veh.half_wheelbase)  # fmt: skip
    length, amps = rail.length, (rail.amp, slab.amp)
    r_w2, r_c, r_idx, r_sgn = rail.omega2, rail.weight, rail.fold_index, rail.fold_sign
    b_w2, b_c, b_idx, b_sgn = slab.omega2, slab.weight, slab.fold_index, slab.fold_sign
    k_p, c_p, k_s, c_s = sup.fastener_k, sup.fastener_c, sup.spring_k, sup.spring_c
    n_sub, shims, settlement = sup.springs_per_bay, sup.shims, sup.settlement
    layer, layer_k, linear_gap = sup.layer, sup.layer_constants, sup.linear_gap
    k_factor = sup.spring_factor
    if k_factor.shape[0] != 0 and k_factor.shape[0] != sup.settlement.shape[0]:
        raise ValueError("Supports.spring_factor needs one value per subgrade spring (or none)")
    su, sv, sa = state.soil_u, state.soil_v, state.soil_a
    if layer and not su.shape[0] == sv.shape[0] == sa.shape[0] == sup.settlement.shape[0]:
        # numba does not check bounds: a missing soil state would corrupt memory
        raise ValueError("State.soil_u/soil_v/soil_a need one value per subgrade spring")
    eta, eta_dx, g15 = con.eta, con.eta_dx, con.hertz_g15
    loads, use_loads = con.moving_loads, con.use_moving_loads
    history, extremes, acc_max = rec.history, rec.wheel_extremes, rec.carbody_acc_max
    n_f, n_s, nm_r, nm_b = shims.shape[0], settlement.shape[0], qr.shape[0], qb.shape[0]
    # accelerations (A_n) and those of the step before (A_{n-1})
    av, ar, ab = np.zeros(10), np.zeros(nm_r), np.zeros(nm_b)
    avp, arp, abp = np.zeros(10), np.zeros(nm_r), np.zeros(nm_b)
    # wheels
    wheel_x, wheel_sin, wheel_zr = np.zeros(4), np.zeros((4, nm_r)), np.zeros(4)
    wheel_force, wheel_load = np.zeros(4), np.zeros(4)
    wheel_inside = np.zeros(4, dtype=np.bool_)
    # supports: folded modal vectors, displacements/velocities, forces, modal forces
    g1, g2, rz, rv = np.zeros(n_f), np.zeros(n_f), np.zeros(n_f), np.zeros(n_f)
    g3, g4, bz, bv = np.zeros(n_s), np.zeros(n_s), np.zeros(n_s), np.zeros(n_s)
    fp, qf, zf = np.zeros(n_f), np.zeros(n_f), np.zeros(n_f)
    fs, gs, qg, zs = np.zeros(n_s), np.zeros(n_s), np.zeros(n_s), np.zeros(n_s)
    buf_f = np.zeros(2 * (n_f + 1), dtype=np.complex128)
    buf_s = np.zeros(2 * (n_s + 1), dtype=np.complex128)
    slab_sin = np.zeros(nm_b)
    pen, base = np.zeros(n_s), np.zeros(n_s)  # soil layer: contact opening, ground force
    dt = motion.dt
    car_centre0 = motion.x_front0 - offsets[0]
    n_rec = 0
    for step in range(motion.n_steps + 1):
        t = step * dt
        if step > 0:
            # av/ar/ab hold A_{n-1}, avp/arp/abp A_{n-2} (unused on the first step)
            first = step == 1
            _zhai(xv, vv, av, avp, dt, first)
            _zhai(qr, vr, ar, arp, dt, first)
            _zhai(qb, vb, ab, abp, dt, first)
            avp[:] = av
            arp[:] = ar
            abp[:] = ab
        # --- accelerations of all DOFs at (X, V, t) -----------------------------------------
        _wheel_forces(t, motion, offsets, length, amps[0], xv, qr, eta, eta_dx, g15, loads,
                      use_loads, wheel_x, wheel_inside, wheel_sin, wheel_zr, wheel_force,
                      wheel_load)  # fmt: skip
        _at_supports(qr, vr, r_idx, r_sgn, amps[0], g1, g2, buf_f, rz, rv)
        _at_supports(qb, vb, b_idx, b_sgn, amps[1], g3, g4, buf_s, bz, bv)
        if layer:
            soil_contact_profile(layer_k, k_factor, dt, step > 0, settlement, bz, bv, su, sv, sa,
                                 fs, gs, pen, base)  # fmt: skip
        _support_forces(k_p, c_p, k_s, c_s, n_sub, settlement, shims, rz, rv, bz, bv, fp, fs, gs,
                        not layer, linear_gap, k_factor)  # fmt: skip
        _modal_forces(n_sub, fp, gs, buf_f, buf_s, qf, qg, zf, zs)
        _rail_accelerations(qr, r_w2, r_c, amps[0], r_idx, r_sgn, qf, wheel_load, wheel_sin, ar)
        _slab_accelerations(qb, b_w2, b_c, amps[1], b_idx, b_sgn, qg, ab)
        if use_loads:
            av[:] = 0.0
        else:
            _vehicle_accelerations(xv, vv, mass, susp, wheel_force, av)
        # --- record -------------------------------------------------------------------------
        _record_extremes(t, motion, car_centre0, susp[4], wheel_x, wheel_force, av, extremes,
                         acc_max)  # fmt: skip
        _envelope_max(fp, rec.fastener_max)
        _envelope_max(rz, rec.rail_max)
        _envelope_max(fs, rec.spring_max)
        _envelope_min(fs, rec.spring_min)
        if layer:
            _envelope_min(pen, rec.compression_min)
            _envelope_max(base, rec.base_max)
        else:
            _compression_min(bz, settlement, rec.compression_min)
        _envelope_max(bz, rec.slab_max)
        if step % motion.record_every == 0 and n_rec < history.shape[0]:
            _record_row(history[n_rec], t, wheel_x, wheel_force, wheel_inside, wheel_zr, av, qb,
                        length, amps, slab_sin)  # fmt: skip
            n_rec += 1
    if not layer:
        rec.base_max[:] = rec.spring_max  # the bare spring passes its force straight on
    return n_rec
