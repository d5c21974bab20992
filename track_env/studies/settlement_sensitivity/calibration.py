"""Calibrate a combination's free constant on the flat track's field bounds.

The free constant is ``strength_scale``, one factor k on every static strength σ_s (the
[A] quantity of the law; a, b, m stay as published). The flat, smooth track settles
uniformly under the reference pressure: S(N) = Σ_i a_i·(σ_i/(k·σ_s,i))^{m_i}·N^{b_i}·h_i/100
with N load cycles. k is chosen so that S(4 × 10⁶ cycles) = 2 mm (a calculated study of an
improved-granite high-speed embankment reports < 2 mm after 4 × 10⁶ loadings), and the
result is checked against the 15 mm post-construction limit [S] over a 100-year design life.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from track_env.physics import ScenarioConfig
from track_env.physics.longterm import LongTermSimulation
from track_env.studies.settlement_sensitivity.combinations import Combination, configure

__all__ = [
    "DESIGN_LIFE_YEARS",
    "LIMIT_MM",
    "TARGET_CYCLES",
    "TARGET_MM",
    "TOLERANCE",
    "Calibration",
    "calibrate",
    "flat_settlement_mm",
]

TARGET_CYCLES = 4.0e6
"""Load cycles N of the calibration point (loadings of the subgrade, not vehicle passes)."""

TARGET_MM = 2.0
"""Flat-track settlement at :data:`TARGET_CYCLES` [mm]."""

TOLERANCE = 1e-6
"""Relative tolerance of the calibrated settlement on :data:`TARGET_MM`."""

LIMIT_MM = 15.0
"""Post-construction settlement limit of a ballastless-track subgrade [mm] [S]."""

DESIGN_LIFE_YEARS = 100.0
"""Design life the limit applies to [years] [S]."""


@dataclass(frozen=True)
class Calibration:
    """A combination's calibrated strength scale and the flat track's settlement with it.

    Attributes:
        combination: the combination's label.
        strength_scale: k, the factor on every σ_s [–].
        reference_stress_kPa: driving surface pressure of the flat track [kPa].
        settlement_at_target_mm: S at :data:`TARGET_CYCLES` [mm].
        settlement_30y_mm: S after 30 years of the combination's traffic [mm].
        settlement_design_life_mm: S after :data:`DESIGN_LIFE_YEARS` [mm].
        within_limit: the design-life settlement is ≤ :data:`LIMIT_MM`.
    """

    combination: str
    strength_scale: float
    reference_stress_kPa: float
    settlement_at_target_mm: float
    settlement_30y_mm: float
    settlement_design_life_mm: float
    within_limit: bool


def flat_settlement_mm(sim: LongTermSimulation, cycles: float, scale: float = 1.0) -> float:
    """Uniform settlement [mm] of the undisturbed column of ``sim`` after ``cycles``.

    ``scale`` multiplies the static strengths ``sim`` was built with (rate ∝ scale^−m).
    """
    col = sim.column
    rate = sim.reference_rate[0] * scale ** (-col.m)
    return float(np.sum(rate * cycles**col.b * col.thickness) / 100.0 * 1e3)


def calibrate(flat: ScenarioConfig, combo: Combination) -> Calibration:
    """Fit the strength scale of ``combo`` on the flat scenario ``flat``.

    One pass on the flat track (the reference pressure); the rest is closed form plus a
    root search on log k (S decreases monotonically with k).
    """
    sim = LongTermSimulation(configure(flat, combo, 1.0))

    def excess(log_k: float) -> float:
        return math.log(flat_settlement_mm(sim, TARGET_CYCLES, math.exp(log_k)) / TARGET_MM)

    log_k = brentq(excess, math.log(1e-3), math.log(1e3), xtol=1e-12, rtol=1e-12)
    k = math.exp(log_k)
    cycles_per_pass = sim.cycles_per_pass
    traffic = sim.params.traffic
    s30 = flat_settlement_mm(sim, traffic.passes(30.0) * cycles_per_pass, k)
    s100 = flat_settlement_mm(sim, traffic.passes(DESIGN_LIFE_YEARS) * cycles_per_pass, k)
    return Calibration(
        combination=combo.name,
        strength_scale=k,
        reference_stress_kPa=sim.reference_stress / 1e3,
        settlement_at_target_mm=flat_settlement_mm(sim, TARGET_CYCLES, k),
        settlement_30y_mm=s30,
        settlement_design_life_mm=s100,
        within_limit=s100 <= LIMIT_MM,
    )
