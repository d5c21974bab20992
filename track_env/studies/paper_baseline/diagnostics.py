"""Plausibility checks of one baseline run: zig-zag settlement, stress spikes, growing gaps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Diagnostics", "diagnostics"]

ROUND_OFF_M = 1e-5
"""A profile change below this [m] (0.01 mm) is round-off, not a shape worth checking."""

ZIGZAG_TOL = 0.02
"""Second differences below this share of their largest value do not count as a sign flip."""


@dataclass(frozen=True)
class Diagnostics:
    """Checks for things that look physically wrong in one run (settlement down positive).

    Attributes:
        zigzag_longest_alternation: longest run of springs over which the second difference
            of the final profile change flips sign spring to spring (above
            :data:`ZIGZAG_TOL` of its largest value): 1–2 for a smooth profile, long for a
            spring-to-spring oscillation.
        second_difference_over_max_change: max |Δ²(change)| / max |change| [–].
        stress_spike_ratio_first_pass: largest driving pressure of one spring over the larger
            of its two neighbours', first pass [–].
        stress_spike_ratio_last_pass: the same for the last iteration's pass [–].
        unsupported_length_max_over_run_m: largest static unsupported length after any
            update [m].
        unsupported_length_initial_m: unsupported length of the first pass [m].
        gap_max_over_run_mm: largest static gap after any update [mm].
        gap_initial_mm: largest gap of the first pass [mm].
        first_iteration_increment_mm: largest column settlement after iteration 1 [mm].
        first_iteration_delta_passes: ΔN of iteration 1 [passes].
    """

    zigzag_longest_alternation: int
    second_difference_over_max_change: float
    stress_spike_ratio_first_pass: float
    stress_spike_ratio_last_pass: float
    unsupported_length_max_over_run_m: float
    unsupported_length_initial_m: float
    gap_max_over_run_mm: float
    gap_initial_mm: float
    first_iteration_increment_mm: float
    first_iteration_delta_passes: float


def longest_alternation(d2: np.ndarray, tol: float) -> int:
    """Longest run of values above ``tol`` in magnitude whose sign flips from one to the next."""
    best = run = 0
    prev = 0.0
    for v in d2:
        if abs(v) <= tol:
            run, prev = 0, 0.0
            continue
        run = run + 1 if prev and np.sign(v) != np.sign(prev) else 1
        prev = v
        best = max(best, run)
    return best


def spike_ratio(p: np.ndarray) -> float:
    """Largest ratio of a spring's pressure to the larger of its two neighbours' [–]."""
    if p.size < 3:
        return 1.0
    mid, nb = p[1:-1], np.maximum(p[:-2], p[2:])
    ok = mid > 0
    if not ok.any():
        return 1.0
    return float(np.max(mid[ok] / np.maximum(nb[ok], 1e-9 * mid[ok].max())))


def diagnostics(
    profiles: list[dict[str, np.ndarray]],
    rows: list[dict[str, float]],
    change: np.ndarray,
    inside: np.ndarray,
) -> Diagnostics:
    """The checks of :class:`Diagnostics` for one run folder's contents.

    Args:
        profiles: the per-iteration profiles (``driving_stress_Pa`` per spring).
        rows: the rows of ``iterations.csv``.
        change: final − initial model settlement profile per spring [m].
        inside: which springs lie in the evaluation window.

    Returns:
        The diagnostics.
    """
    d = change[inside]
    scale = float(np.max(np.abs(d))) if d.size else 0.0
    if scale < ROUND_OFF_M:
        scale = 0.0
    d2 = d[2:] - 2 * d[1:-1] + d[:-2] if d.size >= 3 else np.zeros(0)
    d2max = float(np.max(np.abs(d2))) if d2.size else 0.0
    return Diagnostics(
        zigzag_longest_alternation=longest_alternation(d2, ZIGZAG_TOL * d2max) if scale else 0,
        second_difference_over_max_change=d2max / scale if scale else 0.0,
        stress_spike_ratio_first_pass=spike_ratio(profiles[0]["driving_stress_Pa"][inside]),
        stress_spike_ratio_last_pass=spike_ratio(profiles[-1]["driving_stress_Pa"][inside]),
        unsupported_length_max_over_run_m=float(max(r["unsupported_length_after_m"] for r in rows)),
        unsupported_length_initial_m=rows[0]["pass_unsupported_length_m"],
        gap_max_over_run_mm=float(max(r["gap_max_after_mm"] for r in rows)),
        gap_initial_mm=rows[0]["pass_gap_max_mm"],
        first_iteration_increment_mm=rows[0]["max_total_settlement_mm"],
        first_iteration_delta_passes=rows[0]["delta_passes"],
    )
