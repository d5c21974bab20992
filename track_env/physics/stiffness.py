"""Support stiffness that varies along the track: a factor of the subgrade reaction modulus.

The subgrade is a row of non-tension Winkler springs, k_s = k·(B/2)·d_s each (reaction
modulus k, half support width B/2, spring spacing d_s; :mod:`track_env.physics.model`). A
*support stiffness profile* gives spring j the stiffness f_j·k_s, with f_j > 0 a dimensionless
factor (1: the configured subgrade). It describes what the track stands on, not its state, so
it belongs to the :class:`~track_env.physics.system.TrackSystem` (constructor argument
``support_stiffness`` or :meth:`~track_env.physics.system.TrackSystem.set_support_stiffness`),
not to the :class:`~track_env.physics.condition.TrackCondition` that the long-term loop
replaces every pass; it is given per spring (the grid every solver works on), and
:func:`stiffness_profile` interpolates a profile given as (position, factor) points onto that
grid, e.g. a structure three times as stiff as the subgrade up to x = 97.5 m, ramping linearly
over 5 m to the plain subgrade at 102.5 m (the step's middle at 100 m)::

    factor = stiffness_profile(system.layout.spring_x, [97.5, 102.5], [3.0, 1.0])
    system.set_support_stiffness(factor)

What the factor scales:

* the spring stiffness k_s in the pass kernel (``point`` and ``linear_gap`` contact), the
  static solve and the dense reference pass. With ``linear_gap`` the pressure inside the bay
  between springs a and b uses the bay's mean stiffness (f_a + f_b)/2·k_s (the half bays
  beyond the end springs their own), which keeps the static contact energy convex and its
  forces its exact gradient;
* with ``subgrade.contact_model: soil_layer`` the ground and contact springs of each spring
  (k_g, k_c), so the layer in series is still f_j·k_s;
* not the subgrade damping c_s: it is configured per area (``subgrade.damping_per_area``)
  independently of the modulus, and a profile changes only what it names.

Without a profile (None) every solver keeps its scalar path, bit for bit the model before
profiles existed; a profile of ones gives the same numbers (x·1.0 = x in IEEE arithmetic),
which the tests check.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["STIFFNESS_FACTOR_BOUNDS", "check_stiffness_factor", "stiffness_profile"]

STIFFNESS_FACTOR_BOUNDS = (1e-3, 1e3)
"""Inclusive range of a support stiffness factor: beyond it the value is a unit slip."""


def stiffness_profile(
    x: np.ndarray, positions: Sequence[float], factors: Sequence[float]
) -> np.ndarray:
    """A support stiffness factor at positions ``x`` [m], piecewise linear between points.

    Args:
        x: where to evaluate, usually ``layout.spring_x`` [m].
        positions: increasing positions along the model beam [m].
        factors: the factor at each position (dimensionless, > 0); constant beyond the first
            and the last position.

    Raises:
        ValueError: positions not strictly increasing, lengths differ or a factor is outside
            :data:`STIFFNESS_FACTOR_BOUNDS`.
    """
    pos = np.asarray(positions, dtype=float)
    fac = np.asarray(factors, dtype=float)
    if pos.ndim != 1 or pos.shape != fac.shape or len(pos) == 0:
        raise ValueError(
            f"stiffness profile: positions {pos.shape} and factors {fac.shape} must be "
            "1-D of the same, non-zero length"
        )
    if not (np.isfinite(pos).all() and np.all(np.diff(pos) > 0)):
        raise ValueError(f"stiffness profile: positions {pos.tolist()} must be finite, increasing")
    check_stiffness_factor(fac)
    return np.interp(np.asarray(x, dtype=float), pos, fac)


def check_stiffness_factor(values: np.ndarray, size: int | None = None) -> np.ndarray:
    """A read-only float copy of a per-spring stiffness factor, or a ``ValueError``.

    Args:
        values: the factor at each subgrade spring (dimensionless).
        size: the required length (the number of subgrade springs); None: any.

    Raises:
        ValueError: not 1-D, wrong length, not finite or outside
            :data:`STIFFNESS_FACTOR_BOUNDS`; the message names the first offending value.
    """
    arr = np.array(values, dtype=float)
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = "a 1-D array" if size is None else f"shape ({size},), one value per subgrade spring"
        raise ValueError(f"support stiffness factor has shape {arr.shape}; expected {want}")
    lo, hi = STIFFNESS_FACTOR_BOUNDS
    bad = np.flatnonzero(~np.isfinite(arr) | (arr < lo) | (arr > hi))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"support stiffness factor[{i}] = {arr[i]:g} is outside [{lo:g}, {hi:g}] "
            "(dimensionless multiplier of the subgrade reaction modulus)"
        )
    arr.setflags(write=False)
    return arr
