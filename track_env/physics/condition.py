"""Track condition (settlement, shims) and the guard on every per-point profile along the track.

:func:`check_profile` is the one check of such arrays: right grid length, finite, inside
physical bounds, with a message naming the quantity, its unit and bound and the first
offending value (``settlement[12] = 20 m is outside ±0.5 m (metres, downward positive; did
you pass millimetres?)``). :class:`TrackCondition` applies the bounds that need no system;
``TrackSystem.check_condition`` adds the grid lengths and the fastener adjustment range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SETTLEMENT_LIMIT = 0.5
"""Largest |settlement| a condition accepts [m]: beyond it the array is a unit slip."""

BOUND_SLACK = 1e-9
"""Rounding slack at the bounds [m] (a shim clipped to its range may round past it)."""

SETTLEMENT_MEANING = "downward positive"
SHIM_MEANING = "positive lifts the rail"


def check_profile(
    quantity: str,
    values: np.ndarray,
    *,
    bounds: tuple[float, float],
    meaning: str,
    size: int | None = None,
    per: str = "",
    source: str = "",
) -> np.ndarray:
    """A read-only float copy of a profile along the track [m], or a ``ValueError``.

    One check for every per-point array of a track condition (settlement, shims, grouting
    lift, ...), so that a unit slip (millimetres passed as metres) or a wrong grid fails at
    the boundary instead of returning a 7 000 kN wheel force.

    Args:
        quantity: its name in messages (``"settlement"``).
        values: the profile [m], one value per point of its grid.
        bounds: inclusive ``(lo, hi)`` [m].
        meaning: the sign convention, for messages (``"downward positive"``).
        size: the required length (None: any length).
        per: what one value belongs to (``"subgrade spring"``), for the length message.
        source: where the bounds come from (``"the fastener adjustment range"``).

    Raises:
        ValueError: not 1-D, wrong length, a non-finite value or a value out of bounds; the
            message names the quantity, its unit and bound, and the first offending index
            and value.
    """
    arr = np.array(values, dtype=float)
    unit = f"metres, {meaning}"
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = "a 1-D array" if size is None else f"shape ({size},), one value per {per}"
        raise ValueError(f"{quantity} has shape {arr.shape}; expected {want} ({unit})")
    lo, hi = bounds
    finite = np.isfinite(arr)
    bad = np.flatnonzero(~finite | (arr < lo - BOUND_SLACK) | (arr > hi + BOUND_SLACK))
    if bad.size:
        i = int(bad[0])
        v = float(arr[i])
        more = f"; {bad.size - 1} more values out of range" if bad.size > 1 else ""
        if not finite[i]:
            raise ValueError(f"{quantity}[{i}] = {v} is not finite ({unit}){more}")
        span = f"±{hi:g} m" if lo == -hi else f"[{lo:g}, {hi:g}] m"
        where = f", {source}" if source else ""
        # a value far beyond the bound that would fit it in millimetres: the likely slip
        scale = 2.0 * max(abs(lo), abs(hi))
        mm = lo <= v * 1e-3 <= hi and abs(v) > scale
        hint = "; did you pass millimetres?" if mm else ""
        raise ValueError(f"{quantity}[{i}] = {v:g} m is outside {span}{where} ({unit}{hint}){more}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class TrackCondition:
    """The part of the track that changes over its life (explicit, immutable).

    Built from arrays in metres; a non-finite value or |settlement| > ``SETTLEMENT_LIMIT``
    raises ``ValueError`` here, a wrong length or a shim outside the fastener's range as soon
    as a ``TrackSystem`` gets the condition (``TrackSystem.check_condition``).

    Attributes:
        settlement: subgrade surface settlement at each subgrade spring [m], downward positive.
        shims: fastener height adjustment at each fastener [m], positive lifts the rail.
    """

    settlement: np.ndarray
    shims: np.ndarray

    def __post_init__(self) -> None:
        limit = (-SETTLEMENT_LIMIT, SETTLEMENT_LIMIT)
        settlement = check_profile(
            "settlement", self.settlement, bounds=limit, meaning=SETTLEMENT_MEANING
        )
        # the shims' bounds are the fastener's range, known to the system (check_condition)
        any_value = (-np.inf, np.inf)
        shims = check_profile("shims", self.shims, bounds=any_value, meaning=SHIM_MEANING)
        object.__setattr__(self, "settlement", settlement)
        object.__setattr__(self, "shims", shims)
