"""Bad input to the environment: reset options, actions, the state after a failure."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from test_env import NOTHING, make_env, short_config

import track_env  # noqa: F401  (registers the ids)
from track_env.physics.validation import ConfigError

COARSE = {"settlement_threshold_mm": 5.0}
"""A coarse settlement threshold, few iterations per step: these tests check the inputs and
the state after a failure, not the settlement."""

BAD_OPTIONS = [
    ({"amplitud_mm": 3.0}, "amplitud_mm", "amplitude_mm"),
    ({"amplitude_mm": "x"}, "options.amplitude_mm", "[0, 100] mm"),
    ({"amplitude_mm": -5.0}, "options.amplitude_mm", "[0, 100] mm"),
    ({"amplitude_mm": 12.0e3}, "options.amplitude_mm", "[0, 100] mm"),
    ({"wavelength": float("nan")}, "options.wavelength", "[1, 400] m"),
    ({"centre_offset": 100.0}, "options.centre_offset", "[-25, 25] m"),
    ({"strength_scale": 0.0}, "options.strength_scale", "[0.01, 100]"),
    ({"weak_zone_ratio": 1.5}, "options.weak_zone_ratio", "[0.01, 1]"),
    ({"irregularity_seed": 1.5}, "options.irregularity_seed", "integer"),
    ({"irregularity_seed": -1}, "options.irregularity_seed", "integer"),
    ({"scenario": "no_such_scenario"}, "options.scenario", "cosine_l20m_a10mm"),
    ({"traffic_volume_scale": 20.0}, "options.traffic_volume_scale", "[0.1, 10]"),
    ({"traffic_growth_per_year": -0.1}, "options.traffic_growth_per_year", "[0, 0.2] 1/year"),
]


@pytest.mark.parametrize(("options", "key", "allowed"), BAD_OPTIONS)
def test_bad_reset_option_names_key_value_and_range(options, key, allowed):
    env = make_env(**COARSE)
    with pytest.raises(ConfigError) as err:
        env.reset(seed=0, options=options)
    message = str(err.value)
    assert isinstance(err.value, ValueError)
    assert key in message and allowed in message
    assert repr(next(iter(options.values()))) in message or "amplitud_mm" in message


def test_good_reset_options_pin_the_draws():
    env = make_env(**COARSE)
    _, info = env.reset(
        seed=0, options={"amplitude_mm": 12, "weak_zone_ratio": 0.7, "irregularity_seed": 3}
    )
    assert info["draws"]["amplitude_mm"] == 12.0
    assert info["draws"]["weak_zone_ratio"] == 0.7
    assert env.current_config.irregularity.seed == 3


def test_failed_reset_leaves_a_clear_state_and_a_good_reset_works():
    env = make_env(**COARSE)
    env.reset(seed=0)
    env.step(NOTHING)
    with pytest.raises(ConfigError):
        env.reset(seed=1, options={"amplitude_mm": "x"})
    # no half-old, half-new episode: every call that needs one says so
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        env.step(NOTHING)
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        env.action_masks()
    obs, _ = env.reset(seed=1)
    fresh = make_env(**COARSE)
    ref, _ = fresh.reset(seed=1)
    np.testing.assert_array_equal(obs["measured"], ref["measured"])
    assert env.step(NOTHING)[1] == fresh.step(NOTHING)[1]


def test_failed_reset_through_gym_make_after_a_good_first_reset():
    env = gym.make("TrackMaintenanceFast-v1", config=short_config(**COARSE))
    env.reset(seed=0)
    env.step(NOTHING)
    env.step(NOTHING)
    with pytest.raises(ConfigError, match="options.amplitude_mm"):
        env.reset(seed=0, options={"amplitude_mm": "x"})
    with pytest.raises(RuntimeError, match=r"call reset\(\)"):
        env.step(NOTHING)
    env.reset(seed=0)
    env.step(NOTHING)
    env.close()


def test_failed_first_reset_through_gym_make():
    # Gymnasium 1.4's passive checker would break the env here; the ids are registered without it
    env = gym.make("TrackMaintenanceFast-v1", config=short_config(**COARSE))
    with pytest.raises(ConfigError):
        env.reset(seed=0, options={"amplitude_mm": "x"})
    env.reset(seed=0)
    env.step(NOTHING)


@pytest.mark.parametrize("bad", [0.5, 2.7, float("nan")])
def test_non_integer_actions_are_rejected(bad):
    env = make_env(**COARSE)
    env.reset(seed=0)
    action = np.zeros(9)
    action[2] = bad
    with pytest.raises(ValueError, match="non-integer") as err:
        env.step(action)
    assert str(bad) in str(err.value)
    with pytest.raises(ValueError, match="MultiDiscrete"):
        env.step(np.full(9, 5))
    with pytest.raises(ValueError, match="MultiDiscrete"):
        env.step(np.zeros(8, dtype=int))


def test_integral_float_actions_act_like_integers():
    a, b = make_env(**COARSE), make_env(**COARSE)
    a.reset(seed=5)
    b.reset(seed=5)
    ints = np.array([2, 0, 1, 2, 3, 4, 0, 1, 2])
    ra = a.step(ints)[1]
    rb = b.step(ints.astype(np.float64))[1]
    assert ra == rb
