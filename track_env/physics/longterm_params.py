"""Parameters of the long-term loop: settlement law per soil layer, traffic, iteration control.

Same conventions as :mod:`track_env.physics.track_params`: SI unless the name carries a unit,
hard ranges checked on every construction, plausible ranges (with their source in ``source``)
checked when a config is read. The model: ``track_env/physics/README.md`` §1 and §4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from track_env.physics.validation import ConfigError, Validated, param


@dataclass(frozen=True)
class SoilLayer(Validated):
    """One subgrade layer of the Li & Selig (1996) cumulative plastic strain model.

    ε_p [%] = a·(σ_d/σ_s)^m·N^b, integrated over ``sublayers`` slices of the layer with the
    stress σ_d attenuated to each slice's mid-depth.
    Plausible bounds enclose Li & Selig's soil classes (a 0.64–1.2 %, b 0.10–0.18,
    m 1.7–2.4) with margin.
    """

    name: str = param("", "")
    thickness: float = param(
        "m", "[A] layers 0.05–50 m", lo=0, lo_open=True, hi=50, plausible=(0.05, 50.0)
    )
    a: float = param("%", "Li & Selig 1996 [S]; [A] 0.01–10 %", lo=0, plausible=(0.01, 10.0))
    b: float = param(
        "", "Li & Selig 1996 [S]; [A] 0.01–0.5", lo=0, lo_open=True, hi=1, plausible=(0.01, 0.5)
    )
    m: float = param(
        "", "Li & Selig 1996 [S]; [A] 0.5–5", lo=0, lo_open=True, hi=5, plausible=(0.5, 5.0)
    )
    static_strength: float = param(
        "Pa",
        "σ_s [A]; Li & Selig's soils ≈ 0.1–0.5 MPa, [A] 10 kPa–10 MPa",
        lo=0,
        lo_open=True,
        plausible=(1e4, 1e7),
    )
    sublayers: int = param("", "depth slices [A]", default=4, lo=1, hi=100, plausible=(1, 100))
    source: str = param("", "", default="")
    # strength parameters, used only by ``static_strength_model: mohr_coulomb``
    cohesion: float = param(
        "Pa",
        "c [A] 1 kPa–500 kPa (compacted subgrade fills ≈ 10–50 kPa)",
        default=2.0e4,
        lo=0,
        lo_open=True,
        plausible=(1e3, 5e5),
        doc="c > 0: a cohesionless slice would have zero strength at the surface",
    )
    friction_angle: float = param(
        "deg",
        "φ [A] 5–60° (compacted fills ≈ 25–40°)",
        default=30.0,
        lo=0,
        hi=89,
        plausible=(5.0, 60.0),
    )
    unit_weight: float = param(
        "N/m³",
        "γ [A] 12–26 kN/m³ (compacted fills ≈ 18–22 kN/m³)",
        default=2.0e4,
        lo=0,
        lo_open=True,
        plausible=(1.2e4, 2.6e4),
    )


@dataclass(frozen=True)
class SettlementModelParams(Validated):
    """Empirical power-law settlement of the subgrade under repeated vehicle passes."""

    layers: tuple[SoilLayer, ...] = param("", "top down")
    stress_measure: str = param(
        "",
        "which pass stress drives settlement",
        default="amplitude",
        choices=("amplitude", "peak", "above_self_weight", "deviator"),
        doc="amplitude: max − min contact pressure of the pass (the cyclic part); "
        "peak: max contact pressure (self-weight included); above_self_weight: max contact "
        "pressure minus the static (self-weight) contact pressure before the pass, ≥ 0; "
        "deviator: the amplitude pressure spread with depth as the deviator stress σ₁ − σ₃ "
        "of a strip load (Li & Selig's σ_d is a triaxial deviator stress)",
    )
    static_strength_model: str = param(
        "",
        "how σ_s varies with depth [A]",
        default="constant",
        choices=("constant", "mohr_coulomb"),
        doc="constant: each layer's static_strength; mohr_coulomb: the triaxial compressive "
        "strength at the slice's overburden, σ_s = 2c·cos φ/(1 − sin φ) + 2·σ_v0·sin φ with "
        "σ_v0 = Σγh above the slice and K0 = 1 − sin φ (Jaky)",
    )
    strength_scale: float = param(
        "",
        "[A] factor on every static strength σ_s (a calibration constant); 0.1–10",
        default=1.0,
        lo=0,
        lo_open=True,
        hi=100,
        plausible=(0.1, 10.0),
    )
    attenuation: str = param(
        "",
        "",
        default="boussinesq_rectangles",
        choices=("boussinesq_rectangles", "boussinesq_strip", "two_to_one", "none"),
    )
    load_width: float | None = param(
        "m",
        "null = the concrete layer's support width; [A] 0.1–20 m",
        default=None,
        lo=0,
        lo_open=True,
        hi=20,
        plausible=(0.1, 20.0),
    )
    weak_zone_strength_ratio: float = param(
        "",
        "[A] static strength at the trough of the initial settlement / elsewhere; 0.05–1",
        default=1.0,
        lo=0,
        lo_open=True,
        hi=1,
        plausible=(0.05, 1.0),
        doc="the soil under the initial settlement wave is weaker, following the wave's shape "
        "(1 − (1 − ratio)·s₀(x)/max s₀): the non-uniform subgrade that caused the settlement "
        "keeps settling faster; 1 = uniform soil",
    )

    def _check(self) -> None:
        if not self.layers:
            raise ConfigError("layers", self.layers, "at least one soil layer")


@dataclass(frozen=True)
class TrafficParams(Validated):
    """Traffic that turns vehicle passes into years [A]."""

    trains_per_day: float = param(
        "1/day",
        "[A] 1–2000 (busy lines ≈ 100–300)",
        lo=0,
        lo_open=True,
        hi=2000,
        plausible=(1.0, 2000.0),
    )
    vehicles_per_train: int = param("", "[A] 1–40", lo=1, hi=40, plausible=(1, 40))
    load_cycles_per_vehicle: float = param(
        "",
        "[A] subgrade stress pulses per vehicle, 0.5–8",
        lo=0,
        lo_open=True,
        hi=8,
        plausible=(0.5, 8.0),
    )
    days_per_year: float = param("day", "", default=365.0, lo=1, hi=366, plausible=(1.0, 366.0))
    volume_scale: float = param(
        "",
        "[A] factor s on the traffic volume; 1 = as configured; 0.1–10",
        default=1.0,
        lo=0,
        lo_open=True,
        hi=10,
        plausible=(0.1, 10.0),
        doc="the maintenance env v1 draws it per episode (hidden) from [0.7, 1.3] [A]",
    )
    growth_per_year: float = param(
        "1/year",
        "[A] yearly traffic growth g (0.03 = 3 %/yr); 0–0.2",
        default=0.0,
        lo=0,
        hi=0.2,
        plausible=(0.0, 0.2),
        doc="passes per year n(t) = n₀·s·(1 + g)^t; the maintenance env v1 draws g per "
        "episode (hidden) from [0, 0.03] [A]",
    )

    @property
    def passes_per_year(self) -> float:
        """Vehicle passes per year at the start, n₀ (without scale and growth)."""
        return self.trains_per_day * self.vehicles_per_train * self.days_per_year

    @property
    def initial_rate(self) -> float:
        """Vehicle passes per year at t = 0, n₀·s."""
        return self.passes_per_year * self.volume_scale

    def rate(self, years: float) -> float:
        """Vehicle passes per year after ``years`` of service, n(t) = n₀·s·(1 + g)^t."""
        if self.growth_per_year == 0.0:
            return self.initial_rate
        return self.initial_rate * (1.0 + self.growth_per_year) ** years

    def passes(self, years: float) -> float:
        """Cumulative vehicle passes after ``years``: P(t) = n₀·s·((1 + g)^t − 1)/ln(1 + g).

        The limit g → 0 is n₀·s·t (used exactly when g = 0, so constant traffic gives the
        same numbers bit for bit as before growth existed).
        """
        n = self.initial_rate
        if self.growth_per_year == 0.0:
            return years * n
        c = math.log1p(self.growth_per_year)
        return n * math.expm1(c * years) / c

    def years(self, passes: float) -> float:
        """Service years for ``passes`` cumulative passes, the inverse of :meth:`passes`.

        t(P) = ln(1 + P·ln(1 + g)/(n₀·s))/ln(1 + g); g = 0: P/(n₀·s).
        """
        n = self.initial_rate
        if self.growth_per_year == 0.0:
            return passes / n
        c = math.log1p(self.growth_per_year)
        return math.log1p(passes * c / n) / c


@dataclass(frozen=True)
class LoopParams(Validated):
    """Iteration control of the long-term loop (physics/README.md §1)."""

    threshold_mm: float = param(
        "mm",
        "largest settlement increment per iteration [A] 0.001–10",
        lo=0,
        lo_open=True,
        hi=10,
        plausible=(1e-3, 10.0),
    )
    min_passes: float = param(
        "vehicle passes",
        "smallest ΔN per iteration (may be ≪ 1: a numerical device)",
        lo=0,
        lo_open=True,
        plausible=(None, 1e7),
    )
    max_passes: float = param(
        "vehicle passes",
        "largest ΔN per iteration [A] ≤ 1e8 (≈ 100 years of traffic)",
        lo=1,
        plausible=(1.0, 1e8),
    )
    horizon_years: float = param(
        "year", "[A] ≤ 200", lo=0, lo_open=True, hi=200, plausible=(None, 200.0)
    )
    max_iterations: int = param(
        "", "safety stop", default=2000, lo=1, hi=1000000, plausible=(1, 1000000)
    )
    initial_cycles: float = param(
        "load cycles",
        "N₀, equivalent load cycles of the undisturbed track before opening (settlement "
        "observation, commissioning) [A] 0 = counted from zero; ≤ 1e7 (≈ 7 years of the "
        "default traffic)",
        default=0.0,
        lo=0,
        hi=1e9,
        plausible=(0.0, 1e7),
        doc="every column starts with the strain of N₀ cycles under the reference (flat-track) "
        "stress, so the configured profile is the one at opening and the first cycles after "
        "it follow the hardened branch of the power law",
    )

    def _check(self) -> None:
        if self.max_passes < self.min_passes:
            raise ConfigError("max_passes", self.max_passes, f"≥ min_passes = {self.min_passes}")


@dataclass(frozen=True)
class LongTermParams(Validated):
    """Settlement law, traffic and loop control of a long-term prediction."""

    name: str = param("", "")
    settlement: SettlementModelParams = param("", "")
    traffic: TrafficParams = param("", "")
    loop: LoopParams = param("", "")
