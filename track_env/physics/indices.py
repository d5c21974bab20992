"""Track-geometry measures and the headline indices of a pass."""

from __future__ import annotations

import numpy as np

HEADLINE_INDICES = (
    "wheel_rail_force_max_kN",
    "wheel_rail_force_min_kN",
    "wheel_unloading_rate",
    "carbody_acceleration_max_ms2",
    "fastener_force_max_kN",
    "subgrade_stress_max_kPa",
    "rail_deflection_max_mm",
)
"""The pass indices fidelity comparisons are judged on (fast vs full, kernel vs reference)."""

FIDELITY_TOLERANCE = 0.05
"""Largest relative difference of a headline index between the fast and full presets."""

FIDELITY_FLOORS = {
    "wheel_unloading_rate": 2e-3,
    "carbody_acceleration_max_ms2": 1e-3,
}
"""Absolute tolerance of indices whose full value can be ~0 (flat track: unloading rate 0.0008,
car-body acceleration 6e-5 m/s², both start-up residue of a smooth track, where 5 % of the value
is below the numerics' noise). 2e-3 is 0.11 kN of a 55.9 kN wheel load and 5 % of the smallest
non-zero scenario's rate (0.043, λ 40 m / A 10 mm); 1e-3 m/s² is 0.3 % of the smallest
scenario's car-body acceleration (0.33 m/s²). Each floor only acts where 5 % of |full| is
below it, i.e. on the flat track."""


def within_fidelity(key: str, value: float, reference: float) -> bool:
    """Whether ``value`` is within the fidelity tolerance of ``reference`` for index ``key``.

    |value − reference| ≤ max(``FIDELITY_TOLERANCE`` · |reference|, the key's floor).
    """
    allowed = max(FIDELITY_TOLERANCE * abs(reference), FIDELITY_FLOORS.get(key, 0.0))
    return abs(value - reference) <= allowed


def chord_offsets(x: np.ndarray, z: np.ndarray, chord: float) -> np.ndarray:
    """Mid-chord offsets (versines) of a profile z(x) on a chord of length ``chord`` [m].

    v(x) = z(x) − ½[z(x − c/2) + z(x + c/2)], evaluated where the whole chord lies on the
    profile (NaN elsewhere); z is interpolated linearly. Downward positive: v > 0 is a dip.
    """
    half = chord / 2
    inside = (x - half >= x[0]) & (x + half <= x[-1])
    out = np.full_like(z, np.nan, dtype=float)
    xi = x[inside]
    out[inside] = z[inside] - 0.5 * (np.interp(xi - half, x, z) + np.interp(xi + half, x, z))
    return out


def max_abs_in(x: np.ndarray, values: np.ndarray, window: tuple[float, float]) -> float:
    """Largest |value| with x inside ``window`` (NaNs ignored; 0 if none)."""
    sel = (x >= window[0]) & (x <= window[1]) & np.isfinite(values)
    return float(np.max(np.abs(values[sel]))) if np.any(sel) else 0.0


def max_in(x: np.ndarray, values: np.ndarray, window: tuple[float, float]) -> float:
    """Largest value with x inside ``window``."""
    sel = (x >= window[0]) & (x <= window[1])
    return float(np.max(values[sel])) if np.any(sel) else 0.0


GAP_TOLERANCE = 1e-5
"""Gaps below this [m] (0.01 mm) do not count as lost support: below engineering significance
and of the order of the static solution's sensitivity to the spring sampling."""


def unsupported_length(
    gap: np.ndarray,
    spacing: float,
    window: tuple[float, float] | None = None,
    x: np.ndarray | None = None,
) -> float:
    """Length of track whose subgrade springs have lost contact (gap > 0.01 mm) [m].

    Each spring stands for ``spacing`` metres of support.
    """
    lost = gap > GAP_TOLERANCE
    if window is not None and x is not None:
        lost &= (x >= window[0]) & (x <= window[1])
    return float(np.count_nonzero(lost) * spacing)
