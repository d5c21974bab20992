"""Quality gates of the maintenance environment."""

from __future__ import annotations

import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest

import track_env  # noqa: F401  (registers the ids)
from track_env.env import TrackMaintenanceEnv
from track_env.env.config import load_env_config
from track_env.env.costs import CostModel
from track_env.env.interventions import WorkDone
from track_env.env.observation import split_observation
from track_env.physics.longterm import LongTermSimulation
from track_env.physics.static import StaticSolver


def short_config(years: float = 0.02, **changes):
    cfg = load_env_config("default")
    return dataclasses.replace(cfg, horizon_years=years, **changes)


def make_env(years: float = 0.02, **kw) -> TrackMaintenanceEnv:
    return TrackMaintenanceEnv(config=short_config(years), **kw)


def rollout(env, seed, actions, options=None):
    obs, info = env.reset(seed=seed, options=options)
    out = [(obs, info["draws"])]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, {k: v for k, v in info.items() if k != "indices"}))
        if term or trunc:
            break
    return out


def test_gymnasium_make_after_import():
    env = gym.make("TrackMaintenanceFast-v0")
    assert env.unwrapped.numerics == "fast"
    assert gym.spec("TrackMaintenance-v0").kwargs["numerics"] == "full"
    env.close()


@pytest.mark.parametrize("mode", ["dict", "flat"])
def test_gymnasium_env_checker(mode):
    from gymnasium.utils.env_checker import check_env

    check_env(make_env(observation_mode=mode), skip_render_check=True)


@pytest.mark.parametrize("mode", ["dict", "flat"])
def test_sb3_env_checker(mode):
    from stable_baselines3.common.env_checker import check_env

    check_env(make_env(observation_mode=mode), warn=True)


def test_same_seed_same_actions_identical_trajectories():
    rng = np.random.default_rng(5)
    actions = [rng.integers(0, 4, size=8) for _ in range(6)]
    a = rollout(make_env(), 11, actions)
    np.random.seed(123)  # the global RNG must not matter
    _ = np.random.random(10)
    b = rollout(make_env(), 11, actions)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    np.testing.assert_array_equal(
                        np.asarray(u[k], dtype=object), np.asarray(v[k], dtype=object)
                    )
            else:
                np.testing.assert_array_equal(u, v)
    c = rollout(make_env(), 12, actions)
    assert c[0][1]["amplitude_mm"] != a[0][1]["amplitude_mm"]


def test_reward_terms_sum_to_reward_and_costs_are_reported():
    env = make_env()
    env.reset(seed=3, options={"amplitude_mm": 20.0, "wavelength": 10.0})
    _, reward, *_, info = env.step(np.full(8, 3))
    assert (
        reward == info["reward_maintenance"] + info["reward_ride_quality"] + info["reward_safety"]
    )
    assert info["cost_maintenance"] == pytest.approx(
        info["cost_fasteners"] + info["cost_grout"] + info["cost_possession"]
    )
    assert info["grout_volume_m3"] > 0 and info["fasteners_adjusted"] > 0
    assert info["cost_possession"] == env.env_config.costs.possession
    assert isinstance(reward, float)


def test_maintenance_restores_profile_and_support():
    env = make_env()
    obs, _ = env.reset(
        seed=0, options={"amplitude_mm": 20.0, "wavelength": 10.0, "centre_offset": 0.0}
    )
    assert obs["segments"].reshape(8, 5)[:, 1].max() > 5.0  # a deep gap
    obs, *_ = env.step(np.full(8, 3))
    seg = obs["segments"].reshape(8, 5)
    assert seg[:, 1].max() < 0.5  # grouted (only this interval's new settlement remains)
    assert seg[:, 0].max() < 1.0  # re-shimmed to within about one 1 mm step
    assert seg[:, 3].min() < 26.0  # adjustment range used up somewhere


def test_masked_actions_do_nothing_and_are_counted():
    env = make_env()
    env.reset(seed=0, options={"amplitude_mm": 5.0, "wavelength": 30.0})
    mask = env.action_masks().reshape(-1, 4)
    assert mask[:, 0].all()
    no_gap = ~mask[:, 2]
    assert no_gap.any()
    act = np.where(no_gap, 2, 0)
    _, reward, *_, info = env.step(act)
    assert info["segments_grouted"] == 0 and info["cost_maintenance"] == 0.0
    assert info["invalid_actions"] == int(no_gap.sum())
    with pytest.raises(ValueError, match="MultiDiscrete"):
        env.step(np.full(8, 7))


def test_do_nothing_equals_the_standalone_baseline():
    env = make_env(years=0.05)
    env.reset(seed=0, options={"scenario": "cosine_l20m_a10mm"})
    steps = []
    while True:
        _, _, term, trunc, info = env.step(np.zeros(8, dtype=int))
        steps.append(info)
        if term or trunc:
            break
    sim = LongTermSimulation(env.unwrapped.current_config)
    records = [r for r, _ in sim.run(years=0.05)]
    assert len(records) == len(steps)
    for rec, info in zip(records, steps, strict=True):
        assert rec.delta_passes == info["delta_passes"]
        assert rec.indices == info["pass_indices"]


def test_pickle_and_subproc_vec_env():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    env = make_env()
    env.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env))
    a = np.zeros(8, dtype=int)
    np.testing.assert_array_equal(env.step(a)[0]["segments"], clone.step(a)[0]["segments"])
    vec = SubprocVecEnv([lambda: make_env(observation_mode="flat") for _ in range(2)])
    try:
        vec.seed(0)
        obs = vec.reset()
        assert obs.shape == (2, vec.observation_space.shape[0])
        obs, rewards, dones, infos = vec.step(np.zeros((2, 8), dtype=int))
        assert rewards.shape == (2,)
    finally:
        vec.close()


def test_render_modes():
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    env = make_env(render_mode="ansi")
    env.reset(seed=0)
    assert "seg" in env.render()


def test_do_nothing_step_solves_the_static_state_once(monkeypatch):
    """The static state of the new track is solved once per do-nothing step (was three times).

    The pass solves it for its own envelopes; the env reads it from there. The only other
    static solve is the pass's starting equilibrium with the vehicle standing on the track.
    """
    env = make_env(years=0.05)
    env.reset(seed=4)
    calls = {"track": 0, "vehicle": 0}
    solve = StaticSolver.state

    def counting(self, *args, **kwargs):
        calls["vehicle" if kwargs.get("vehicle_front_x") is not None else "track"] += 1
        return solve(self, *args, **kwargs)

    monkeypatch.setattr(StaticSolver, "state", counting)
    for _ in range(3):
        _, _, term, trunc, _ = env.step(np.zeros(8, dtype=int))
        assert not (term or trunc)
    assert calls == {"track": 3, "vehicle": 3}
    # and what the env observes is that very static state of the new track
    sim = env.sim
    static = sim.system.static_state(sim.condition(env.state))
    np.testing.assert_array_equal(env.profile.rail_displacement, static.rail_displacement)
    np.testing.assert_array_equal(env.profile.gap, static.gap)


def test_cost_model_terms_sum_exactly_to_the_reward():
    cfg = load_env_config("default")
    model = CostModel(cfg.costs, cfg.safety, cfg.reward_scale)
    rng = np.random.default_rng(0)
    limit = cfg.safety.unloading_rate_limit
    for k in range(50):
        work = WorkDone(
            fasteners_adjusted=int(rng.integers(0, 60)),
            grout_volume_m3=float(rng.uniform(0, 0.3)) * (k % 2),
            segments_adjusted=(0,),
        )
        indices = {
            "carbody_acceleration_max_ms2": float(rng.uniform(0, 2)),
            "wheel_unloading_rate": float(rng.uniform(0, 1)),
        }
        reward, info = model(work, float(rng.uniform(0, 7e5)), indices)
        terms = info["reward_maintenance"] + info["reward_ride_quality"] + info["reward_safety"]
        assert reward == terms
        assert (info["cost_safety"] > 0) == (indices["wheel_unloading_rate"] > limit)
        assert info["cost_possession"] == (cfg.costs.possession if work.any else 0.0)
        assert info["cost_maintenance"] == pytest.approx(
            info["cost_fasteners"] + info["cost_grout"] + info["cost_possession"]
        )


def test_flat_observation_splits_into_the_dict_one():
    dict_env, flat_env = make_env(), make_env(observation_mode="flat")
    a, _ = dict_env.reset(seed=2)
    b, _ = flat_env.reset(seed=2)
    parts = split_observation(b)
    for key in ("segments", "dynamics", "time"):
        np.testing.assert_array_equal(parts[key], a[key])
    assert flat_env.observation_space.contains(b) and dict_env.observation_space.contains(a)
