"""The line environment's gates: spaces and checkers, determinism, copies, vector envs, the
do-nothing equivalence with standalone long-term runs, resources, restriction and errors."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from track_env.env.line import COST_TERMS, TrackMaintenanceLineEnv
from track_env.env.line_config import load_line_config
from track_env.env.line_observation import (
    LINE_BUDGET_LEFT,
    LINE_YEARS_TO_RENEWAL,
    OBS_LINE,
    OBS_SITE_STATUS,
    STATUS_RESTRICTED,
    per_site,
)
from track_env.env.site import (
    Recipe,
    apply_step,
    apply_stiffness_step,
    step_profile,
    stiffness_step_profile,
)
from track_env.physics.longterm import LongTermSimulation
from track_env.physics.validation import ConfigError

K = 2
NOTHING = [0] * (K + 1)
OFF = {
    "traffic": {"enabled": False},
    "events": {"enabled": False},
    "measurement": {"enabled": False},
    "restriction": {"enabled": False},
}
DEEP = {"site_types": {"embankment": {"draws": {"amplitude_mm": {"low": 30.0, "high": 30.0}}}}}


def short(**overrides) -> dict:
    """Overrides of a short, cheap line: K = 2, one year, a coarse settlement threshold."""
    base = {
        "n_sites": K,
        "horizon_years": 1.0,
        "settlement_threshold_mm": 2.0,
        "resources": {"capacity_sites": 1},
    }
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    return base


def make(**overrides) -> TrackMaintenanceLineEnv:
    return TrackMaintenanceLineEnv(config=short(**overrides), numerics="fast")


def rollout(env: TrackMaintenanceLineEnv, seed: int, actions: list) -> list:
    out = [env.reset(seed=seed)]
    for a in actions:
        out.append(env.step(a))
    return out


def assert_same(a, b) -> None:
    """Equal nested results, arrays bit for bit."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, list | tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b or (a != a and b != b)  # NaN == NaN here


def test_spaces_and_masks_have_the_documented_layout():
    env = make()
    assert list(env.action_space.nvec) == [3] + [4] * K
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert obs["measured"].shape == (2 * K,) and obs["site_type"].shape == (4 * K,)
    assert obs[OBS_LINE].shape == (6,) and obs[OBS_LINE][LINE_BUDGET_LEFT] == 1.0
    assert per_site(obs["site_type"], "site_type").sum(axis=1).tolist() == [1.0] * K
    assert env.action_masks().shape == (3 + 4 * K,)
    flat = TrackMaintenanceLineEnv(config=short(), observation_mode="flat")
    fobs, _ = flat.reset(seed=0)
    assert flat.observation_space.contains(fobs)
    np.testing.assert_array_equal(fobs, np.concatenate(list(obs.values())))


def test_reshim_recipe_is_masked_where_nothing_is_beyond_the_threshold():
    flat_site = {"draws": {"amplitude_mm": {"low": 0.0, "high": 0.0}}}
    env = make(
        measurement={"enabled": False},
        events={"enabled": False},
        site_types={"stable": flat_site},
        reshim_threshold_mm=5.0,
    )
    env.reset(seed=0, options={"site_types": ["stable", "stable"]})
    mask = env.action_masks().reshape(-1)[3:].reshape(K, 4)
    assert not mask[:, Recipe.RESHIM].any() and mask[:, Recipe.GROUT].all()
    _, _, _, _, info = env.step([2, Recipe.RESHIM, 0])
    assert info["invalid_actions"] == 1 and info["treated"] == []
    assert info["cost_possession"] > 0 and info["cost_work"] == 0.0


@pytest.mark.slow
def test_both_checkers_pass_without_warnings():
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    for mode in ("dict", "flat"):
        env = TrackMaintenanceLineEnv(config=short(), observation_mode=mode)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            gym_check(env, skip_render_check=True)
            sb3_check(env, warn=True)


# Determinism (same seed and actions) and deepcopy / pickle stepping bit for bit are gated on
# the registered ids, which build this class (tests/env/test_line_ids.py).


@pytest.mark.slow
def test_subproc_vec_env_matches_single_envs():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([make, make], start_method="spawn")
    try:
        vec.seed(11)
        obs = vec.reset()
        acts = np.array([NOTHING, [2, 1, 3]])
        vobs, rew, _, _ = vec.step(acts)
    finally:
        vec.close()
    for i in range(2):
        env = make()
        o, _ = env.reset(seed=11 + i)
        np.testing.assert_array_equal(obs["measured"][i], o["measured"])
        o, r, *_ = env.step(acts[i])
        np.testing.assert_array_equal(vobs["measured"][i], o["measured"])
        assert rew[i] == r


def test_do_nothing_without_randomness_equals_standalone_long_term_runs():
    env = make(**OFF)
    env.reset(seed=5, options={"site_types": ["embankment", "stable"]})
    sims = [LongTermSimulation(s.config) for s in env.sites]
    states = [sim.initial_state() for sim in sims]
    for k in (1, 2):
        _, _, term, _, info = env.step(NOTHING)
        assert info["cost_delay"] == 0.0 and not any(info["restricted"])
        for i, (sim, site) in enumerate(zip(sims, env.sites, strict=True)):
            end = sim.horizon_passes(0.5 * k)
            n = 0
            while states[i].passes < end * (1 - 1e-12):
                _, states[i] = sim.step(states[i], max_passes=end - states[i].passes)
                n += 1
            assert n == info["iterations"][i] > 0
            np.testing.assert_array_equal(
                sim.settlement(states[i]), site.sim.settlement(site.state)
            )
            np.testing.assert_array_equal(states[i].strain, site.state.strain)
    assert term


def test_a_transition_site_is_its_settlement_step_on_the_standalone_physics():
    env = make(**OFF)
    _, info = env.reset(seed=2, options={"site_types": ["transition", "stable"]})
    site, d = env.sites[0], info["draws"]["sites"][0]
    assert 3.0 <= d["step_mm"] <= 10.0 and d["amplitude_mm"] == 0.0
    assert 2.0 <= d["stiffness_ratio"] <= 5.0
    assert info["draws"]["sites"][1]["stiffness_ratio"] == 1.0  # only the transition's
    first_pass = site.last_pass
    sim = LongTermSimulation(site.config)
    lay = sim.system.layout
    profile = step_profile(
        lay.spring_x, lay.window, d["centre"], d["step_mm"] * 1e-3, d["ramp_m"], d["step_side"]
    )
    assert profile.max() == pytest.approx(d["step_mm"] * 1e-3, rel=1e-3)
    outside = (lay.spring_x < lay.window[0]) | (lay.spring_x > lay.window[1])
    assert np.all(profile[outside] == 0.0)  # the step stays within the monitored zone
    apply_step(sim, profile, d["weak_zone_ratio"])
    uniform = sim.run_pass(sim.initial_state())
    # the structure side (unsettled) stands on the stiffer support, the same ramp
    stiffness = stiffness_step_profile(
        lay.spring_x, d["centre"], d["ramp_m"], d["step_side"], d["stiffness_ratio"]
    )
    structure_side = d["step_side"] * (lay.spring_x - d["centre"]) < -0.5 * d["ramp_m"]
    assert np.all(stiffness[structure_side] == d["stiffness_ratio"])
    assert np.all(stiffness[profile == profile.max()] == 1.0)
    apply_stiffness_step(sim, stiffness)
    state = sim.initial_state()
    standalone = sim.run_pass(state)
    assert standalone.indices == first_pass.indices  # the same pass, bit for bit
    assert np.array_equal(standalone.final_state, first_pass.final_state)
    assert standalone.indices != uniform.indices  # the stiffness step is in it
    _, _, _, _, info = env.step(NOTHING)
    end = sim.horizon_passes(0.5)
    while state.passes < end * (1 - 1e-12):
        _, state = sim.step(state, max_passes=end - state.passes)
    np.testing.assert_array_equal(sim.settlement(state), site.sim.settlement(site.state))
    # weak soil on the settled side: it settles more than the structure's stiffer, stronger side
    change = sim.settlement(state) - sim.initial_settlement
    settled = profile > 0.5 * profile.max()
    structure = (profile == 0.0) & sim.zone
    assert change[settled].mean() > change[structure].mean()
    # the ratio's range: within [1, 10], and only where a settlement step gives it a side
    for kind, ratio, allowed in (
        ("transition", {"low": 0.5, "high": 2.0}, r"a range within \[1, 10\]"),
        ("stable", {"low": 2.0, "high": 2.0}, "unless step_mm"),
    ):
        key = rf"site_types\.{kind}\.stiffness_ratio = Range\(low={ratio['low']}"
        with pytest.raises(ConfigError, match=rf"{key}.*{allowed}"):
            TrackMaintenanceLineEnv(config={"site_types": {kind: {"stiffness_ratio": ratio}}})


def test_possession_fills_worst_first_within_capacity_and_budget():
    env = make(measurement={"enabled": False}, events={"enabled": False}, **DEEP)
    env.reset(seed=1, options={"site_types": ["stable", "embankment"]})
    sev = [s.severity for s in env.sites]
    assert sev[1] > sev[0]
    _, reward, _, _, info = env.step([2, Recipe.LIFT_RESHIM, Recipe.LIFT_RESHIM])
    assert info["treated"] == [1] and info["deferred_capacity"] == [0]
    costs = env.line_config.costs
    assert info["cost_mobilisation"] == costs.mobilisation
    assert info["cost_possession"] == costs.possession and info["cost_work"] > 0
    assert reward == sum(info[f"reward_{t}"] for t in COST_TERMS)
    assert info["budget_left"] == pytest.approx(
        env.line_config.resources.budget_per_year - costs.mobilisation - info["cost_work"]
    )
    # a budget smaller than the works defers the site (no work, no cost)
    poor = make(
        measurement={"enabled": False},
        events={"enabled": False},
        resources={"budget_per_year": 100.0},
        **DEEP,
    )
    poor.reset(seed=1, options={"site_types": ["stable", "embankment"]})
    before = poor.sites[1].state
    _, _, _, _, info = poor.step([2, 0, Recipe.LIFT_RESHIM])
    assert info["treated"] == [] and info["deferred_budget"] == [1]
    assert info["cost_work"] == 0.0 and info["cost_mobilisation"] == 0.0
    assert np.array_equal(poor.sites[1].state.lift, before.lift)


def test_a_site_past_its_immediate_action_limit_runs_restricted_until_treated():
    env = make(measurement={"enabled": False}, events={"enabled": False}, **DEEP)
    obs, info = env.reset(seed=1, options={"site_types": ["stable", "embankment"]})
    speed = env.line_config.restriction.restricted_speed_kmh
    assert info["limit_class"][1] == 3 and info["restricted"] == [False, True]
    assert per_site(obs[OBS_SITE_STATUS], OBS_SITE_STATUS)[1, STATUS_RESTRICTED] == 1.0
    site = env.sites[1]
    assert site.last_pass.speed_kmh == speed and env.sites[0].last_pass.speed_kmh == 350.0
    _, _, _, _, info = env.step(NOTHING)
    vehicles = env.base_config.longterm.traffic.vehicles_per_train
    trains = site.sim.horizon_passes(0.5) / vehicles  # every train of the step was slowed
    assert info["cost_delay"] == pytest.approx(trains * env.line_config.costs.delay_per_train)
    assert site.last_pass.speed_kmh == speed  # the physics runs the restricted speed
    _, _, _, _, info = env.step([2, 0, Recipe.LIFT_RESHIM])
    assert info["treated"] == [1]
    unsafe = site.last_pass.indices["wheel_unloading_rate"] > 0.8
    assert site.restricted == (info["limit_class"][1] == 3 or unsafe)
    assert site.last_pass.speed_kmh == (speed if site.restricted else 350.0)


def test_bad_config_and_options_raise_config_error_naming_them():
    for overrides, key in (
        ({"n_sites": 40}, "n_sites"),
        ({"resources": {"capacity_sites": 0}}, "resources.capacity_sites"),
        ({"resources": {"budget_per_year": -5.0}}, "resources.budget_per_year"),
        ({"site_mix": {"embankment": -1.0}}, "site_mix.embankment"),
        ({"limits": {"level_immediate_mm": 5.0}}, "level_immediate_mm"),
        ({"restriction": {"restricted_speed_kmh": 400.0}}, "restriction.restricted_speed_kmh"),
        ({"costs": {"posession": 1.0}}, "costs.posession"),
    ):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            TrackMaintenanceLineEnv(config=overrides)
    env = make()
    for options, key in (
        ({"site_types": ["bridge", "stable"]}, "options.site_types"),
        ({"traffic_volume_scale": 50.0}, "options.traffic_volume_scale"),
        ({"colour": 1}, "options"),
    ):
        with pytest.raises(ConfigError, match=key):
            env.reset(seed=0, options=options)
        with pytest.raises(RuntimeError):
            env.step(NOTHING)
    with pytest.raises(ValueError, match="outside"):
        env.reset(seed=0)
        env.step([3, 0, 0])
    assert load_line_config().n_sites == 6


def test_the_line_has_its_two_ids_no_surrogate_one_and_builds_with_overrides():
    import track_env  # noqa: F401  (registers the ids)

    line_ids = {env_id for env_id in gym.registry if env_id.startswith("TrackMaintenanceLine")}
    assert line_ids == {"TrackMaintenanceLine-v2", "TrackMaintenanceLineFast-v2"}
    assert "TrackMaintenanceLineSurrogate-v2" not in gym.registry
    env = TrackMaintenanceLineEnv(config=short(), numerics="fast")
    assert env.n_sites == K and env.numerics == "fast"


@pytest.mark.slow  # a validation: a short training run on the line
def test_maskable_ppo_trains_on_the_line_with_its_masks():
    sb3_contrib = pytest.importorskip("sb3_contrib")

    env = TrackMaintenanceLineEnv(config=short(), observation_mode="flat")
    model = sb3_contrib.MaskablePPO("MlpPolicy", env, n_steps=4, batch_size=4, n_epochs=1, seed=0)
    model.learn(total_timesteps=4)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, action_masks=env.action_masks())
    assert env.action_space.contains(action)


def test_the_docstring_names_every_observation_key_and_action_code():
    from track_env.env.line_observation import LINE_OBS_KEYS
    from track_env.env.observation import Campaign

    doc = TrackMaintenanceLineEnv.__doc__
    for heading in ("Description", "Action Space", "Observation Space", "Rewards", "Episode End"):
        assert f"## {heading}" in doc
    for key in LINE_OBS_KEYS:
        assert f"| {key} |" in doc
    for code in (*Campaign, *Recipe):
        assert f"``{type(code).__name__}.{code.name}`` = {int(code)}" in doc
    for term in COST_TERMS:
        assert term.replace("_", " ") in doc


def test_the_safety_end_comes_only_where_the_restricted_speed_is_unsafe_too():
    deep = {"draws": {"amplitude_mm": {"low": 20.0, "high": 20.0}}}
    common = {"measurement": {"enabled": False}, "events": {"enabled": False}}
    env = make(**common, site_types={"embankment": deep}, safety={"unloading_rate_limit": 0.9})
    env.reset(seed=0, options={"site_types": ["embankment", "stable"]})
    rate = env.sites[0].last_pass.indices["wheel_unloading_rate"]
    assert not env.sites[0].restricted
    # a limit between the restricted speed's unloading rate and the line speed's
    probe = env.sites[0]
    probe.restricted, probe.restricted_speed_kmh = True, 200.0
    slow = probe.run_pass(probe.state).indices["wheel_unloading_rate"]
    assert slow < rate
    limit = 0.5 * (slow + rate)
    env = make(**common, site_types={"embankment": deep}, safety={"unloading_rate_limit": limit})
    _, info = env.reset(seed=0, options={"site_types": ["embankment", "stable"]})
    assert info["restricted"] == [True, False]  # unsafe at line speed: restricted at once
    _, _, term, _, info = env.step(NOTHING)
    assert not info["unsafe"] and info["cost_safety"] == 0.0 and info["cost_delay"] > 0
    # a limit below the restricted speed's rate ends the episode, with the penalty
    low = {"unloading_rate_limit": 0.5 * slow}
    env = make(**common, site_types={"embankment": deep}, safety=low)
    env.reset(seed=0, options={"site_types": ["embankment", "stable"]})
    _, _, term, _, info = env.step(NOTHING)
    assert term and info["unsafe_sites"] == [0]
    assert info["cost_safety"] == env.line_config.costs.safety_penalty
    # without the restriction a pass unsafe at line speed ends it (the single-zone rule)
    env = make(
        measurement={"enabled": False},
        events={"enabled": False},
        restriction={"enabled": False},
        site_types={"embankment": deep},
        safety={"unloading_rate_limit": limit},
    )
    env.reset(seed=0, options={"site_types": ["embankment", "stable"]})
    _, _, term, _, info = env.step(NOTHING)
    assert term and info["unsafe_sites"] == [0] and not any(info["restricted"])


def test_the_budget_renews_every_calendar_year_and_is_observed():
    env = make(measurement={"enabled": False}, events={"enabled": False}, **DEEP)
    env.reset(seed=1, options={"site_types": ["stable", "embankment"]})
    per_year = env.line_config.resources.budget_per_year
    obs, _, _, _, info = env.step([2, 0, Recipe.LIFT_RESHIM])
    spent = info["cost_mobilisation"] + info["cost_work"]
    assert 0 < spent < per_year and info["treated"] == [1]
    line = obs[OBS_LINE]
    assert line[LINE_BUDGET_LEFT] == pytest.approx((per_year - spent) / per_year, rel=1e-6)
    assert line[LINE_YEARS_TO_RENEWAL] == pytest.approx(0.5)
    obs, *_ = env.step(NOTHING)  # the second calendar year starts: a full budget
    assert obs[OBS_LINE][LINE_BUDGET_LEFT] == 1.0
    assert obs[OBS_LINE][LINE_YEARS_TO_RENEWAL] == pytest.approx(1.0)
