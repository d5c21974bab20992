"""Configuration of the maintenance environment: scenario draws, costs, safety, reward.

Every cost figure is an assumption [A] (no public source was found; see
``track_env/physics/README.md``): change them in ``configs/env/*.yaml``; the defaults only set
plausible orders of magnitude.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from track_env.io.config_loader import config_path, from_mapping, load_yaml
from track_env.physics.validation import ConfigError, Validated, param

__all__ = [
    "CostParams",
    "EnvConfig",
    "Range",
    "SafetyParams",
    "ScenarioDraws",
    "load_env_config",
]


@dataclass(frozen=True)
class Range(Validated):
    """A closed interval [low, high] to draw a value from (uniformly); low = high pins it."""

    low: float = param("", "")
    high: float = param("", "")

    def _check(self) -> None:
        if self.high < self.low:
            raise ConfigError("high", self.high, f"≥ low = {self.low}")


@dataclass(frozen=True)
class ScenarioDraws(Validated):
    """Ranges of the initial condition drawn at every ``reset`` with ``self.np_random``."""

    amplitude_mm: Range = param("mm", "cosine trough depth")
    wavelength: Range = param("m", "cosine wavelength")
    centre_offset: Range = param("m", "trough position from the monitored zone's centre")
    strength_scale: Range = param("", "multiplies every soil layer's static strength")
    weak_zone_ratio: Range = param(
        "", "soil strength at the trough / elsewhere (weak zone that keeps settling)"
    )
    irregularity: bool = param(
        "", "draw a random rail irregularity (seeded) per episode", default=False
    )


@dataclass(frozen=True)
class CostParams(Validated):
    """Maintenance and ride-quality costs, in one currency unit [A]."""

    fastener_adjustment: float = param("per fastener", "[A] both rails counted", lo=0)
    grout_per_m3: float = param("per m³", "[A]", lo=0)
    possession: float = param("per step with any work", "[A] mobilisation, possession", lo=0)
    ride_quality_per_pass: float = param("per vehicle pass", "[A] × (ride index)²", lo=0)
    safety_penalty: float = param("once", "[A] on termination", lo=0)


@dataclass(frozen=True)
class SafetyParams(Validated):
    """Limits of Chinese high-speed practice [A]."""

    unloading_rate_limit: float = param("", "wheel-unloading rate ≤ 0.8 [A]", lo=0, hi=1)
    comfort_acceleration: float = param(
        "m/s²", "car-body acceleration ≤ 1.3 [A]", lo=0, lo_open=True
    )


@dataclass(frozen=True)
class EnvConfig(Validated):
    """Everything the maintenance environment needs besides the physics scenario."""

    name: str = param("", "")
    scenario: str = param("", "base scenario (vehicle, track, long-term law)")
    zone_length: float = param("m", "monitored zone = the model's evaluation window", lo=10, hi=400)
    n_segments: int = param("", "maintenance segments over the monitored zone", lo=1, hi=64)
    horizon_years: float = param("year", "episode length", lo=0, lo_open=True, hi=100)
    settlement_threshold_mm: float = param(
        "mm",
        "largest settlement increment per step (the loop's threshold)",
        lo=0,
        lo_open=True,
        hi=5,
    )
    max_interval_years: float = param(
        "year", "largest decision interval", lo=0, lo_open=True, hi=10
    )
    draws: ScenarioDraws = param("", "")
    costs: CostParams = param("", "")
    safety: SafetyParams = param("", "")
    reward_scale: float = param("1/currency", "reward = −cost × scale", lo=0, lo_open=True)
    longterm: str | None = param(
        "",
        "long-term law (configs/longterm) in place of the scenario's: the env version's own, "
        "frozen with its id; null: the scenario's (the physics default)",
        default=None,
    )


def load_env_config(name_or_path: str | Path) -> EnvConfig:
    """Load ``configs/env/NAME.yaml`` (or a path) into a validated :class:`EnvConfig`.

    Raises:
        ConfigError: no such name or file (the message lists the env configs), or a bad value.
    """
    path = config_path("env", name_or_path)
    data = load_yaml(path)
    data.setdefault("name", path.stem)
    return from_mapping(EnvConfig, data, file=str(path))
