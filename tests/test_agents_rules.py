"""Hand-written maintenance rules, the evaluator and their seeds (short horizons: fast)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from agents.episodes import EnvFactory, RuleSpec
from agents.evaluate import evaluate, run_episodes
from agents.policy import find_vecnormalize, load_policy
from agents.rules import (
    DoNothing,
    PeriodicRule,
    ThresholdRule,
    apply_action_masks,
    make_rule,
    split_observation,
)
from agents.seeds import (
    EVAL_SEED_START,
    TRAIN_SEEDS,
    check_evaluation_seeds,
    evaluation_seeds,
    training_seeds,
)
from agents.tuning import tune_rule
from track_env.env import TrackMaintenanceEnv
from track_env.env.config import load_env_config

YEARS = 0.05
DEEP_GAP = {"amplitude_mm": 20.0, "wavelength": 10.0, "centre_offset": 0.0}
NEAR_FLAT = {"amplitude_mm": 0.5, "wavelength": 30.0}


def make_env(years: float = YEARS, **kw) -> TrackMaintenanceEnv:
    cfg = dataclasses.replace(load_env_config("default"), horizon_years=years)
    return TrackMaintenanceEnv(config=cfg, **kw)


def all_rules(horizon: float = YEARS):
    return [
        DoNothing(),
        ThresholdRule(),
        ThresholdRule(profile_limit_mm=0.0, gap_limit_mm=0.0),  # asks for work everywhere
        PeriodicRule(period_years=horizon / 4, horizon_years=horizon, gap_limit_mm=0.0),
    ]


# --------------------------------------------------------------------------------------------
# masks
# --------------------------------------------------------------------------------------------


def test_apply_action_masks_takes_the_nearest_valid_choice():
    masks = np.array(
        [
            [1, 1, 1, 1],  # everything valid
            [1, 1, 0, 0],  # no gap: adjust only
            [1, 0, 1, 0],  # nothing to adjust: grout only
            [1, 0, 0, 0],  # nothing
        ],
        dtype=bool,
    )
    both = apply_action_masks(np.full(4, 3), masks.ravel())
    np.testing.assert_array_equal(both, [3, 1, 2, 0])
    np.testing.assert_array_equal(apply_action_masks(np.full(4, 1), masks), [1, 1, 0, 0])
    np.testing.assert_array_equal(apply_action_masks(np.full(4, 2), masks), [2, 0, 2, 0])
    np.testing.assert_array_equal(apply_action_masks(np.zeros(4, int), masks), [0, 0, 0, 0])
    # "both" masked although both parts are valid (another mask function): adjust first
    odd = np.array([[1, 1, 1, 0]], dtype=bool)
    np.testing.assert_array_equal(apply_action_masks(np.array([3]), odd), [1])
    batch = apply_action_masks(np.full((2, 4), 3), np.stack([masks.ravel(), masks.ravel()]))
    np.testing.assert_array_equal(batch, [[3, 1, 2, 0]] * 2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rules_never_return_a_masked_choice(seed):
    env = make_env()
    options = DEEP_GAP if seed == 0 else None
    for rule in all_rules():
        obs, _ = env.reset(seed=seed, options=options)
        state, start = None, np.ones(1, bool)
        for _ in range(5):
            masks = env.action_masks().reshape(-1, 4)
            action, state = rule.predict(obs, state, start, action_masks=masks.ravel())
            start = np.zeros(1, bool)
            assert action.shape == (8,) and action.dtype == np.int64
            assert masks[np.arange(8), action].all(), (rule, action, masks)
            obs, _, term, trunc, info = env.step(action)
            assert info["invalid_actions"] == 0
            if term or trunc:
                break


def test_unmasked_aggressive_rule_asks_for_masked_work():
    # the masks matter: without them the same rule asks for grouting where there is no gap
    env = make_env()
    obs, _ = env.reset(seed=0, options=DEEP_GAP)
    rule = ThresholdRule(profile_limit_mm=0.0, gap_limit_mm=0.0)
    masks = env.action_masks().reshape(-1, 4)
    raw, _ = rule.predict(obs)
    assert not masks[np.arange(8), raw].all()
    _, _, _, _, info = env.step(raw)
    assert info["invalid_actions"] > 0


# --------------------------------------------------------------------------------------------
# what the rules do
# --------------------------------------------------------------------------------------------


def test_threshold_rule_grouts_a_deep_gap():
    env = make_env()
    obs, _ = env.reset(seed=0, options=DEEP_GAP)
    gaps = obs["segments"].reshape(8, 5)[:, 1]
    assert gaps.max() > 10.0
    action, _ = ThresholdRule().predict(obs, action_masks=env.action_masks())
    grout = (action == 2) | (action == 3)
    np.testing.assert_array_equal(grout, gaps > ThresholdRule().gap_limit_mm)
    obs, _, _, _, info = env.step(action)
    assert info["segments_grouted"] == int(grout.sum()) > 0
    assert info["cost_grout"] > 0.0
    assert obs["segments"].reshape(8, 5)[:, 1].max() < 1.0


def test_threshold_rule_does_nothing_on_a_near_flat_track():
    env = make_env()
    obs, _ = env.reset(seed=0, options=NEAR_FLAT)
    rule = ThresholdRule()
    for _ in range(5):
        action, _ = rule.predict(obs, action_masks=env.action_masks())
        assert not action.any()
        obs, _, term, trunc, info = env.step(action)
        assert info["cost_maintenance"] == 0.0
        if term or trunc:
            break


def test_periodic_rule_acts_once_per_period():
    rule = PeriodicRule(period_years=2.0, horizon_years=10.0)
    segments = np.tile([5.0, 3.0, 0.5, 26.0, 100.0], 8)  # deviation and gap above the limits
    fractions = [0.0, 0.05, 0.19, 0.2, 0.21, 0.39, 0.41, 0.6, 0.61]  # years 0, 0.5, … 6.1
    acted = []
    state = None
    for k, f in enumerate(fractions):
        obs = {"segments": segments, "dynamics": np.zeros(4), "time": np.array([f, 1 - f])}
        action, state = rule.predict(obs, state, np.array([k == 0]))
        acted.append(bool(action.any()))
        if action.any():
            np.testing.assert_array_equal(action, np.full(8, 3))
    assert acted == [True, False, False, True, False, False, True, True, False]
    # a new episode starts afresh
    obs = {"segments": segments, "dynamics": np.zeros(4), "time": np.array([0.5, 0.5])}
    assert not rule.predict(obs, state, np.array([False]))[0].any()
    assert rule.predict(obs, state, np.array([True]))[0].all()


# --------------------------------------------------------------------------------------------
# observation forms
# --------------------------------------------------------------------------------------------


def test_rules_work_on_dict_flat_and_batched_observations():
    env_d, env_f = make_env(), make_env(observation_mode="flat")
    obs_d, _ = env_d.reset(seed=3, options=DEEP_GAP)
    obs_f, _ = env_f.reset(seed=3, options=DEEP_GAP)
    parts = split_observation(obs_f, 8)
    for key in obs_d:
        np.testing.assert_array_equal(parts[key], obs_d[key])
    assert split_observation(obs_f)["segments"].shape == (40,)  # n inferred
    obs_d2, _ = env_d.reset(seed=4, options=NEAR_FLAT)
    obs_f2, _ = env_f.reset(seed=4, options=NEAR_FLAT)
    batch_f = np.stack([obs_f, obs_f2])
    batch_d = {k: np.stack([obs_d[k], obs_d2[k]]) for k in obs_d}
    for rule in all_rules():
        a_d, _ = rule.predict(obs_d)
        a_f, _ = rule.predict(obs_f)
        np.testing.assert_array_equal(a_d, a_f)
        b_d, _ = rule.predict(batch_d, episode_start=np.ones(2, bool))
        b_f, _ = rule.predict(batch_f, episode_start=np.ones(2, bool))
        assert b_d.shape == b_f.shape == (2, 8)
        np.testing.assert_array_equal(b_d, b_f)
        np.testing.assert_array_equal(b_d[0], a_d)
        np.testing.assert_array_equal(b_d[1], rule.predict(obs_d2)[0])
    assert ThresholdRule().predict(batch_f)[0][0].any()
    assert not ThresholdRule().predict(batch_f)[0][1].any()


def test_split_observation_rejects_a_wrong_length():
    with pytest.raises(ValueError, match="does not fit"):
        split_observation(np.zeros(46), 7)
    with pytest.raises(ValueError, match="not 5 n"):
        split_observation(np.zeros(47))


def test_make_rule_and_bad_parameters():
    assert make_rule("threshold", profile_limit_mm=3.0) == ThresholdRule(3.0, 2.0)
    assert make_rule("periodic", horizon_years=7.0).horizon_years == 7.0
    with pytest.raises(ValueError, match="horizon_years"):
        make_rule("periodic")
    with pytest.raises(ValueError, match="no parameter"):
        make_rule("threshold", limit=1.0)
    with pytest.raises(ValueError, match="unknown rule"):
        make_rule("random")
    with pytest.raises(ValueError, match="≥ 0"):
        ThresholdRule(profile_limit_mm=-1.0)


# --------------------------------------------------------------------------------------------
# seeds
# --------------------------------------------------------------------------------------------


def test_training_and_evaluation_seeds_are_disjoint():
    assert TRAIN_SEEDS.stop <= EVAL_SEED_START
    assert not set(training_seeds(50, TRAIN_SEEDS.stop - 50)) & set(evaluation_seeds(50))
    with pytest.raises(ValueError, match="not training seeds"):
        training_seeds(5, TRAIN_SEEDS.stop - 2)
    with pytest.raises(ValueError, match="not evaluation seeds"):
        evaluation_seeds(3, EVAL_SEED_START - 1)
    with pytest.raises(ValueError, match="not evaluation seeds"):
        check_evaluation_seeds([5])


def test_tune_rule_refuses_evaluation_seeds_and_evaluate_refuses_training_seeds():
    factory = EnvFactory(horizon_years=0.01)
    grid = {"profile_limit_mm": [2.0]}
    with pytest.raises(ValueError, match="not training seeds"):
        tune_rule("threshold", grid, [EVAL_SEED_START], factory)
    with pytest.raises(ValueError, match="not training seeds"):
        tune_rule("threshold", grid, [0, 1, 100_003], factory)
    with pytest.raises(ValueError, match="not evaluation seeds"):
        evaluate({"t": "threshold"}, [0, 1], factory)


def test_tune_rule_picks_the_best_grid_point_on_training_seeds():
    factory = EnvFactory(horizon_years=0.02)
    # limits of 0 work everywhere at every step (possessions); 100 mm never works
    grid = {"profile_limit_mm": [0.0, 100.0], "gap_limit_mm": [100.0]}
    result = tune_rule("threshold", grid, [7], factory, workers=1)
    assert [row["params"]["profile_limit_mm"] for row in result.table] == [0.0, 100.0]
    returns = [row["mean_return"] for row in result.table]
    assert result.best_params == result.table[int(np.argmax(returns))]["params"]
    assert result.best_mean_return == max(returns)
    assert result.train_seeds == [7]
    json.dumps(result.to_json())


# --------------------------------------------------------------------------------------------
# evaluator
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def saved_models(tmp_path_factory):
    """An untrained MaskablePPO (flat, with VecNormalize stats) and a PPO (Dict), saved."""
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    folder = tmp_path_factory.mktemp("models")
    flat = make_env(observation_mode="flat")
    MaskablePPO("MlpPolicy", flat, n_steps=8, batch_size=8, seed=0).save(folder / "model.zip")
    norm = VecNormalize(DummyVecEnv([lambda: make_env(observation_mode="flat")]))
    norm.obs_rms.mean[:] = 1.0  # something to normalise with
    norm.save(folder / "vecnormalize.pkl")
    dict_dir = folder / "dict"
    dict_dir.mkdir()
    PPO("MultiInputPolicy", make_env(), n_steps=8, batch_size=8, seed=0).save(dict_dir / "ppo.zip")
    return {"maskable": folder / "model.zip", "ppo": dict_dir / "ppo.zip"}


@pytest.mark.slow
def test_find_vecnormalize(saved_models, tmp_path):
    assert find_vecnormalize(saved_models["maskable"]).name == "vecnormalize.pkl"
    assert find_vecnormalize(saved_models["ppo"]) is None
    (tmp_path / "rl_model_vecnormalize_100_steps.pkl").write_bytes(b"")
    assert find_vecnormalize(tmp_path / "rl_model_100_steps.zip") is not None


@pytest.mark.slow
def test_evaluator_is_reproducible_and_independent_of_workers(saved_models):
    policies = {
        "do_nothing": "do_nothing",
        "threshold": "threshold",
        "periodic": RuleSpec("periodic", {"period_years": 0.005}),
        "maskable": str(saved_models["maskable"]),
    }
    factory = EnvFactory(horizon_years=0.02)
    seeds = [EVAL_SEED_START, EVAL_SEED_START + 1]
    one = evaluate(policies, seeds, factory, workers=1)
    two = evaluate(policies, seeds, factory, workers=2)  # fresh envs in other processes
    assert one.to_json() == two.to_json()
    assert one.csv() == two.csv() and one.markdown() == two.markdown()
    # every policy met the same episodes
    for s in range(len(seeds)):
        draws = [one.episodes[p][s].draws for p in policies]
        assert all(d == draws[0] for d in draws)
    # masked policies never had work skipped; rules did their metrics consistently
    for p in ("do_nothing", "threshold", "periodic", "maskable"):
        assert one.values(p, "invalid_actions").sum() == 0
    assert one.values("do_nothing", "maintenance_cost").sum() == 0.0
    assert (one.values("threshold", "interventions") > 0).all()
    ep = one.episodes["threshold"][0]
    assert ep.metrics["steps"] == len(ep.rewards) == ep.applied.shape[0]
    assert ep.metrics["return"] == pytest.approx(ep.rewards.sum())
    assert ep.metrics["years"] == pytest.approx(0.02)
    summary = one.summary()["threshold"]["return"]
    assert summary.n == 2 and summary.low <= summary.mean <= summary.high


def test_evaluator_loads_a_dict_ppo_model(saved_models):
    model = load_policy(saved_models["ppo"])
    assert not model.maskable and model.observation_mode == "dict" and model.vecnormalize is None
    masked = load_policy(saved_models["maskable"])
    assert masked.maskable and masked.observation_mode == "flat" and masked.vecnormalize
    assert masked.vecnormalize_path.name == "vecnormalize.pkl"
    res = evaluate({"ppo": saved_models["ppo"]}, [100_000], EnvFactory(horizon_years=0.02), 1)
    ep = res.episodes["ppo"][0]
    assert ep.actions.shape == (ep.metrics["steps"], 8)
    # PPO gets no masks: what it asks for and what is done may differ, and that is counted
    skipped = int(np.count_nonzero(ep.actions != ep.applied))
    assert (skipped > 0) == (ep.metrics["invalid_actions"] > 0)


def test_evaluator_outputs(tmp_path):
    from agents.report import write_outputs

    factory = EnvFactory(horizon_years=0.02)
    res = evaluate({"do_nothing": "do_nothing", "threshold": "threshold"}, [100_000], factory, 1)
    paths = write_outputs(res, tmp_path, meta={"note": "test"})
    names = {p.name for p in paths}
    assert {"table.md", "table.csv", "comparison.png", "interventions.png"} <= names
    assert "| `threshold` |" in (tmp_path / "table.md").read_text()
    rows = (tmp_path / "table.csv").read_text().splitlines()
    assert rows[0] == "policy,metric,n,mean,std,ci95_half,ci95_low,ci95_high"
    res.plot_interventions(tmp_path / "years.png", "threshold", time_axis="years")


def test_periodic_rule_with_a_wrong_horizon_is_refused():
    factory = EnvFactory(horizon_years=0.02)
    with pytest.raises(ValueError, match="horizon_years"):
        evaluate({"p": PeriodicRule(1.0, horizon_years=30.0)}, [100_000], factory, workers=1)


@pytest.mark.slow
def test_cli_tune_rules_then_evaluate(tmp_path):
    from track_env.cli import main

    common = ["--years", "0.01", "--workers", "1", "--out", str(tmp_path)]
    assert main(["tune-rules", "--rules", "periodic", "--train-seeds", "1", *common]) == 0
    tuned = json.loads((tmp_path / "tuned_rules.json").read_text())
    assert tuned["train_seeds"] == [0]
    assert set(tuned["rules"]) == {"periodic"}
    args = ["evaluate", "--policies", "do_nothing,periodic", "--seeds", "2", *common]
    assert main(args) == 0
    meta = json.loads((tmp_path / "evaluation.json").read_text())
    assert meta["seeds"] == [100_000, 100_001]
    assert meta["policies"]["periodic"]["params"] == tuned["rules"]["periodic"]["params"]
    assert main(["evaluate", "--policies", "threshold", "--seed-start", "5", *common]) == 2
    assert main(["evaluate", "--policies", "nope", *common]) == 2


def test_ray_backend_without_ray_is_a_clear_error():
    try:
        import ray  # noqa: F401
    except ImportError:
        with pytest.raises(RuntimeError, match="pip install"):
            evaluate({"t": "threshold"}, [100_000], EnvFactory(horizon_years=0.01), 1, "ray")
    else:
        pytest.skip("ray is installed")


def test_ray_backend_matches_local():
    ray = pytest.importorskip("ray")
    factory = EnvFactory(horizon_years=0.02)
    policies = {"do_nothing": "do_nothing", "threshold": "threshold"}
    seeds = [100_000, 100_001]
    ray.init(num_cpus=2, include_dashboard=False)
    try:
        on_ray = evaluate(policies, seeds, factory, workers=2, backend="ray")
    finally:
        ray.shutdown()
    local = run_episodes(policies, seeds, factory, workers=1)
    assert on_ray.to_json() == local.to_json()
