"""Optional subgrade contact model: a soil layer of finite stiffness, damping and mass.

``subgrade.contact_model: soil_layer`` replaces each bare non-tension Winkler spring (k_s ∥ c_s
from the slab to rigid ground) by a participating soil mass m_s carried by a ground
spring-damper (k_g ∥ c_g) and touched by the slab through a non-tension contact spring-damper
(k_c ∥ c_c). Downward positive; u_j is the soil mass's displacement from its unloaded rest
position (its own weight is in the settled surface s_j):

    m_s ü_j = F_cj − k_g u_j − c_g u̇_j
    F_cj = max(0, k_c (z_b − s_j − u_j) + c_c (ż_b − u̇_j))  while z_b > s_j + u_j, else 0

The split keeps the configured subgrade: with r = k_c/k_s > 1,
k_g = k_s·r/(r − 1), c_g = c_s·r/(r − 1), k_c = r·k_s, c_c = r·c_s. Two Kelvin–Voigt
elements with the same c/k in series are one Kelvin–Voigt element, so with m_s = 0 the layer
*is* the Winkler spring-damper k_s ∥ c_s while in contact, and in static equilibrium
(F = k_s (z_b − s)) for every r and m_s: the static solve is unchanged and the pass starts in
equilibrium with u_j = F_j/k_g. r = 2 puts the mass at the middle of the layer's compliance;
r → ∞ makes the contact a penalty on a soil mass with the whole Winkler compliance below it.
When the slab lifts off, the mass returns to rest (u → 0) on its own spring-damper.

The soil DOFs are advanced implicitly (Newmark average acceleration, unconditionally stable
and second order) with the slab state of the same step, so m_s → 0 is allowed; the slab stays
on Zhai's explicit scheme and sees at most the contact stiffness k_c, which sets the time
step limit (:func:`check_time_step`). The contact force is the subgrade force the pass
reports (``subgrade_pressure_*``, the stress the settlement law reads); the force passed to
the ground, k_g u + c_g u̇, is recorded as ``Records.base_max``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from track_env.physics.validation import ConfigError

__all__ = ["LayerConstants", "check_time_step", "initial_soil_state", "layer_constants"]

STABILITY_LIMIT = 1.9
"""Largest ω·Δt accepted for the slab on the contact springs (as ``layout.STABILITY_LIMIT``)."""


class LayerConstants(NamedTuple):
    """Per-spring constants of the soil layer (half track, SI)."""

    mass: float  # participating soil mass m_s [kg]
    ground_k: float  # k_g [N/m]
    ground_c: float  # c_g [N·s/m]
    contact_k: float  # k_c [N/m]
    contact_c: float  # c_c [N·s/m]


def layer_constants(
    spring_k: float, spring_c: float, spring_area: float, mass_per_area: float, ratio: float
) -> LayerConstants:
    """Split a Winkler spring-damper (k_s, c_s) into ground and contact elements.

    Args:
        spring_k: k_s of one subgrade spring [N/m].
        spring_c: c_s of one subgrade spring [N·s/m].
        spring_area: bearing area of one spring [m²].
        mass_per_area: ρ·h_eff of the participating soil [kg/m²], ≥ 0.
        ratio: r = k_c/k_s, > 1.
    """
    if not ratio > 1.0:
        raise ConfigError("subgrade.layer_contact_stiffness_ratio", ratio, "> 1")
    if not mass_per_area >= 0.0:
        raise ConfigError("subgrade.layer_mass_per_area", mass_per_area, "≥ 0 kg/m²")
    series = ratio / (ratio - 1.0)
    return LayerConstants(
        mass=float(mass_per_area * spring_area),
        ground_k=float(spring_k * series),
        ground_c=float(spring_c * series),
        contact_k=float(spring_k * ratio),
        contact_c=float(spring_c * ratio),
    )


def initial_soil_state(
    static_force: np.ndarray, constants: LayerConstants, factor: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Soil displacement, velocity and acceleration in static equilibrium (u = F/k_g, at rest).

    ``factor``: support stiffness factor per spring (k_g becomes f_j·k_g), None: uniform.
    """
    k_g = constants.ground_k if factor is None else constants.ground_k * np.asarray(factor)
    u = np.ascontiguousarray(np.asarray(static_force, dtype=float) / k_g)
    return u, np.zeros_like(u), np.zeros_like(u)


def check_time_step(
    constants: LayerConstants,
    slab_mass_per_length: float,
    spring_spacing: float,
    dt: float,
    factor_max: float = 1.0,
) -> None:
    """Raise ``ConfigError`` if the slab on the contact springs is unstable at Δt.

    Bound: ω² ≈ k_c/(m_b·d_s), the half-track slab mass m_b per spring spacing d_s on one
    contact spring (a heavy soil mass hardly moves within a step, so the slab sees k_c; the
    soil DOFs themselves are implicit and need no bound). ``factor_max``: the largest support
    stiffness factor of a profile (the stiffest contact spring sets the bound).
    """
    contact_k = constants.contact_k * factor_max
    omega = math.sqrt(contact_k / (slab_mass_per_length * spring_spacing))
    if omega * dt > STABILITY_LIMIT:
        raise ConfigError(
            "subgrade.layer_contact_stiffness_ratio",
            contact_k,
            f"a contact stiffness with ω·Δt ≤ {STABILITY_LIMIT} (now ω ≈ {omega:.0f} rad/s at "
            f"Δt = {dt:g} s): lower the ratio or the time step",
        )


@numba.njit(cache=True)
def soil_contact(layer, dt, advance, settlement, bz, bv, u, v, a, fs, gs, pen, base):
    """Advance the soil DOFs to this step's slab state and fill the contact forces.

    ``layer`` = (m_s, k_g, c_g, k_c, c_c). With ``advance`` false (the first evaluation) the
    soil state is kept and only the forces are evaluated. Fills ``fs`` (contact force, ≥ 0),
    ``gs`` (−F_c, the slab load), ``pen`` (slab minus soil surface, < 0: lifted off) and
    ``base`` (k_g u + c_g u̇, the force on the ground).
    """
    soil_contact_profile(layer, np.ones(0), dt, advance, settlement, bz, bv, u, v, a, fs, gs,
                         pen, base)  # fmt: skip


@numba.njit(cache=True)
def soil_contact_profile(layer, factor, dt, advance, settlement, bz, bv, u, v, a, fs, gs, pen,
                         base):  # fmt: skip
    """:func:`soil_contact` with a support stiffness factor per spring (stiffness.py).

    ``factor`` empty: the uniform layer. Else spring j's ground and contact stiffnesses are
    f_j·k_g and f_j·k_c (the layer in series is f_j·k_s); masses and dampers are unchanged.
    """
    m, k_g0, c_g, k_c0, c_c = layer
    uniform = factor.shape[0] == 0
    k_g, k_c = k_g0, k_c0
    a1 = 4.0 / (dt * dt)
    v1 = 2.0 / dt
    for j in range(bz.shape[0]):
        if not uniform:
            k_g = k_g0 * factor[j]
            k_c = k_c0 * factor[j]
        z = bz[j] - settlement[j]
        if advance:
            # Newmark average acceleration in the increment d = u_{n+1} − u_n:
            # ü = a1·d + a0, u̇ = v1·d + v0; inertia + ground force = K_f·d + B_f,
            # contact force F_c = E_c − K_c·d
            a0 = -4.0 * v[j] / dt - a[j]
            v0 = -v[j]
            k_f = m * a1 + k_g + c_g * v1
            b_f = m * a0 + k_g * u[j] + c_g * v0
            k_cc = k_c + c_c * v1
            e_c = k_c * (z - u[j]) + c_c * (bv[j] - v0)
            d = (e_c - b_f) / (k_f + k_cc)
            f = e_c - k_cc * d
            if z - u[j] - d <= 0.0 or f < 0.0:
                d = -b_f / k_f  # free: the slab is off the soil
                f = 0.0
                if z - u[j] - d > 0.0 and e_c - k_cc * d > 0.0:
                    # the contact opens exactly now: the mass stops at the slab
                    d = z - u[j]
                    f = max(0.0, k_f * d + b_f)
            u[j] += d
            v[j] = v1 * d + v0
            a[j] = a1 * d + a0 if m > 0.0 else 0.0
        else:
            f = 0.0
            if z - u[j] > 0.0:
                f = max(0.0, k_c * (z - u[j]) + c_c * (bv[j] - v[j]))
        fs[j] = f
        gs[j] = -f
        pen[j] = z - u[j]
        base[j] = k_g * u[j] + c_g * v[j]
