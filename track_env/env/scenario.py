"""The physics scenario of an episode: the env's base model, reset draws and reset options.

``reset`` draws amplitude, wavelength and position of a cosine settlement, a soil-strength
scale, the strength ratio of a weak zone under the trough and (optionally) an irregularity
seed from :class:`~track_env.env.config.ScenarioDraws` with the env's ``np_random``;
``options`` pin any of them (:data:`OPTION_RANGES`), checked before anything is drawn.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from track_env.env.config import EnvConfig
from track_env.io.config_loader import config_path, load_config
from track_env.physics.params import IrregularitySpec, ScenarioConfig, SettlementSpec
from track_env.physics.validation import ConfigError

__all__ = [
    "OPTION_KEYS",
    "OPTION_RANGES",
    "base_config",
    "check_options",
    "draw_initial_condition",
    "scenario_config",
]

SEED_MAX = 2**31 - 1

OPTION_RANGES: dict[str, tuple[str, float, float]] = {
    "amplitude_mm": ("mm", 0.0, 100.0),  # SettlementSpec.amplitude_mm
    "wavelength": ("m", 1.0, 400.0),  # SettlementSpec.wavelength
    "centre": ("m", 0.0, math.inf),  # on the model beam (checked against its length)
    "centre_offset": ("m", -math.inf, math.inf),  # within the zone (checked against it)
    "strength_scale": ("", 0.01, 100.0),  # [A] a factor on every layer's static strength
    "weak_zone_ratio": ("", 0.01, 1.0),  # SettlementParams.weak_zone_strength_ratio (0, 1]
}
"""Numeric reset options: unit and allowed closed range."""

OPTION_KEYS = (*OPTION_RANGES, "irregularity_seed", "scenario")
"""Every key ``reset(options=...)`` accepts."""


def base_config(env: EnvConfig, numerics: str) -> ScenarioConfig:
    """The env's physics model: the base scenario sized so its window is the monitored zone.

    The model is sized so that its evaluation window is the monitored zone, whatever the
    preset's margins: the observation then has the same meaning in every fidelity preset.
    The long-term loop takes the env's threshold, horizon and largest decision interval, and
    its law from ``env.longterm`` where the env config names one (an env id's frozen law).
    """
    base = load_config(env.scenario, numerics=numerics, longterm=env.longterm)
    num = base.numerics
    length = env.zone_length + 2 * num.boundary_margin + 2 * base.vehicle.wheel_span + num.run_in
    d = base.track.fastener.spacing
    length = d * math.ceil(length / d - 1e-9)
    base = base.replace(numerics=dataclasses.replace(num, track_length=length))
    lt = base.longterm
    loop = dataclasses.replace(
        lt.loop,
        threshold_mm=env.settlement_threshold_mm,
        horizon_years=env.horizon_years,
        max_passes=max(lt.loop.min_passes, env.max_interval_years * lt.traffic.passes_per_year),
    )
    return base.replace(longterm=dataclasses.replace(lt, loop=loop))


def _number(key: str, value: Any, lo: float, hi: float, unit: str) -> float:
    """``value`` as a float in [lo, hi], or a ConfigError naming the option."""
    allowed = f"a number in [{lo:g}, {hi:g}] {unit}".rstrip()
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigError(f"options.{key}", value, allowed)
    x = float(value)
    if not (math.isfinite(x) and lo <= x <= hi):
        raise ConfigError(f"options.{key}", value, allowed)
    return x


def check_options(options: Mapping[str, Any], env: EnvConfig, beam_length: float) -> dict[str, Any]:
    """Validated reset options (numbers as floats, the seed as an int).

    Args:
        options: what ``reset(options=...)`` got.
        env: the env's configuration (the zone length bounds ``centre_offset``).
        beam_length: length of the model beam [m] (bounds ``centre``).

    Raises:
        ConfigError: (a ``ValueError``) for an unknown key or a bad value, naming the key, the
            value, its unit and the allowed range.
    """
    if not isinstance(options, Mapping):
        raise ConfigError("options", options, "a mapping of " + ", ".join(OPTION_KEYS))
    unknown = sorted(set(options) - set(OPTION_KEYS))
    if unknown:
        raise ConfigError("options", unknown, "keys among " + ", ".join(OPTION_KEYS))
    limits = {
        **OPTION_RANGES,
        "centre": ("m", 0.0, beam_length),
        "centre_offset": ("m", -0.5 * env.zone_length, 0.5 * env.zone_length),
    }
    out: dict[str, Any] = {}
    for key, value in options.items():
        if key in limits:
            unit, lo, hi = limits[key]
            out[key] = _number(key, value, lo, hi, unit)
        elif key == "irregularity_seed":
            ok = value is None or (
                isinstance(value, int | np.integer)
                and not isinstance(value, bool)
                and 0 <= value <= SEED_MAX
            )
            if not ok:
                raise ConfigError(f"options.{key}", value, f"None or an integer in [0, {SEED_MAX}]")
            out[key] = None if value is None else int(value)
        else:  # scenario
            if not isinstance(value, str):
                raise ConfigError(f"options.{key}", value, "a scenario config name or path")
            config_path("scenarios", value, key=f"options.{key}")
            out[key] = value
    return out


def draw_initial_condition(
    env: EnvConfig, rng: np.random.Generator, options: Mapping[str, Any], window_centre: float
) -> dict[str, Any]:
    """The episode's initial condition: every value drawn, then the pinned ones replaced.

    Every value is always drawn, so pinning one does not shift the others' random stream.

    Args:
        env: the env's configuration (its draw ranges).
        rng: the env's ``np_random``.
        options: validated options (:func:`check_options`).
        window_centre: centre of the monitored zone [m].

    Returns:
        The draws, as ``info["draws"]`` reports them.
    """
    d = env.draws
    drawn: dict[str, Any] = {
        "amplitude_mm": rng.uniform(d.amplitude_mm.low, d.amplitude_mm.high),
        "wavelength": rng.uniform(d.wavelength.low, d.wavelength.high),
        "centre_offset": rng.uniform(d.centre_offset.low, d.centre_offset.high),
        "strength_scale": rng.uniform(d.strength_scale.low, d.strength_scale.high),
        "weak_zone_ratio": rng.uniform(d.weak_zone_ratio.low, d.weak_zone_ratio.high),
        "irregularity_seed": int(rng.integers(0, SEED_MAX)) if d.irregularity else None,
    }
    drawn.update(options)
    if "centre" not in options:
        drawn["centre"] = window_centre + float(drawn["centre_offset"])
    if "scenario" in options:
        # a pinned paper scenario: its own settlement on uniform, unscaled soil
        if "centre" not in options:
            drawn["centre"] = None
        drawn["strength_scale"] = options.get("strength_scale", 1.0)
        drawn["weak_zone_ratio"] = options.get("weak_zone_ratio", 1.0)
    return drawn


def scenario_config(base: ScenarioConfig, draws: Mapping[str, Any]) -> ScenarioConfig:
    """The physics scenario of one episode from drawn/pinned values (see the module text)."""
    if "scenario" in draws:
        spec = load_config(draws["scenario"]).settlement
        settlement = dataclasses.replace(spec, centre=draws.get("centre"))
    else:
        settlement = SettlementSpec(
            "cosine",
            float(draws["amplitude_mm"]),
            float(draws["wavelength"]),
            float(draws["centre"]),
        )
    lt = base.longterm
    scale = float(draws.get("strength_scale", 1.0))
    layers = tuple(
        dataclasses.replace(ly, static_strength=ly.static_strength * scale)
        for ly in lt.settlement.layers
    )
    weak = float(draws.get("weak_zone_ratio", 1.0))
    longterm = dataclasses.replace(
        lt,
        settlement=dataclasses.replace(lt.settlement, layers=layers, weak_zone_strength_ratio=weak),
    )
    irregularity = base.irregularity
    if draws.get("irregularity_seed") is not None:
        irregularity = IrregularitySpec(enabled=True, seed=int(draws["irregularity_seed"]))
    return base.replace(settlement=settlement, longterm=longterm, irregularity=irregularity)
