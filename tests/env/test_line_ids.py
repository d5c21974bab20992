"""The line environment's Gymnasium ids carry every gate the zone ids have.

``TrackMaintenanceLine-v2`` (full numerics) and ``TrackMaintenanceLineFast-v2`` (fast), both on
``configs/env/line_v2.yaml``, built through ``gym.make``: both env checkers without a warning,
determinism, copies stepping bit for bit, a ``SubprocVecEnv`` of ids matching single envs, bad
config and options refused with a ``ConfigError`` naming key, value and range, and a class
docstring whose Arguments and Version History say what the registration does. Each test runs a
short line (K = 2, one year, a coarse settlement threshold); the full-numerics variants of the
costlier gates are slow.
"""

from __future__ import annotations

import ast
import copy
import inspect
import pickle
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest

import track_env  # noqa: F401  (importing registers the ids)
from tests.env.test_line_env import assert_same, rollout
from track_env.env.line import TrackMaintenanceLineEnv
from track_env.env.line_config import load_line_config
from track_env.env.site import Recipe
from track_env.physics.validation import ConfigError
from track_env.registration import (
    ALL_ENV_VERSIONS,
    ENV_IDS,
    ENV_VERSIONS,
    LINE_ENTRY_POINT,
    LINE_ENV_IDS,
    LINE_ENV_VERSIONS,
)

K = 2
NOTHING = [0] * (K + 1)
FAST, FULL = "TrackMaintenanceLineFast-v2", "TrackMaintenanceLine-v2"
# the full-numerics id runs each gate about 5× slower: its costlier gates are slow
IDS = [FAST, pytest.param(FULL, marks=pytest.mark.slow)]
SHORT = {
    "n_sites": K,
    "horizon_years": 1.0,
    "settlement_threshold_mm": 2.0,
    "resources": {"capacity_sites": 1},
}
# two very short epochs: the checkers reset and step many times
TINY = {**SHORT, "horizon_years": 0.01, "decision_interval_years": 0.005}


def make(env_id: str = FAST, config: dict | None = None, **kwargs) -> TrackMaintenanceLineEnv:
    """The id's env on a short line, unwrapped (the id sets no wrapper that steps differently)."""
    env = gym.make(env_id, config=SHORT if config is None else config, **kwargs)
    return env.unwrapped


# --- registration ------------------------------------------------------------------------


def test_the_two_line_ids_are_frozen_configurations_of_the_line_class():
    assert set(LINE_ENV_VERSIONS) == {FULL, FAST}
    assert {env_id: v.numerics for env_id, v in LINE_ENV_VERSIONS.items()} == LINE_ENV_IDS
    assert LINE_ENV_IDS == {FULL: "full", FAST: "fast"}
    for env_id, version in LINE_ENV_VERSIONS.items():
        spec = gym.spec(env_id)
        assert spec.entry_point == LINE_ENTRY_POINT == "track_env.env:TrackMaintenanceLineEnv"
        assert spec.kwargs == {"version": "line_v2", "numerics": version.numerics}
        # the same reason as the zone ids: a failed first reset must not break the env
        assert spec.disable_env_checker
    assert "TrackMaintenanceLineSurrogate-v2" not in gym.registry
    # the zone mappings (iterated by the agents' command line) hold zone ids only
    assert not set(LINE_ENV_VERSIONS) & set(ENV_VERSIONS)
    assert not [env_id for env_id in ENV_IDS if "Line" in env_id]
    assert ALL_ENV_VERSIONS == {**ENV_VERSIONS, **LINE_ENV_VERSIONS}
    from track_env.env import TrackMaintenanceLineEnv as exported

    assert exported is TrackMaintenanceLineEnv


@pytest.mark.parametrize("env_id", [FAST, FULL])
def test_gym_make_builds_the_ids_config_and_numerics(env_id):
    env = gym.make(env_id)  # no override: the frozen config
    assert isinstance(env.unwrapped, TrackMaintenanceLineEnv)
    assert env.unwrapped.numerics == LINE_ENV_IDS[env_id]
    assert env.unwrapped.line_config == load_line_config("line_v2")
    assert env.action_space.nvec.tolist() == [3] + [4] * load_line_config("line_v2").n_sites
    env.close()


def test_overrides_are_deep_merged_and_numerics_is_replaced():
    frozen = load_line_config("line_v2")
    env = gym.make(FULL, config={"n_sites": 3, "resources": {"capacity_sites": 2}}, numerics="fast")
    line = env.unwrapped
    assert line.numerics == "fast" and line.n_sites == 3
    assert line.line_config.resources.capacity_sites == 2
    # the rest of the section stays the frozen file's
    assert line.line_config.resources.budget_per_year == frozen.resources.budget_per_year
    assert line.line_config.costs == frozen.costs
    assert env.action_space.nvec.tolist() == [3] + [4] * 3


def test_the_class_defaults_build_the_fast_id():
    by_id = gym.make(FAST).unwrapped
    default = TrackMaintenanceLineEnv()
    assert default.numerics == by_id.numerics == "fast"
    assert default.line_config == by_id.line_config
    assert default.base_config == by_id.base_config
    assert default.observation_space == by_id.observation_space
    assert default.action_space == by_id.action_space


# --- checkers, determinism, copies, vector envs ------------------------------------------


@pytest.mark.parametrize(
    ("env_id", "mode"),
    [
        (FAST, "dict"),
        pytest.param(FAST, "flat", marks=pytest.mark.slow),
        pytest.param(FULL, "dict", marks=pytest.mark.slow),
    ],
)
def test_both_env_checkers_pass_on_the_ids_without_warnings(env_id, mode):
    from gymnasium.utils.env_checker import check_env

    sb3_check_env = pytest.importorskip("stable_baselines3.common.env_checker").check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = make(env_id, TINY, observation_mode=mode)
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_and_actions_give_identical_episodes(env_id):
    actions = [NOTHING, [2, Recipe.LIFT_RESHIM, Recipe.RESHIM]]
    a = rollout(make(env_id), 7, actions)
    np.random.seed(123)  # the global RNG must not matter
    _ = np.random.random(10)
    b = rollout(make(env_id), 7, actions)
    assert_same(a, b)
    c = rollout(make(env_id), 8, [])
    assert not np.array_equal(c[0][0]["measured"], a[0][0]["measured"])


@pytest.mark.parametrize("env_id", IDS)
def test_deepcopy_and_pickle_of_an_id_step_bit_for_bit(env_id):
    env = make(env_id)
    env.reset(seed=3)
    env.step(NOTHING)
    clones = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    # the wrapper gym.make returns pickles too (what a spawned vector worker receives)
    wrapped = pickle.loads(pickle.dumps(gym.make(env_id, config=SHORT)))
    assert wrapped.unwrapped.numerics == LINE_ENV_IDS[env_id]
    act = [2, Recipe.GROUT, Recipe.LIFT_RESHIM]
    ref = env.step(act)
    for clone in clones:
        assert_same(clone.step(act), ref)


def _make_fast_flat() -> gym.Env:
    return gym.make(FAST, config=SHORT, observation_mode="flat")


@pytest.mark.slow  # two spawned workers import the package and build their models
def test_subproc_vec_env_of_the_id_matches_single_envs():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([_make_fast_flat, _make_fast_flat], start_method="spawn")
    acts = np.array([NOTHING, [2, Recipe.RESHIM, Recipe.LIFT_RESHIM]])
    try:
        vec.seed(11)
        obs = vec.reset()
        vobs, rew, dones, _ = vec.step(acts)
    finally:
        vec.close()
    for i in range(2):
        env = _make_fast_flat()
        o, _ = env.reset(seed=11 + i)
        np.testing.assert_array_equal(obs[i], o)
        o, r, term, trunc, _ = env.step(acts[i])
        np.testing.assert_array_equal(vobs[i], o)
        assert rew[i] == r and dones[i] == (term or trunc)


# --- errors ------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", [FAST, FULL])
@pytest.mark.parametrize(
    ("override", "key", "value", "allowed"),
    [
        ({"n_sites": 40}, "n_sites", 40, "32"),
        ({"resources": {"capacity_sites": 0}}, "resources.capacity_sites", 0, "1"),
        ({"resources": {"budget_per_year": -5.0}}, "resources.budget_per_year", -5.0, "0"),
        ({"costs": {"posession": 1.0}}, "costs.posession", 1.0, "possession"),
        ({"horizon_years": 0.2}, "decision_interval_years", 0.5, "horizon_years"),
    ],
)
def test_a_bad_override_through_the_id_names_key_value_and_range(
    env_id, override, key, value, allowed
):
    with pytest.raises(ConfigError) as err:
        gym.make(env_id, config=override)
    assert err.value.key == key, str(err.value)
    assert err.value.value == value
    assert allowed in err.value.allowed
    assert key in str(err.value) and repr(value) in str(err.value)


def test_bad_numerics_and_arguments_through_the_id():
    with pytest.raises(ConfigError, match="numerics"):
        gym.make(FAST, config=SHORT, numerics=3)
    with pytest.raises(ConfigError, match="fst"):
        gym.make(FAST, config=SHORT, numerics="fst")
    with pytest.raises(ValueError, match="observation_mode"):
        gym.make(FAST, config=SHORT, observation_mode="image")


@pytest.mark.parametrize(
    ("options", "key", "allowed"),
    [
        ({"site_types": ["bridge", "stable"]}, "options.site_types", "embankment"),
        ({"traffic_volume_scale": 50.0}, "options.traffic_volume_scale", "[0.1, 10]"),
        ({"traffic_growth_per_year": -0.1}, "options.traffic_growth_per_year", "[0, 0.2]"),
        ({"colour": 1}, "options", "site_types"),
    ],
)
def test_a_bad_option_through_the_id_names_key_value_and_range(options, key, allowed):
    env = gym.make(FAST, config=SHORT)
    with pytest.raises(ConfigError) as err:
        env.reset(seed=0, options=options)
    assert err.value.key == key and allowed in err.value.allowed, str(err.value)
    assert repr(err.value.value) in str(err.value)
    # the env holds no episode after a failed first reset (and the id's wrappers do not
    # hide that: the passive checker, which would break here, is off for the id)
    with pytest.raises(RuntimeError):
        env.step(NOTHING)
    obs, _ = env.reset(seed=0)  # a good reset afterwards works
    assert env.observation_space.contains(obs)


# --- the docstring says what the registration does ---------------------------------------


def _section(doc: str, name: str) -> str:
    start = doc.index(f"## {name}")
    rest = doc[start + 3 :]
    nxt = rest.find("\n## ")
    return rest if nxt < 0 else rest[:nxt]


def test_the_docstrings_arguments_table_matches_the_signature():
    doc = inspect.getdoc(TrackMaintenanceLineEnv)
    args = _section(doc, "Arguments")
    rows = dict(re.findall(r"^\| (\w+) \| ([^|]+?) \|", args, flags=re.M))
    rows.pop("argument")
    params = inspect.signature(TrackMaintenanceLineEnv.__init__).parameters
    assert list(rows) == [p for p in params if p != "self"]
    for name, default in rows.items():
        assert ast.literal_eval(default) == params[name].default, (name, default)
    # the example builds, and the fast id is what the class defaults build
    assert '``gym.make("TrackMaintenanceLineFast-v2", config={"n_sites": 4})``' in args
    assert f'| numerics | "{LINE_ENV_IDS[FAST]}" |' in args
    assert "``TrackMaintenanceLineEnv()`` therefore builds ``TrackMaintenanceLineFast-v2``" in args
    for env_id, numerics in LINE_ENV_IDS.items():
        assert f"``{env_id}`` is ``{numerics}``" in args


def test_the_version_history_names_every_registered_line_id():
    doc = inspect.getdoc(TrackMaintenanceLineEnv)
    history = _section(doc, "Version History")
    versions = {v.config for v in LINE_ENV_VERSIONS.values()}
    assert versions == {"line_v2"}
    assert "* v2:" in history and "``configs/env/line_v2.yaml``" in history
    for env_id, numerics in LINE_ENV_IDS.items():
        assert f"``{env_id}`` (``{numerics}``)" in history
    # an id the history names is registered, except the surrogate, which it says is not
    named = set(re.findall(r"``(TrackMaintenanceLine\w*-v\d+)``", doc))
    assert named - set(LINE_ENV_IDS) == {"TrackMaintenanceLineSurrogate-v2"}
    assert "No surrogate id" in history
    assert "registered yet" not in doc and "no id" not in doc  # the sentences before the ids
