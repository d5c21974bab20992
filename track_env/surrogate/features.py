"""What the pass surrogate sees and predicts, per support position, in scaled units (numpy).

The surrogate works on the support grid: one subgrade spring per fastener bay, at the
fasteners (x_i = (i + 1)·d), so a spring and its fastener share a position and every profile
is one row of a ``(channels, n)`` array. The network is convolutional along x, so it runs on
any model length with that spacing: the environment's model and the paper scenarios' models
alike.

Inputs (:data:`INPUT_CHANNELS`) are the exact static state of the track and its condition —
what the coupled model starts each pass from — plus where each position sits relative to the
vehicle's start, the end of its run and the evaluation window. Displacements enter relative to
their mean over the window (a uniform settlement changes no dynamics).

Targets (:data:`TARGET_CHANNELS`) are the pass's dynamic envelopes as increments over the
static state, and three per-position proxies of the vehicle's extremes whose maximum (minimum)
over the window is the index (:data:`SCALAR_REDUCTIONS`). All in the scales below, so every
channel is O(1). Sign conventions as in the physics: displacement downward positive, forces
and pressures compression positive.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from track_env.physics.system import DynamicEnvelopes, TrackSystem

__all__ = [
    "INPUT_CHANNELS",
    "SCALAR_REDUCTIONS",
    "TARGET_CHANNELS",
    "Grid",
    "encode_inputs",
    "encode_targets",
    "decode_batch",
    "envelopes_at",
]

MM = 1e-3
"""Displacement scale [m]."""
PRESSURE = 1e4
"""Pressure scale [Pa]."""
FORCE = 1e4
"""Fastener-force scale [N]."""
WHEEL = 1e4
"""Wheel-force scale [N]."""
POSITION = 10.0
"""Scale of the position channels [m]; they saturate at ±3 scales."""

INPUT_CHANNELS = (
    "settlement_mm",  # relative to its window mean
    "shims_mm",
    "static_rail_mm",  # relative to its window mean
    "static_slab_mm",  # relative to its window mean
    "static_gap_mm",
    "static_pressure_1e4Pa",
    "past_start",  # (x − front wheel start)/10 m, clipped to [−3, 3]
    "before_end",  # (front wheel end − x)/10 m, clipped
    "in_window",  # 1 inside the evaluation window, else 0
)
TARGET_CHANNELS = (
    "pressure_max_over_static_1e4Pa",  # p_max − p_static
    "pressure_amplitude_1e4Pa",  # p_max − p_min
    "compression_min_mm",
    "slab_deflection_mm",  # slab_max − static slab
    "fastener_force_max_1e4N",
    "rail_deflection_mm",  # rail_max − static rail
    "wheel_force_max_proxy",  # (F − static wheel load)/1e4 N; max over the window
    "wheel_force_min_proxy",  # (F − static wheel load)/1e4 N; min over the window
    "carbody_acceleration_proxy",  # m/s²; max over the window
)
SCALAR_REDUCTIONS = {6: "max", 7: "min", 8: "max"}
"""Target channel → how the window reduces it to the pass index."""
N_PROFILE_TARGETS = 6


@dataclass(frozen=True, eq=False)
class Grid:
    """Where the supports are, relative to the vehicle's run (one model's layout).

    Attributes:
        x: support positions [m] (springs = fasteners).
        window: evaluation window [m].
        front_start: front wheelset position at the start of the pass [m].
        front_end: front wheelset position at its end [m].
        spring_area: area one subgrade spring stands for [m²].
        static_wheel_load: static wheel–rail force [N].
    """

    x: np.ndarray
    window: tuple[float, float]
    front_start: float
    front_end: float
    spring_area: float
    static_wheel_load: float

    @classmethod
    def of(cls, system: TrackSystem) -> Grid:
        """The grid of a model (``ValueError`` unless one spring per fastener, aligned)."""
        lay, m = system.layout, system.model
        if lay.n_springs != lay.n_fasteners or not np.allclose(lay.spring_x, lay.fastener_x):
            raise ValueError(
                f"numerics.subgrade_springs_per_bay = {lay.subgrade_springs_per_bay}; the pass "
                "surrogate needs 1 (one subgrade spring at each fastener)"
            )
        return cls(
            x=np.asarray(lay.spring_x, dtype=float),
            window=tuple(float(w) for w in lay.window),
            front_start=float(lay.front_wheel_start),
            front_end=float(lay.front_wheel_end),
            spring_area=float(m.spring_area),
            static_wheel_load=float(m.static_wheel_load),
        )

    # the grid is frozen, so what follows is computed once per grid (every pass asks for it)
    @cached_property
    def key(self) -> tuple:
        """Identity of the grid by value: models with equal keys share one network batch."""
        return (
            self.x.size,
            float(self.x[0]),
            self.window,
            self.front_start,
            self.front_end,
            self.spring_area,
            self.static_wheel_load,
        )

    @cached_property
    def in_window(self) -> np.ndarray:
        """Mask of the supports inside the window (computed once: do not modify it).

        Left writeable because torch warns when it wraps a read-only array (``as_tensor``).
        """
        w0, w1 = self.window
        return (self.x >= w0) & (self.x <= w1)

    @cached_property
    def _positions(self) -> np.ndarray:
        """:meth:`position_channels`, computed once (read-only)."""
        past = np.clip((self.x - self.front_start) / POSITION, -3.0, 3.0)
        before = np.clip((self.front_end - self.x) / POSITION, -3.0, 3.0)
        pos = np.stack([past, before, self.in_window.astype(float)])
        pos.flags.writeable = False
        return pos

    def position_channels(self) -> np.ndarray:
        """``(3, n)``: past_start, before_end, in_window (a new array)."""
        return self._positions.copy()


def _relative(profile: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``profile`` (…, n) minus its mean over ``mask``."""
    return profile - profile[..., mask].mean(axis=-1, keepdims=True)


def encode_inputs(
    grid: Grid,
    settlement: np.ndarray,
    shims: np.ndarray,
    rail: np.ndarray,
    slab: np.ndarray,
    gap: np.ndarray,
    subgrade_force: np.ndarray,
) -> np.ndarray:
    """The network input ``(B, len(INPUT_CHANNELS), n)`` float32 for B states.

    Every profile is ``(B, n)`` or ``(n,)`` [m; force N]: settlement (condition), shims,
    static rail displacement, static slab displacement, gap and subgrade spring force.
    """
    mask = grid.in_window
    profiles = [np.atleast_2d(np.asarray(a, dtype=float)) for a in (settlement, shims, rail)]
    profiles += [np.atleast_2d(np.asarray(a, dtype=float)) for a in (slab, gap, subgrade_force)]
    s, sh, r, b, g, f = profiles
    b_count = s.shape[0]
    pos = np.broadcast_to(grid._positions, (b_count, 3, grid.x.size))
    physical = np.stack(
        [
            _relative(s, mask) / MM,
            sh / MM,
            _relative(r, mask) / MM,
            _relative(b, mask) / MM,
            g / MM,
            f / grid.spring_area / PRESSURE,
        ],
        axis=1,
    )
    return np.concatenate([physical, pos], axis=1).astype(np.float32)


def encode_targets(
    grid: Grid,
    rail: np.ndarray,
    slab: np.ndarray,
    subgrade_force: np.ndarray,
    envelopes: dict[str, np.ndarray],
    indices: dict[str, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Training targets: profiles ``(B, 6, n)`` and scalars ``(B, 3)`` (float32).

    Args:
        grid: the model's grid.
        rail: static rail displacement ``(B, n)`` [m].
        slab: static slab displacement ``(B, n)`` [m].
        subgrade_force: static subgrade spring force ``(B, n)`` [N].
        envelopes: ``(B, n)`` arrays under the ``PassResult.envelopes`` keys
            ``subgrade_pressure_max_Pa``, ``subgrade_pressure_min_Pa``,
            ``subgrade_compression_min_m``, ``slab_displacement_max_m``,
            ``fastener_force_max_N``, ``rail_displacement_max_m``.
        indices: ``(B,)`` arrays of ``wheel_rail_force_max_kN``, ``wheel_rail_force_min_kN``,
            ``carbody_acceleration_max_ms2``.
    """
    p_static = np.asarray(subgrade_force) / grid.spring_area
    p_max = envelopes["subgrade_pressure_max_Pa"]
    profiles = np.stack(
        [
            (p_max - p_static) / PRESSURE,
            (p_max - envelopes["subgrade_pressure_min_Pa"]) / PRESSURE,
            envelopes["subgrade_compression_min_m"] / MM,
            (envelopes["slab_displacement_max_m"] - slab) / MM,
            envelopes["fastener_force_max_N"] / FORCE,
            (envelopes["rail_displacement_max_m"] - rail) / MM,
        ],
        axis=1,
    )
    p0 = grid.static_wheel_load
    scalars = np.stack(
        [
            (np.asarray(indices["wheel_rail_force_max_kN"]) * 1e3 - p0) / WHEEL,
            (np.asarray(indices["wheel_rail_force_min_kN"]) * 1e3 - p0) / WHEEL,
            np.asarray(indices["carbody_acceleration_max_ms2"]),
        ],
        axis=1,
    )
    return profiles.astype(np.float32), scalars.astype(np.float32)


def decode_batch(
    grid: Grid,
    profiles: np.ndarray,
    scalars: np.ndarray,
    rail: np.ndarray,
    slab: np.ndarray,
    subgrade_force: np.ndarray,
) -> dict[str, np.ndarray]:
    """The network's scaled outputs for B states back in SI (vectorised).

    Args:
        grid: the model's grid.
        profiles: ``(B, 6, n)`` scaled target profiles (:data:`TARGET_CHANNELS` 0–5).
        scalars: ``(B, 3)`` window-reduced proxies (wheel force max, min, car-body acceleration).
        rail: static rail displacement ``(B, n)`` [m].
        slab: static slab displacement ``(B, n)`` [m].
        subgrade_force: static subgrade spring force ``(B, n)`` [N].

    Returns:
        ``pressure_max``/``pressure_min`` [Pa], ``compression_min``, ``rail_max``,
        ``slab_max`` [m], ``fastener_force_max`` [N] ``(B, n)``; ``wheel_force_max``,
        ``wheel_force_min`` [N], ``carbody_acceleration_max`` [m/s²] ``(B,)``. Kept physical:
        p_max ≥ p_min ≥ 0 (the non-tension spring), wheel force ≥ 0 (contact is lost, not
        pulled), max ≥ min, acceleration ≥ 0.
    """
    profiles = np.asarray(profiles, dtype=float)
    scalars = np.asarray(scalars, dtype=float)
    p_static = np.asarray(subgrade_force, dtype=float) / grid.spring_area
    p_max = np.maximum(p_static + profiles[:, 0] * PRESSURE, 0.0)
    p_min = np.clip(p_max - np.maximum(profiles[:, 1], 0.0) * PRESSURE, 0.0, None)
    p0 = grid.static_wheel_load
    wheel_min = np.maximum(p0 + scalars[:, 1] * WHEEL, 0.0)
    return {
        "pressure_max": p_max,
        "pressure_min": p_min,
        "compression_min": profiles[:, 2] * MM,
        "slab_max": np.asarray(slab) + profiles[:, 3] * MM,
        "fastener_force_max": profiles[:, 4] * FORCE,
        "rail_max": np.asarray(rail) + profiles[:, 5] * MM,
        "wheel_force_max": np.maximum(p0 + scalars[:, 0] * WHEEL, wheel_min),
        "wheel_force_min": wheel_min,
        "carbody_acceleration_max": np.maximum(scalars[:, 2], 0.0),
    }


def envelopes_at(grid: Grid, decoded: dict[str, np.ndarray], i: int) -> DynamicEnvelopes:
    """State ``i`` of :func:`decode_batch`'s output as :class:`DynamicEnvelopes`."""
    area = grid.spring_area
    return DynamicEnvelopes(
        fastener_force_max=decoded["fastener_force_max"][i],
        spring_force_max=decoded["pressure_max"][i] * area,
        spring_force_min=decoded["pressure_min"][i] * area,
        compression_min=decoded["compression_min"][i],
        rail_max=decoded["rail_max"][i],
        slab_max=decoded["slab_max"][i],
        wheel_force_max=float(decoded["wheel_force_max"][i]),
        wheel_force_min=float(decoded["wheel_force_min"][i]),
        carbody_acceleration_max=float(decoded["carbody_acceleration_max"][i]),
    )
