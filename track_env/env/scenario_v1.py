"""Reset draws of the maintenance environment v1: v0's initial condition plus hidden traffic.

``reset`` draws, with the env's ``np_random`` and in this order, v0's initial condition
(:func:`~track_env.env.scenario.draw_initial_condition`) and, when ``traffic.enabled``, the
traffic volume scale s and yearly growth g (passes per year n₀·s·(1 + g)^t, not observed).
``options`` pin v0's keys (:data:`~track_env.env.scenario.OPTION_KEYS`) and
:data:`TRAFFIC_OPTIONS`; every value is drawn anyway, so a pin shifts no other draw.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from track_env.env.config_v1 import EnvConfigV1
from track_env.env.scenario import OPTION_KEYS, check_options, draw_initial_condition
from track_env.env.scenario import scenario_config as v0_scenario_config
from track_env.physics.longterm import with_traffic
from track_env.physics.params import ScenarioConfig
from track_env.physics.validation import ConfigError

__all__ = ["TRAFFIC_OPTIONS", "draw_episode", "scenario_config_v1"]

TRAFFIC_OPTIONS: dict[str, tuple[str, float, float]] = {
    "traffic_volume_scale": ("", 0.1, 10.0),  # TrafficParams.volume_scale (plausible range)
    "traffic_growth_per_year": ("1/year", 0.0, 0.2),  # TrafficParams.growth_per_year
}
"""Reset options of v1 besides v0's (:data:`~track_env.env.scenario.OPTION_KEYS`): unit, range."""


def _traffic_options(options: Mapping[str, Any]) -> dict[str, float]:
    """The pinned traffic values of ``options``, checked (ConfigError naming the option)."""
    unknown = sorted(set(options) - set(OPTION_KEYS) - set(TRAFFIC_OPTIONS))
    if unknown:
        keys = ", ".join((*OPTION_KEYS, *TRAFFIC_OPTIONS))
        raise ConfigError("options", unknown, "keys among " + keys)
    out = {}
    for key, (unit, lo, hi) in TRAFFIC_OPTIONS.items():
        if key in options:
            value = options[key]
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if not (ok and lo <= value <= hi):  # NaN fails the comparison too
                raise ConfigError(f"options.{key}", value, f"a number in [{lo:g}, {hi:g}] {unit}")
            out[key] = float(value)
    return out


def draw_episode(
    cfg: EnvConfigV1,
    rng: np.random.Generator,
    options: Any,
    beam_length: float,
    window_centre: float,
) -> dict[str, Any]:
    """Every reset draw of one episode, then the pinned values (``info["draws"]``).

    Args:
        cfg: the env's configuration (draw ranges, traffic switch).
        rng: the env's ``np_random``.
        options: what ``reset(options=...)`` got (``None``: nothing pinned).
        beam_length: length of the model beam [m] (bounds ``centre``).
        window_centre: centre of the monitored zone [m].

    Raises:
        ConfigError: an unknown option key or a bad value, naming it, its unit and range.
    """
    options = {} if options is None else options
    traffic_pins, rest = {}, options  # v0's check names an options value that is no mapping
    if isinstance(options, Mapping):
        traffic_pins = _traffic_options(options)
        rest = {k: v for k, v in options.items() if k not in TRAFFIC_OPTIONS}
    pinned = check_options(rest, cfg, beam_length)
    draws = draw_initial_condition(cfg, rng, pinned, window_centre)
    scale, growth = 1.0, 0.0
    if cfg.traffic.enabled:  # always drawn when enabled: a pin does not shift the stream
        t = cfg.traffic
        scale = float(rng.uniform(t.volume_scale.low, t.volume_scale.high))
        growth = float(rng.uniform(t.growth_per_year.low, t.growth_per_year.high))
    draws["traffic_volume_scale"], draws["traffic_growth_per_year"] = scale, growth
    draws.update(traffic_pins)
    return draws


def scenario_config_v1(base: ScenarioConfig, draws: Mapping[str, Any]) -> ScenarioConfig:
    """The physics scenario of one episode: v0's, with the drawn traffic scale and growth."""
    return with_traffic(
        v0_scenario_config(base, draws),
        volume_scale=float(draws["traffic_volume_scale"]),
        growth_per_year=float(draws["traffic_growth_per_year"]),
    )
