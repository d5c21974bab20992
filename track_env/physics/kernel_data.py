"""The time-stepping kernel's inputs, state and outputs (numba-compatible named tuples).

:mod:`kernel` advances them; ``TrackSystem.kernel_inputs`` fills the inputs and
:mod:`pass_result` reads the outputs. Kept apart from the kernel so the data layout of one
pass can be read (and imported) without the numerical scheme or numba.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

# History channels (columns of ``history``)
H_TIME, H_XFRONT = 0, 1
H_FORCE = 2  # 2..5 wheel–rail force of wheelsets 1–4 [N]
H_CARBODY_ACC = 6  # car-body vertical acceleration at its centre [m/s²]
H_RAIL = 7  # 7..10 rail displacement under wheelsets 1–4 [m]
H_SLAB = 11  # 11..14 slab displacement under wheelsets 1–4 [m]
H_CARBODY_PITCH_ACC = 15  # car-body pitch acceleration [rad/s²] (positive nose down)
N_HISTORY = 16

# Wheel extremes (rows of ``wheel_extremes``)
E_FORCE_MAX, E_FORCE_MIN = 0, 1


# --- kernel inputs, bundled by meaning (numba-compatible named tuples) ---------------------
# Each list of fields exists once, here; ``TrackSystem.kernel_inputs`` fills them. Scalars
# must be Python floats/ints/bools of the annotated type so that every pass reuses one
# compiled specialisation.


class Vehicle(NamedTuple):
    """Half vehicle: ten generalised masses, suspensions, wheelset offsets (SI)."""

    mass: np.ndarray  # 10 generalised masses, DOF order of model.py [kg, kg·m²]
    primary_k: float  # primary suspension, one wheelset [N/m]
    primary_c: float  # [N·s/m]
    secondary_k: float  # secondary suspension, one bogie [N/m]
    secondary_c: float  # [N·s/m]
    half_bogie_spacing: float  # l_c [m]
    half_wheelbase: float  # l_t [m]
    offsets: np.ndarray  # 4 wheelset offsets from the car centre, forward positive [m]


class Beam(NamedTuple):
    """One simply supported modal beam (rail, or half of the concrete layer)."""

    length: float  # l [m]
    amp: float  # modal amplitude sqrt(2/(m l)) [kg^-1/2 m^-1/2]
    omega2: np.ndarray  # modal stiffness ω_k² [rad²/s²]
    weight: np.ndarray  # modal self-weight load C_k
    fold_index: np.ndarray  # int64: grid mode each mode folds onto (model.fold_modes)
    fold_sign: np.ndarray  # ±1 or 0 for each mode


NO_LAYER = (0.0, 1.0, 0.0, 1.0, 0.0)
"""Soil-layer constants of the bare Winkler subgrade (unused; finite so nothing divides by 0)."""


class Supports(NamedTuple):
    """Fasteners (one per rail seat) and subgrade springs (per bay) with the track condition."""

    fastener_k: float  # pad stiffness [N/m]
    fastener_c: float  # pad damping [N·s/m]
    spring_k: float  # subgrade spring stiffness [N/m]
    spring_c: float  # subgrade spring damping [N·s/m]
    springs_per_bay: int  # subgrade springs per fastener bay
    shims: np.ndarray  # fastener shim at each fastener [m], positive lifts the rail
    settlement: np.ndarray  # subgrade surface settlement at each spring [m], downward positive
    # optional soil layer (soil_layer.py); with layer False the bare Winkler springs above
    layer: bool = False
    layer_constants: tuple = NO_LAYER  # (m_s, k_g, c_g, k_c, c_c) [kg, N/m, N·s/m]
    # numerics.subgrade_contact 'linear_gap': pressure integrated over each spring's tributary
    # length with the gap linear between springs (subgrade_contact.py); False: point springs
    linear_gap: bool = False
    # support stiffness factor at each spring (stiffness.py): spring j has spring_factor[j]·k_s
    # (with the soil layer: its k_g and k_c); empty = uniform, the scalar path
    spring_factor: np.ndarray = np.ones(0)


class Contact(NamedTuple):
    """Wheel–rail contact: Hertz constant, rail irregularity, or prescribed moving loads."""

    hertz_g15: float  # G^{3/2} of p = (δ/G)^{3/2} [m^{3/2}/N]
    eta: np.ndarray  # rail-top irregularity sampled from x = 0 [m], downward positive
    eta_dx: float  # its sampling step [m]
    moving_loads: np.ndarray  # 4 constant wheel forces [N], used if use_moving_loads
    use_moving_loads: bool  # replace the vehicle by moving loads (validation runs)


class Motion(NamedTuple):
    """Time stepping and recording of one pass."""

    x_front0: float  # front wheelset position at t = 0 [m]
    speed: float  # constant vehicle speed [m/s]
    dt: float  # time step [s]
    n_steps: int  # number of Zhai steps
    record_every: int  # history row every this many steps
    window_start: float  # evaluation window for wheel and car-body extremes [m]
    window_end: float  # [m]


class Inputs(NamedTuple):
    """Everything constant during one pass."""

    vehicle: Vehicle
    rail: Beam
    slab: Beam
    supports: Supports
    contact: Contact
    motion: Motion


class State(NamedTuple):
    """Displacements and velocities of all DOFs (advanced in place by :func:`simulate`)."""

    xv: np.ndarray  # vehicle DOFs [m, rad]
    vv: np.ndarray  # their velocities
    qr: np.ndarray  # rail modal coordinates
    vr: np.ndarray
    qb: np.ndarray  # slab modal coordinates
    vb: np.ndarray
    # soil-layer DOFs per spring (Supports.layer): displacement from rest [m], velocity,
    # acceleration; unused (any length) without the layer
    soil_u: np.ndarray = np.zeros(0)
    soil_v: np.ndarray = np.zeros(0)
    soil_a: np.ndarray = np.zeros(0)


class Records(NamedTuple):
    """Outputs of one pass, filled in place (see :func:`new_records` for the start values)."""

    history: np.ndarray  # (rows, N_HISTORY), channels H_*
    wheel_extremes: np.ndarray  # (2, 4): rows E_FORCE_MAX, E_FORCE_MIN [N]
    carbody_acc_max: np.ndarray  # (1,) largest |car-body acceleration| [m/s²]
    fastener_max: np.ndarray  # envelopes along the track over the whole pass [N]
    spring_max: np.ndarray  # [N]
    spring_min: np.ndarray  # [N]
    compression_min: np.ndarray  # smallest slab-minus-settlement (layer: minus soil surface) [m]
    rail_max: np.ndarray  # largest rail displacement at each fastener [m]
    slab_max: np.ndarray  # largest slab displacement at each spring [m]
    base_max: np.ndarray  # largest force passed to the ground at each spring [N] (Winkler: F_s)


def new_records(n_rows: int, n_fasteners: int, n_springs: int) -> Records:
    """:class:`Records` ready for :func:`simulate` (maxima at −inf, minima at +inf)."""
    extremes = np.empty((2, 4))
    extremes[E_FORCE_MAX] = -np.inf
    extremes[E_FORCE_MIN] = np.inf
    return Records(
        history=np.zeros((n_rows, N_HISTORY)),
        wheel_extremes=extremes,
        carbody_acc_max=np.zeros(1),
        fastener_max=np.full(n_fasteners, -np.inf),
        spring_max=np.full(n_springs, -np.inf),
        spring_min=np.full(n_springs, np.inf),
        compression_min=np.full(n_springs, np.inf),
        rail_max=np.full(n_fasteners, -np.inf),
        slab_max=np.full(n_springs, -np.inf),
        base_max=np.full(n_springs, -np.inf),
    )
