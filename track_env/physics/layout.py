"""Geometry of one model: beam length, support grids, mode counts, windows, vehicle travel.

The rail and the concrete layer are simply supported beams of the same length ``l``, a whole
number of fastener bays, so that fasteners sit at x_i = i·d (i = 1 … n_bays − 1) and subgrade
springs at x_j = j·d/n_sub. On such uniform grids the modal functions sin(kπx/l) are a type-I
discrete sine transform, which the production kernel exploits.

The vehicle starts with its rear wheelset ``boundary_margin`` from the beam start and stops
with its front wheelset ``boundary_margin`` before the beam end. The evaluation window, where
indices are taken, starts ``run_in`` after the rear wheelset's start position plus the wheel
span (every wheelset has run at least ``run_in``) and ends where the rear wheelset can still
reach it.

A settlement wave with ``centre: null`` sits in the middle of the window. In an automatically
sized model (``track_length: null``, the ``fast`` preset) that middle is then moved by less than
half a bay to where the middle of the paper's 200 m model (the ``full`` preset) lies relative to
its fasteners: the indices of a short wave depend on where it starts within a bay of the
discrete supports (``scripts/fast_vs_full.py --phase-scan``), and the full model's grid is the
reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np

from track_env.physics.contact import hertz_coefficient, hertz_stiffness
from track_env.physics.track_params import NumericsParams, SettlementSpec, TrackParams
from track_env.physics.validation import ConfigError, check_plausible
from track_env.physics.vehicle_params import VehicleParams


class ScenarioLike(Protocol):
    """What the layout reads of a scenario (a :class:`track_env.physics.params.ScenarioConfig`).

    A protocol rather than an import: ``params`` builds on this module (the scenario's
    checks call :func:`check_scenario`), so this module must not import ``params``.
    """

    @property
    def vehicle(self) -> VehicleParams:
        """The vehicle."""

    @property
    def track(self) -> TrackParams:
        """The track."""

    @property
    def numerics(self) -> NumericsParams:
        """The numerics preset."""

    @property
    def settlement(self) -> SettlementSpec:
        """The initial settlement."""


STABILITY_LIMIT = 1.9
"""Largest ω·Δt accepted for Zhai's explicit scheme (stable to ≈ 2 undamped)."""

MIN_WINDOW = 20.0
"""Shortest evaluation window of an automatically sized (``track_length: null``) model [m]."""

REFERENCE_TRACK_LENGTH = 200.0
"""Beam length of the reference model, the ``full`` preset's ``track_length`` [m] (paper [S])."""

REFERENCE_RUN_IN = 20.0
"""Run-in of the reference model, the ``full`` preset's ``run_in`` [m]."""


@dataclass(frozen=True)
class Layout:
    """Derived geometry of one scenario (all lengths in m, positions from the beam start)."""

    n_bays: int
    fastener_spacing: float
    subgrade_springs_per_bay: int
    rail_modes: int
    slab_modes: int
    boundary_margin: float
    run_in: float
    wheel_span: float

    @property
    def length(self) -> float:
        """Beam length l [m]."""
        return self.n_bays * self.fastener_spacing

    @property
    def n_fasteners(self) -> int:
        """Number of fasteners (interior grid points of the fastener grid)."""
        return self.n_bays - 1

    @property
    def n_springs(self) -> int:
        """Number of subgrade springs."""
        return self.n_bays * self.subgrade_springs_per_bay - 1

    @property
    def spring_spacing(self) -> float:
        """Subgrade spring spacing d_s [m]."""
        return self.fastener_spacing / self.subgrade_springs_per_bay

    @cached_property
    def fastener_x(self) -> np.ndarray:
        """Fastener positions [m]."""
        return self.fastener_spacing * np.arange(1, self.n_bays)

    @cached_property
    def spring_x(self) -> np.ndarray:
        """Subgrade spring positions [m]."""
        return self.spring_spacing * np.arange(1, self.n_springs + 1)

    @property
    def window(self) -> tuple[float, float]:
        """Evaluation window [start, end] [m]: every wheelset has run ``run_in`` before it."""
        start = self.boundary_margin + self.wheel_span + self.run_in
        end = self.length - self.boundary_margin - self.wheel_span
        return start, end

    @property
    def front_wheel_start(self) -> float:
        """Front wheelset position at t = 0 [m]."""
        return self.boundary_margin + self.wheel_span

    @property
    def front_wheel_end(self) -> float:
        """Front wheelset position at the end of a pass [m]."""
        return self.length - self.boundary_margin


def make_layout(config: ScenarioLike) -> Layout:
    """Build the layout of a scenario (no validation beyond what is needed to size it)."""
    num = config.numerics
    d = config.track.fastener.spacing
    span = config.vehicle.wheel_span
    if num.track_length is not None:
        n_bays = max(4, round(num.track_length / d))
    else:
        wave = config.settlement.wavelength if config.settlement.shape == "cosine" else 0.0
        window = max(MIN_WINDOW, wave + 2 * num.window_padding)
        # one bay more than needed: room for moving the wave to the reference grid position
        length = 2 * num.boundary_margin + 2 * span + num.run_in + window + d
        # round up to a bay count whose FFTs (length 2·n_bays) factor into 2, 3 and 5:
        # one large prime factor makes every step's transforms half again slower
        n_bays = next_smooth(math.ceil(length / d))
    n_fast = n_bays - 1
    rail_modes = max(1, round(num.rail_modes_per_fastener * n_fast))
    slab_modes = max(1, round(num.slab_modes_per_metre * n_bays * d))
    return Layout(
        n_bays=n_bays,
        fastener_spacing=d,
        subgrade_springs_per_bay=num.subgrade_springs_per_bay,
        rail_modes=rail_modes,
        slab_modes=slab_modes,
        boundary_margin=num.boundary_margin,
        run_in=num.run_in,
        wheel_span=span,
    )


def next_smooth(n: int) -> int:
    """The smallest integer ≥ n with no prime factor above 5."""
    m = max(1, n)
    while True:
        k = m
        for p in (2, 3, 5):
            while k % p == 0:
                k //= p
        if k == 1:
            return m
        m += 1


def cosine_settlement(
    x: np.ndarray, amplitude: float, wavelength: float, start: float
) -> np.ndarray:
    """Cosine settlement s(x) = (A/2)[1 − cos(2π(x − x₀)/λ)] on [x₀, x₀ + λ], else 0 [m].

    Args:
        x: positions [m].
        amplitude: trough depth A [m] (downward positive).
        wavelength: λ [m].
        start: x₀ [m].
    """
    xi = (x - start) / wavelength
    s = 0.5 * amplitude * (1.0 - np.cos(2.0 * np.pi * xi))
    return np.where((xi >= 0.0) & (xi <= 1.0), s, 0.0)


def reference_centre_offset(fastener_spacing: float) -> float:
    """Offset [m] of the reference model's window middle past the fastener before it, in [0, d).

    The reference is the paper's 200 m model (the ``full`` preset): ``REFERENCE_TRACK_LENGTH``
    rounded to whole bays, window middle ``(run_in + l)/2`` from the beam start (the margins
    and wheel spans cancel). At d = 0.65 m: l = 200.2 m, middle 110.1 m, offset 0.25 m.
    """
    d = fastener_spacing
    n_bays = max(4, round(REFERENCE_TRACK_LENGTH / d))
    middle = 0.5 * (REFERENCE_RUN_IN + n_bays * d)
    offset = middle - d * math.floor(middle / d + 1e-9)
    return offset if offset > 1e-9 else 0.0


def default_wave_centre(config: ScenarioLike, layout: Layout) -> float:
    """Centre [m] of a settlement wave with ``centre: null``.

    The window middle; in an automatically sized model (``track_length: null``) moved by less
    than half a bay to the reference offset from the fastener grid
    (:func:`reference_centre_offset`), so that the wave sits on the supports as in the
    ``full`` model (the extra bay :func:`make_layout` adds keeps it inside the window).
    """
    w0, w1 = layout.window
    middle = 0.5 * (w0 + w1)
    if config.numerics.track_length is not None:
        return middle
    d = layout.fastener_spacing
    shift = (reference_centre_offset(d) - middle) % d
    if shift > 0.5 * d:
        shift -= d
    return middle + shift


def settlement_extent(config: ScenarioLike, layout: Layout) -> tuple[float, float] | None:
    """Start and end [m] of the configured settlement wave, or None for a flat track."""
    spec = config.settlement
    if spec.shape != "cosine" or spec.amplitude_mm == 0.0:
        return None
    centre = spec.centre if spec.centre is not None else default_wave_centre(config, layout)
    return centre - spec.wavelength / 2, centre + spec.wavelength / 2


def settlement_profile(config: ScenarioLike, layout: Layout) -> np.ndarray:
    """Configured initial settlement at the subgrade springs [m]."""
    extent = settlement_extent(config, layout)
    if extent is None:
        return np.zeros(layout.n_springs)
    return cosine_settlement(
        layout.spring_x,
        config.settlement.amplitude_mm * 1e-3,
        config.settlement.wavelength,
        extent[0],
    )


def max_angular_frequency(
    config: ScenarioLike, layout: Layout, stiffness_factor_max: float = 1.0
) -> float:
    """Upper estimate of the highest natural angular frequency of the coupled model [rad/s].

    A Gershgorin-type bound per beam: highest bending mode + fastener (and subgrade) springs
    seen by that beam + the stiffened Hertz contact at three times the static wheel load.
    ``stiffness_factor_max``: the largest support stiffness factor along the track
    (:mod:`track_env.physics.stiffness`), which scales the subgrade springs.
    """
    tr = config.track
    length = layout.length
    m_r = tr.rail.mass_per_length
    m_b = tr.concrete.mass_per_length / 2
    ei_r = tr.rail.bending_stiffness
    ei_b = tr.concrete.bending_stiffness / 2
    d = layout.fastener_spacing
    alias_r = math.ceil(layout.rail_modes / (layout.n_fasteners + 1))
    alias_b = math.ceil(layout.slab_modes / (layout.n_springs + 1))
    k_p = tr.fastener.stiffness
    k_s = tr.subgrade.reaction_modulus * tr.concrete.support_width / 2 * layout.spring_spacing
    k_s *= stiffness_factor_max
    g = hertz_coefficient(config.vehicle.wheel_radius, tr.hertz_coefficient_scale)
    k_h = hertz_stiffness(3.0 * config.vehicle.static_wheel_load, g)
    w2_rail = (
        ei_r / m_r * (layout.rail_modes * math.pi / length) ** 4
        + alias_r * k_p / (m_r * d)
        + k_h * 2.0 * layout.rail_modes / (m_r * length)
    )
    w2_slab = ei_b / m_b * (layout.slab_modes * math.pi / length) ** 4 + alias_b * (
        k_p / (m_b * d) + k_s / (m_b * layout.spring_spacing)
    )
    w2_wheel = k_h / (config.vehicle.wheelset_mass / 2)
    return math.sqrt(max(w2_rail, w2_slab, w2_wheel))


def check_scenario(config: ScenarioLike) -> None:
    """Cross-section checks of a scenario: model extent, settlement fit, time-step stability."""
    layout = make_layout(config)
    w0, w1 = layout.window
    if w1 - w0 < 1.0:
        raise ConfigError(
            "numerics.track_length",
            config.numerics.track_length,
            f"≥ {2 * layout.boundary_margin + 2 * layout.wheel_span + layout.run_in + 1:.1f} m "
            "(two boundary margins, two wheel spans, the run-in and a window)",
        )
    extent = settlement_extent(config, layout)
    if extent is not None and (extent[0] < w0 - 1e-9 or extent[1] > w1 + 1e-9):
        raise ConfigError(
            "settlement",
            f"wave on [{extent[0]:.2f}, {extent[1]:.2f}] m",
            f"inside the evaluation window [{w0:.2f}, {w1:.2f}] m of this "
            f"{layout.length:.1f} m model (shorten wavelength, move centre or lengthen the track)",
        )
    omega = max_angular_frequency(config, layout)
    dt_max = STABILITY_LIMIT / omega
    if config.numerics.time_step > dt_max:
        # an implausible value (1e30 rail EI, grams for kilograms) is the likelier cause than
        # the time step: name it instead; idealised but stable models are left alone
        check_plausible(config)
        raise ConfigError(
            "numerics.time_step",
            config.numerics.time_step,
            f"(0, {dt_max:.3g}] s for stability of the explicit scheme "
            f"(highest natural frequency ≈ {omega:.0f} rad/s with {layout.rail_modes} rail "
            f"and {layout.slab_modes} slab modes; ω·Δt must stay below {STABILITY_LIMIT})",
        )
