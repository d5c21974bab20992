"""Random vertical rail-top irregularity η(x) from a track spectrum (physics/README.md §3).

η(x) is in metres, **downward positive**: η > 0 is a dip in the rail top (the convention of
:mod:`track_env.physics.contact`). It is a sample of a stationary Gaussian process with a
one-sided power spectral density S(f), f in cycles/m, restricted to the wavelength band
``[min_wavelength, max_wavelength]`` of an :class:`~track_env.physics.params.IrregularitySpec`.

Spectrum convention used throughout this module: **one-sided** PSD in the spatial frequency
f [cycles/m = 1/m], in **mm²·m** (= mm²/(1/m)), so that the variance is
σ² = ∫ S(f) df over f > 0 in mm².

Generation (spectral-representation method, evaluated by an inverse real FFT):

    η(x) = Σ_k a_k cos(2π f_k x + φ_k),   a_k = sqrt(2 P_k),   φ_k ~ U[0, 2π),

with f_k = k Δf on a uniform grid and P_k = ∫ S df over the frequency bin of harmonic k, cut
to the band. P_k ≈ S(f_k) Δf (the textbook amplitude sqrt(2 S(f_k) Δf)); integrating S over
each bin instead makes the ensemble variance equal ∫ S df over the band exactly, however
coarse the grid is at the steep low-frequency end. The FFT period N·dx is at least twice the
requested length and 16 times the longest wavelength, so the profile does not repeat within
the track, its two ends are not artificially correlated, and the lowest octave holds at least
sixteen harmonics.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from track_env.physics.params import IrregularitySpec

# --------------------------------------------------------------------------------------------
# Spectra
# --------------------------------------------------------------------------------------------

_CHN_BREAKS = np.array([0.0187, 0.0474, 0.1533])
"""Breakpoints of the Chinese spectrum [1/m] (wavelengths ≈ 53.5 m, 21.1 m, 6.52 m)."""
_CHN_A = np.array([1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4])
"""Coefficients A of S = A/fⁿ per piece [mm²·m·(1/m)ⁿ]."""
_CHN_N = np.array([3.3891, 1.9271, 1.3643, 3.4516])
"""Exponents n of S = A/fⁿ per piece."""

# Continuity at the breakpoints (checked numerically, not given by the source): the pieces
# join almost but not exactly. Right/left value ratio at 0.0187: 1.0040 (7.584 → 7.614 mm²·m),
# at 0.0474: 0.9994 (1.2683 → 1.2675), at 0.1533: 1.0004 (0.25555 → 0.25565). The exact
# crossings of neighbouring power laws are at 0.018649, 0.047451 and 0.153329 1/m, i.e. the
# published breakpoints are the crossings rounded to 3–4 digits. The jumps (≤ 0.4 %) are
# negligible for the variance and we keep the breakpoints as published.

_GER_OMEGA_C = 0.8246
"""Ω_c of the German spectrum [rad/m]."""
_GER_OMEGA_R = 0.0206
"""Ω_r of the German spectrum [rad/m]."""
_GER_A_V = 4.032e-7
"""A_v of the German low-disturbance spectrum [m²·rad/m]."""


def psd_chinese_hsr(f: ArrayLike) -> np.ndarray:
    """Chinese high-speed ballastless-track spectrum, vertical profile (physics/README.md §3).

    S(f) = A/fⁿ, piecewise in f: f < 0.0187: A 1.0544e-5, n 3.3891; 0.0187 ≤ f < 0.0474:
    A 3.5588e-3, n 1.9271; 0.0474 ≤ f < 0.1533: A 1.9784e-2, n 1.3643; f ≥ 0.1533:
    A 3.9488e-4, n 3.4516.

    Source: coefficients as used in public vehicle–track simulation code ([S], physics/README.md);
    they have **not** been checked against the standard TB/T 3352-2014 itself. The pieces
    join to within 0.4 % at the breakpoints (see the comment at ``_CHN_A``).

    Args:
        f: Spatial frequency [cycles/m], > 0 (scalar or array).

    Returns:
        One-sided PSD S(f) [mm²·m], float64, same shape as ``f``.

    Raises:
        ValueError: If any frequency is not positive.
    """
    f = np.asarray(f, dtype=np.float64)
    if np.any(~(f > 0.0)):
        raise ValueError("psd_chinese_hsr: frequencies must be > 0 cycles/m")
    piece = np.searchsorted(_CHN_BREAKS, f, side="right")
    return _CHN_A[piece] / f ** _CHN_N[piece]


def psd_german_low(f: ArrayLike) -> np.ndarray:
    """German low-disturbance vertical-profile spectrum, in this module's convention.

    The published form is S_v(Ω) = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)) with Ω_c = 0.8246 rad/m,
    Ω_r = 0.0206 rad/m, A_v = 4.032e-7 m²·rad/m, Ω in rad/m and S_v in m²/(rad/m).

    Assumed convention: S_v is **one-sided in Ω** (variance = ∫₀^∞ S_v dΩ), the usual reading
    in the vehicle–track literature. With Ω = 2πf, equal variance in equal bands,
    S_v(Ω) dΩ = S(f) df, gives

        S(f) [mm²·m] = 2π · S_v(2πf) [m²/(rad/m)] · 1e6 [mm²/m²].

    If the source meant a two-sided S_v, the variance would be twice and the RMS √2 times
    what this function implies.

    Args:
        f: Spatial frequency [cycles/m], ≥ 0 (scalar or array).

    Returns:
        One-sided PSD S(f) [mm²·m], float64, same shape as ``f``.

    Raises:
        ValueError: If any frequency is negative.
    """
    f = np.asarray(f, dtype=np.float64)
    if np.any(~(f >= 0.0)):
        raise ValueError("psd_german_low: frequencies must be >= 0 cycles/m")
    om2 = (2.0 * np.pi * f) ** 2
    s_v = _GER_A_V * _GER_OMEGA_C**2 / ((om2 + _GER_OMEGA_R**2) * (om2 + _GER_OMEGA_C**2))
    return 2.0 * np.pi * s_v * 1e6


SPECTRA: dict[str, Callable[[ArrayLike], np.ndarray]] = {
    "chinese_hsr": psd_chinese_hsr,
    "german_low": psd_german_low,
}
"""PSD functions [mm²·m of cycles/m] by the names that ``IrregularitySpec.spectrum`` allows."""

# --------------------------------------------------------------------------------------------
# Profile generation
# --------------------------------------------------------------------------------------------

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)
_PERIOD_PER_LENGTH = 2.0
_PERIOD_PER_MAX_WAVELENGTH = 16.0


def _band_powers(
    psd: Callable[[ArrayLike], np.ndarray], lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """∫ psd df over each interval [lo, hi] by 8-point Gauss–Legendre [units of psd·(1/m)]."""
    half = 0.5 * (hi - lo)
    mid = 0.5 * (hi + lo)
    f = mid[:, None] + half[:, None] * _GL_NODES[None, :]
    return half * (psd(f) @ _GL_WEIGHTS)


def irregularity_profile(
    spec: IrregularitySpec,
    length: float,
    dx: float = 0.05,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Random vertical rail-top irregularity η at x = 0, dx, 2dx, … (≥ ``length``).

    Spectral representation with harmonics spanning [1/max_wavelength, 1/min_wavelength]
    (see the module docstring), evaluated by one inverse real FFT; amplitudes multiplied by
    ``spec.scale``. ``spec.enabled`` is **not** consulted: the caller decides whether to use
    the profile. The sample mean is removed, so the result has zero mean exactly (this also
    removes a small part of the longest-wavelength variance on short tracks). The profile is
    not a prefix-stable stream: the same seed with a different ``length`` or ``dx`` gives a
    different profile.

    Args:
        spec: Spectrum name, wavelength band [m], seed and amplitude scale.
        length: Track length to cover [m], > 0. Samples run from x = 0 to the first multiple
            of ``dx`` that is ≥ ``length``.
        dx: Sample spacing [m], > 0 and ≤ min_wavelength/2 (the band must lie below the
            Nyquist frequency 1/(2 dx)).
        rng: Random generator for the phases; ``None`` uses ``np.random.default_rng(spec.seed)``.
            The global numpy RNG is never used.

    Returns:
        η [m], float64, shape (ceil(length/dx) + 1,), downward positive, zero mean.

    Raises:
        ValueError: If ``length`` or ``dx`` is not positive, ``dx`` does not resolve
            ``min_wavelength``, or the spectrum name is unknown.
    """
    if not (length > 0.0) or not np.isfinite(length):
        raise ValueError(f"irregularity_profile: length = {length!r} must be a positive number")
    if not (dx > 0.0) or not np.isfinite(dx):
        raise ValueError(f"irregularity_profile: dx = {dx!r} must be a positive number")
    if dx > 0.5 * spec.min_wavelength * (1.0 + 1e-12):
        raise ValueError(
            f"irregularity_profile: dx = {dx} m does not resolve min_wavelength = "
            f"{spec.min_wavelength} m (need dx <= min_wavelength/2)"
        )
    try:
        psd = SPECTRA[spec.spectrum]
    except KeyError:
        raise ValueError(
            f"irregularity_profile: unknown spectrum {spec.spectrum!r}; known: {', '.join(SPECTRA)}"
        ) from None
    if rng is None:
        rng = np.random.default_rng(spec.seed)

    n_pts = int(np.ceil(length / dx - 1e-9)) + 1
    period = max(_PERIOD_PER_LENGTH * length, _PERIOD_PER_MAX_WAVELENGTH * spec.max_wavelength)
    n_fft = 1 << int(np.ceil(np.log2(max(period / dx, n_pts))))
    df = 1.0 / (n_fft * dx)

    f_lo, f_hi = 1.0 / spec.max_wavelength, 1.0 / spec.min_wavelength
    k_first = max(int(np.floor(f_lo / df + 0.5)), 1)
    k_last = min(int(np.floor(f_hi / df + 0.5)), n_fft // 2 - 1)  # never the Nyquist bin
    k = np.arange(k_first, k_last + 1)
    # Bin edges cover [f_lo, f_hi] exactly: inner edges at (k ± ½) Δf, outer ones at the band.
    edges = (np.arange(k_first, k_last + 2) - 0.5) * df
    edges[0], edges[-1] = f_lo, f_hi
    power_mm2 = _band_powers(psd, edges[:-1], edges[1:])
    amp = spec.scale * np.sqrt(2.0 * power_mm2 * 1e-6)  # metres

    phase = rng.uniform(0.0, 2.0 * np.pi, size=k.size)
    coef = np.zeros(n_fft // 2 + 1, dtype=np.complex128)
    # irfft(c)[j] = (2/N) Σ_k Re(c_k e^{2πi kj/N}) for 0 < k < N/2, so c_k = (N/2) a_k e^{iφ_k}.
    coef[k] = 0.5 * n_fft * amp * np.exp(1j * phase)
    eta = np.fft.irfft(coef, n=n_fft)[:n_pts]
    eta -= eta.mean()
    return eta
