"""Configuration of the line environment (``configs/env/line_v2.yaml``).

A line of ``n_sites`` monitored sites: the site catalogue (types and their mix), one hidden
traffic for the line, settlement events, the recording car, the shared resources (capacity per
possession, yearly budget), the graded management limits and the temporary speed restriction,
costs and the reward scale. Validated like every other config (:mod:`track_env.io.config_loader`,
:mod:`track_env.physics.validation`): a bad key or value raises ``ConfigError`` naming the key
path, the value, its unit and the allowed range. Figures are marked [S] (a cited public source)
or [A] (an assumption) in the YAML file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from track_env.env.config import (
    MeasurementParams,
    Range,
    ScenarioDraws,
    TrafficDraws,
    check_decision_interval,
    load_validated,
)
from track_env.env.costs import SafetyParams
from track_env.env.interventions import GroutLiftParams
from track_env.physics.validation import ConfigError, Validated, param

__all__ = [
    "SITE_TYPES",
    "EventShape",
    "LimitParams",
    "LineConfig",
    "LineCostParams",
    "ResourceParams",
    "RestrictionParams",
    "SiteMix",
    "SiteType",
    "SiteTypes",
    "load_line_config",
]

SITE_TYPES = ("embankment", "soft_spot", "stable", "transition")
"""The site catalogue, in the order of the observation's one-hot and of ``site_mix``."""


@dataclass(frozen=True)
class SiteMix(Validated):
    """Relative weights of the site types (drawn per site, per episode); not all zero."""

    embankment: float = param("", "[A] weight", default=0.4, lo=0)
    soft_spot: float = param("", "[A] weight", default=0.2, lo=0)
    stable: float = param("", "[A] weight", default=0.25, lo=0)
    transition: float = param("", "[A] weight", default=0.15, lo=0)

    def _check(self) -> None:
        if not sum(self.weights()) > 0.0:
            raise ConfigError("site_mix", self.weights(), "weights ≥ 0 with a positive sum")

    def weights(self) -> tuple[float, ...]:
        """The weights in :data:`SITE_TYPES` order."""
        return tuple(float(getattr(self, name)) for name in SITE_TYPES)

    def probabilities(self) -> list[float]:
        """The weights normalised to sum 1, in :data:`SITE_TYPES` order."""
        w = self.weights()
        total = math.fsum(w)
        return [x / total for x in w]


@dataclass(frozen=True)
class SiteType(Validated):
    """One row of the site catalogue: its initial-condition draws and event rate [A].

    A cosine trough (``draws``; amplitude 0 for none) over a soil whose strength is scaled by
    ``strength_scale`` and weakened to ``weak_zone_ratio`` under the trough; a type with a
    ``step_mm`` range above 0 (the transition) instead starts with a settlement step of that
    depth, ramped over ``ramp_m``, the weak soil on its settled (embankment) side; with a
    ``stiffness_ratio`` range above 1 its structure side (the side that does not settle) also
    stands on a support that much stiffer, over the same ramp.
    """

    draws: ScenarioDraws = param("", "initial condition drawn at reset")
    event_rate_per_year: float = param(
        "1/year", "[A] settlement events in the site's zone; 0–5", lo=0, hi=5
    )
    step_mm: Range = param(
        "mm", "[A] settlement step at opening (0: none); 0–50 mm", default=Range(0.0, 0.0)
    )
    ramp_m: Range = param("m", "[A] ramp length of the step; 0.5–20 m", default=Range(2.0, 6.0))
    stiffness_ratio: Range = param(
        "",
        "[A] support stiffness of the structure side / the embankment side (1: none); 1–10",
        default=Range(1.0, 1.0),
    )

    def _check(self) -> None:
        if not (0.0 <= self.step_mm.low and self.step_mm.high <= 50.0):
            raise ConfigError("step_mm", self.step_mm, "a range within [0, 50] mm")
        if not (0.5 <= self.ramp_m.low and self.ramp_m.high <= 20.0):
            raise ConfigError("ramp_m", self.ramp_m, "a range within [0.5, 20] m")
        if not (1.0 <= self.stiffness_ratio.low and self.stiffness_ratio.high <= 10.0):
            raise ConfigError("stiffness_ratio", self.stiffness_ratio, "a range within [1, 10]")
        if self.stiffness_ratio.high > 1.0 and not self.has_step:
            # the ratio is applied on the side the settlement step leaves unsettled
            raise ConfigError(
                "stiffness_ratio",
                self.stiffness_ratio,
                "1 (no stiffness step) unless step_mm has a range above 0 (a transition)",
            )

    @property
    def has_step(self) -> bool:
        """Whether sites of this type start with a settlement step."""
        return self.step_mm.high > 0.0

    @property
    def has_stiffness_step(self) -> bool:
        """Whether sites of this type stand on a stiffer support on the structure side."""
        return self.stiffness_ratio.high > 1.0


@dataclass(frozen=True)
class SiteTypes(Validated):
    """The site catalogue: one :class:`SiteType` per name of :data:`SITE_TYPES`."""

    embankment: SiteType = param("", "v1's embankment weak zone")
    soft_spot: SiteType = param("", "small trough on soft, event-prone soil")
    stable: SiteType = param("", "small trough on strong soil, rare events")
    transition: SiteType = param("", "settlement step at a subgrade–structure transition")

    def get(self, name: str) -> SiteType:
        """The type called ``name``."""
        return getattr(self, name)


@dataclass(frozen=True)
class EventShape(Validated):
    """Shape of the settlement events; their rate is the site type's (all [A])."""

    enabled: bool = param("", "draw settlement events per episode", default=True)
    wavelength_min_m: float = param("m", "[A] 1–100 m", default=4.0, lo=1, hi=100)
    wavelength_max_m: float = param("m", "[A] 1–100 m", default=20.0, lo=1, hi=100)
    depth_min_mm: float = param("mm", "[A] final depth 0–100 mm", default=2.0, lo=0, hi=100)
    depth_max_mm: float = param("mm", "[A] final depth 0–100 mm", default=15.0, lo=0, hi=100)
    tau_min_months: float = param(
        "month", "[A] (0, 120] months", default=1.0, lo=0, lo_open=True, hi=120
    )
    tau_max_months: float = param(
        "month", "[A] (0, 120] months", default=12.0, lo=0, lo_open=True, hi=120
    )


@dataclass(frozen=True)
class ResourceParams(Validated):
    """What the line's possessions share: crews per possession and the yearly budget."""

    capacity_sites: int = param(
        "sites",
        "[A] sites one possession's crews can treat; 1–32 (at or above n_sites: no limit)",
        default=2,
        lo=1,
        hi=32,
    )
    budget_per_year: float | None = param(
        "per year",
        "[A] works (mobilisation + work) per calendar year, renewed each year; null: no limit",
        default=60000.0,
        lo=0,
        lo_open=True,
    )


@dataclass(frozen=True)
class LimitParams(Validated):
    """Graded management limits (alert < intervention < immediate action).

    Longitudinal level is read as the recording car's largest 10 m mid-chord offset of the
    site [mm]; car-body acceleration is the last pass's peak [m/s²].
    """

    level_alert_mm: float = param("mm", "[A] 0–100 mm", default=4.0, lo=0, lo_open=True, hi=100)
    level_intervention_mm: float = param(
        "mm", "[A] 0–100 mm", default=6.0, lo=0, lo_open=True, hi=100
    )
    level_immediate_mm: float = param("mm", "[A] 0–100 mm", default=8.0, lo=0, lo_open=True, hi=100)
    carbody_alert_ms2: float = param("m/s²", "[A] 0–20", default=1.0, lo=0, lo_open=True, hi=20)
    carbody_intervention_ms2: float = param(
        "m/s²", "[A] 0–20", default=1.5, lo=0, lo_open=True, hi=20
    )
    carbody_immediate_ms2: float = param("m/s²", "[A] 0–20", default=2.0, lo=0, lo_open=True, hi=20)

    def _check(self) -> None:
        for names, unit in (
            (("level_alert_mm", "level_intervention_mm", "level_immediate_mm"), "mm"),
            (("carbody_alert_ms2", "carbody_intervention_ms2", "carbody_immediate_ms2"), "m/s²"),
        ):
            for lower, upper in zip(names[:-1], names[1:], strict=True):
                lo, hi = getattr(self, lower), getattr(self, upper)
                if not hi > lo:
                    raise ConfigError(upper, hi, f"> {lower} = {lo} {unit}")


@dataclass(frozen=True)
class RestrictionParams(Validated):
    """Temporary speed restriction of a site past an immediate-action limit."""

    enabled: bool = param(
        "", "restrict a site past its immediate-action limit; false: never", default=True
    )
    restricted_speed_kmh: float = param(
        "km/h", "[A] speed over a restricted site; (0, 350]", default=200.0, lo=0, lo_open=True
    )


@dataclass(frozen=True)
class LineCostParams(Validated):
    """Costs of the line environment, in one currency unit (marks in the YAML file)."""

    possession: float = param("per possession", "line closure of a night window", lo=0)
    mobilisation: float = param("per site treated", "a crew set up at a site", lo=0)
    inspection: float = param("per survey", "gap survey of the whole line", lo=0)
    fastener_adjustment: float = param("per fastener and rail", "both rails counted", lo=0)
    grout_per_m3: float = param("per m³", "gap grouting", lo=0)
    lift_per_m3: float = param("per m³", "grout lifting, material", lo=0)
    lift_per_m: float = param("per metre", "grout lifting, per metre of track", lo=0)
    ride_quality_per_pass: float = param("per vehicle pass and site", "× (ride index)²", lo=0)
    delay_per_train: float = param("per train and restricted site", "lost running time", lo=0)
    safety_penalty: float = param("once", "unloading rate over its limit when restricted", lo=0)


@dataclass(frozen=True)
class LineConfig(Validated):
    """Everything the line environment needs besides the physics scenario."""

    name: str = param("", "")
    scenario: str = param("", "base scenario (vehicle, track)")
    longterm: str | None = param("", "long-term law (configs/longterm); null: the scenario's")
    n_sites: int = param("", "monitored sites on the line", lo=1, hi=32)
    zone_length: float = param("m", "one site's monitored zone", lo=10, hi=400)
    n_segments: int = param("", "maintenance segments per site", lo=1, hi=64)
    horizon_years: float = param("year", "episode length", lo=0, lo_open=True, hi=100)
    decision_interval_years: float = param(
        "year", "calendar time between decisions", lo=0, lo_open=True, hi=10
    )
    max_interval_years: float = param(
        "year", "largest iteration (ΔN cap, in years of initial traffic)", lo=0, lo_open=True, hi=10
    )
    settlement_threshold_mm: float = param(
        "mm", "largest settlement increment per iteration", lo=0, lo_open=True, hi=5
    )
    site_mix: SiteMix = param("", "weights of the site types")
    site_types: SiteTypes = param("", "the site catalogue")
    traffic: TrafficDraws = param("", "hidden traffic of the line")
    events: EventShape = param("", "settlement events' shape")
    measurement: MeasurementParams = param("", "recording-car noise")
    grout_lift: GroutLiftParams = param("", "grout lifting")
    reshim_threshold_mm: float = param(
        "mm", "a re-shim recipe treats segments measured beyond this; 0–20 mm", lo=0, hi=20
    )
    resources: ResourceParams = param("", "capacity per possession and yearly budget")
    limits: LimitParams = param("", "graded management limits")
    restriction: RestrictionParams = param("", "temporary speed restriction")
    costs: LineCostParams = param("", "costs")
    safety: SafetyParams = param("", "")
    reward_scale: float = param("1/currency", "reward = −cost × scale", lo=0, lo_open=True)

    def _check(self) -> None:
        check_decision_interval(self.decision_interval_years, self.horizon_years)


def load_line_config(
    name_or_path: str | Path = "line_v2", overrides: Mapping[str, Any] | None = None
) -> LineConfig:
    """Load ``configs/env/NAME.yaml`` (or a path) into a validated :class:`LineConfig`.

    Args:
        name_or_path: an env config name (``configs/env``) or a YAML file.
        overrides: keys deep-merged into the file's mapping before validation, e.g.
            ``{"n_sites": 2, "resources": {"capacity_sites": 1}}``; checked like the file.

    Raises:
        ConfigError: no such file, overrides that are no mapping, or a bad key or value.
    """
    return load_validated(LineConfig, name_or_path, overrides, "line config")
