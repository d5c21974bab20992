"""Assembled model: the constant arrays and scalars of one vehicle–track–subgrade system.

Modal beams (seed paper Eqs. 2–4): rail and concrete layer are simply supported Euler beams
of length l with modal functions Y_k(x) = sqrt(2/(m l))·sin(kπx/l) (unit modal mass),
modal stiffness ω_k² = (EI/m)(kπ/l)⁴ and self-weight load C_k = sqrt(2 m l)·g/(kπ)·(1 − cos kπ).

Half track: one rail, half of the concrete layer and half of the subgrade (physics/README.md §3).
Half vehicle: half of each mass and inertia, the suspension of one side (physics/README.md §2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from track_env.physics.contact import hertz_coefficient
from track_env.physics.layout import Layout, make_layout
from track_env.physics.params import GRAVITY, ScenarioConfig

# Vehicle degrees of freedom (downward positive; pitch positive nose down, so a point at
# longitudinal offset a, forward positive, moves z + a·β).
CARBODY_Z, CARBODY_PITCH = 0, 1
BOGIE_Z = (2, 4)
BOGIE_PITCH = (3, 5)
WHEELSET_Z = (6, 7, 8, 9)
N_VEHICLE_DOF = 10


def fold_modes(n_modes: int, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Map modes k = 1 … n_modes onto a uniform grid of ``n_points`` interior points.

    On x_i = i·l/(n+1) (i = 1 … n), sin(kπx_i/l) repeats with period 2(n+1) in k and is odd
    about k = n+1, so every mode equals ± one of the first n modes (or vanishes there).

    Returns:
        (index, sign): 0-based grid-mode index and sign ∈ {−1, 0, +1} of each mode.
    """
    period = 2 * (n_points + 1)
    k = np.arange(1, n_modes + 1)
    r = k % period
    index = np.zeros(n_modes, dtype=np.int64)
    sign = np.zeros(n_modes, dtype=np.float64)
    low = (r > 0) & (r < n_points + 1)
    high = r > n_points + 1
    index[low] = r[low] - 1
    sign[low] = 1.0
    index[high] = period - r[high] - 1
    sign[high] = -1.0
    return index, sign


def self_weight_modal_load(mass_per_length: float, length: float, n_modes: int) -> np.ndarray:
    """Modal self-weight loads C_k = sqrt(2ml)·g/(kπ)·(1 − cos kπ) [N·kg^-1/2] (seed Eq. 4)."""
    k = np.arange(1, n_modes + 1)
    return math.sqrt(2 * mass_per_length * length) * GRAVITY / (k * np.pi) * (1 - np.cos(k * np.pi))


@dataclass(frozen=True, eq=False)
class Model:
    """Constant data of one assembled system (SI units; see module docstring)."""

    config: ScenarioConfig
    layout: Layout
    # beams
    rail_amp: float  # sqrt(2/(m_r l)) [kg^-1/2 m^-1/2]
    slab_amp: float
    rail_omega2: np.ndarray  # [rad²/s²]
    slab_omega2: np.ndarray
    rail_weight: np.ndarray  # C_k
    slab_weight: np.ndarray
    rail_fold: tuple[np.ndarray, np.ndarray]  # rail modes onto the fastener grid
    slab_fold: tuple[np.ndarray, np.ndarray]  # slab modes onto the spring grid
    # supports (per rail seat / per spring of the half track)
    fastener_k: float  # [N/m]
    fastener_c: float  # [N·s/m]
    spring_k: float  # [N/m]
    spring_c: float  # [N·s/m]
    spring_area: float  # bearing area of one spring, half track [m²]
    # vehicle (half)
    vehicle_mass: np.ndarray  # 10 generalised masses [kg, kg·m²]
    primary_k: float
    primary_c: float
    secondary_k: float
    secondary_c: float
    hertz_g: float  # [m/N^(2/3)]
    wheel_offsets: np.ndarray  # 4 offsets from the car centre [m]
    static_wheel_load: float  # [N]
    # support stiffness along the track (stiffness.py): dimensionless factor of k_s at each
    # subgrade spring, None = uniform (the scalar path, bit for bit the model without a profile)
    spring_factor: np.ndarray | None = None

    @property
    def spring_stiffness(self) -> float | np.ndarray:
        """k_s of each spring [N/m]: ``spring_k`` without a profile, else ``spring_k``·factor."""
        if self.spring_factor is None:
            return self.spring_k
        return self.spring_k * self.spring_factor

    @property
    def n_dof(self) -> int:
        """Total number of degrees of freedom."""
        return N_VEHICLE_DOF + self.layout.rail_modes + self.layout.slab_modes

    @property
    def half_bogie_spacing(self) -> float:
        """l_c [m]."""
        return self.config.vehicle.half_bogie_spacing

    @property
    def half_wheelbase(self) -> float:
        """l_t [m]."""
        return self.config.vehicle.half_wheelbase

    def rail_shapes(self, x: np.ndarray) -> np.ndarray:
        """Rail modal functions Y_k(x), shape (len(x), rail_modes)."""
        return _shapes(x, self.layout.length, self.layout.rail_modes, self.rail_amp)

    def slab_shapes(self, x: np.ndarray) -> np.ndarray:
        """Concrete-layer modal functions Y_k(x), shape (len(x), slab_modes)."""
        return _shapes(x, self.layout.length, self.layout.slab_modes, self.slab_amp)


def _shapes(x: np.ndarray, length: float, n_modes: int, amp: float) -> np.ndarray:
    k = np.arange(1, n_modes + 1)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    inside = ((x > 0) & (x < length))[:, None]
    return np.where(inside, amp * np.sin(np.outer(x, k) * np.pi / length), 0.0)


def build_model(config: ScenarioConfig, spring_factor: np.ndarray | None = None) -> Model:
    """Assemble the constant arrays of a scenario.

    Args:
        config: the scenario.
        spring_factor: support stiffness factor at each subgrade spring (dimensionless,
            already checked, see :mod:`track_env.physics.stiffness`); None: uniform.
    """
    layout = make_layout(config)
    tr, veh = config.track, config.vehicle
    length = layout.length
    m_r = tr.rail.mass_per_length
    m_b = tr.concrete.mass_per_length / 2
    ei_r = tr.rail.bending_stiffness
    ei_b = tr.concrete.bending_stiffness / 2
    kr = np.arange(1, layout.rail_modes + 1) * np.pi / length
    kb = np.arange(1, layout.slab_modes + 1) * np.pi / length
    half_width = tr.concrete.support_width / 2
    area = half_width * layout.spring_spacing
    mass = np.array(
        [
            veh.carbody_mass / 2,
            veh.carbody_pitch_inertia / 2,
            veh.bogie_mass / 2,
            veh.bogie_pitch_inertia / 2,
            veh.bogie_mass / 2,
            veh.bogie_pitch_inertia / 2,
        ]
        + [veh.wheelset_mass / 2] * 4
    )
    return Model(
        config=config,
        layout=layout,
        rail_amp=math.sqrt(2 / (m_r * length)),
        slab_amp=math.sqrt(2 / (m_b * length)),
        rail_omega2=ei_r / m_r * kr**4,
        slab_omega2=ei_b / m_b * kb**4,
        rail_weight=self_weight_modal_load(m_r, length, layout.rail_modes),
        slab_weight=self_weight_modal_load(m_b, length, layout.slab_modes),
        rail_fold=fold_modes(layout.rail_modes, layout.n_fasteners),
        slab_fold=fold_modes(layout.slab_modes, layout.n_springs),
        fastener_k=tr.fastener.stiffness,
        fastener_c=tr.fastener.damping,
        spring_k=tr.subgrade.reaction_modulus * area,
        spring_c=tr.subgrade.damping_per_area * area,
        spring_area=area,
        vehicle_mass=mass,
        primary_k=veh.primary_stiffness,
        primary_c=veh.primary_damping,
        secondary_k=veh.secondary_stiffness,
        secondary_c=veh.secondary_damping,
        hertz_g=hertz_coefficient(veh.wheel_radius, tr.hertz_coefficient_scale),
        wheel_offsets=np.array(veh.wheelset_offsets),
        static_wheel_load=veh.static_wheel_load,
        spring_factor=spring_factor,
    )
