"""The batched vector env of the maintenance env and its pass requests."""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import track_env.physics.longterm as longterm  # noqa: E402
from agents.learners.batched_vec_env import BatchedVecEnv  # noqa: E402
from track_env.env.batched import run_passes  # noqa: E402
from track_env.env.config import EnvConfig, load_env_config  # noqa: E402
from track_env.env.environment import TrackMaintenanceEnv  # noqa: E402
from track_env.env.observation import (  # noqa: E402
    CAMPAIGN_NONE,
    CAMPAIGN_POSSESSION,
    SEG_LIFT_RESHIM,
    make_action,
)

N_SEG = 8


def tiny_config() -> EnvConfig:
    """Two quarter-year steps per episode, coarse threshold: episodes end within a few steps."""
    cfg = load_env_config("v1")
    return dataclasses.replace(
        cfg, horizon_years=0.5, decision_interval_years=0.25, settlement_threshold_mm=5.0
    )


def factories(n: int, mode: str = "flat") -> list:
    return [
        lambda: TrackMaintenanceEnv(config=tiny_config(), numerics="fast", observation_mode=mode)
        for _ in range(n)
    ]


def random_actions(seed: int, n_envs: int, steps: int) -> list[np.ndarray]:
    """Seeded random actions: campaigns 0–2 (possessions included), every segment choice."""
    rng = np.random.default_rng(seed)
    return [
        np.column_stack([rng.integers(0, 3, n_envs), rng.integers(0, 5, (n_envs, N_SEG))])
        for _ in range(steps)
    ]


def assert_same(a, b, path="$"):
    """Exact (bit-for-bit) equality of nested obs / infos; NaN equals NaN."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), path
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert np.asarray(a).dtype == np.asarray(b).dtype, path
        np.testing.assert_array_equal(a, b, err_msg=path, strict=True)
    elif isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b), path
    else:
        assert type(a) is type(b) and a == b, (path, a, b)


def did_work(info: dict) -> bool:
    """Whether the step's possession did work (``WorkDone.any``: then one more pass)."""
    return (
        info["fasteners_adjusted"] > 0 or info["grout_volume_m3"] > 0 or info["lift_volume_m3"] > 0
    )


def rollout(vec, seed: int, actions: list[np.ndarray]) -> list:
    vec.seed(seed)
    out = [(vec.reset(), [dict(i) for i in vec.reset_infos])]
    for a in actions:
        obs, rewards, dones, infos = vec.step(a)
        out.append((obs, rewards, dones, infos, [dict(i) for i in vec.reset_infos]))
    return out


SEED, ACTIONS_SEED, STEPS = 11, 7, 3
"""The rollout both vector-env tests compare with the reference (three envs, flat)."""


@cache
def reference_rollout(mode: str, seed: int, actions_seed: int, steps: int) -> list:
    """The :class:`DummyVecEnv` rollout of three envs (computed once; tests only read it)."""
    return rollout(DummyVecEnv(factories(3, mode)), seed, random_actions(actions_seed, 3, steps))


# --------------------------------------------------------------------------------------------
# the generator protocol
# --------------------------------------------------------------------------------------------


def test_step_gen_yields_each_pass_request_and_equals_step():
    a, b = (
        TrackMaintenanceEnv(config=tiny_config(), numerics="fast", observation_mode="flat")
        for _ in "ab"
    )
    a.reset(seed=3)
    b.reset(seed=3)
    lift_all = make_action(CAMPAIGN_POSSESSION, [SEG_LIFT_RESHIM] * N_SEG)
    worked = []
    for action in (lift_all, make_action(CAMPAIGN_NONE, n_segments=N_SEG)):
        expected = a.step(action)
        gen, requests = b.step_gen(action), 0
        try:
            model, condition = next(gen)
            while True:
                assert model is b.sim.pass_model  # the env's own pass model, its current state
                requests += 1
                model, condition = gen.send(model.run_pass(condition=condition))
        except StopIteration as stop:
            got = stop.value
        assert_same(got, expected)
        assert requests == len(got[4]["iterations"]) + did_work(got[4])
        worked.append(did_work(got[4]))
    assert worked == [True, False]  # the possession's extra pass is covered
    assert a.steps == b.steps == 2


# --------------------------------------------------------------------------------------------
# the batch runner
# --------------------------------------------------------------------------------------------


class Group:
    """A fake batch group: records the size of each ``run_batch`` call."""

    def __init__(self) -> None:
        self.calls: list[int] = []

    def run_batch(self, models, conditions):
        self.calls.append(len(models))
        return [m.batched_pass(c) for m, c in zip(models, conditions, strict=True)]


class Tagged:
    """A fake pass model: returns its tag and the condition, so order can be checked."""

    def __init__(self, tag: str, group: Group | None = None) -> None:
        self.tag, self.batch_group, self.direct = tag, group, 0

    def run_pass(self, condition=None):
        self.direct += 1
        return self.batched_pass(condition)

    def batched_pass(self, condition):
        return (self.tag, condition)


def test_run_passes_batches_per_group_and_keeps_the_order():
    g1, g2 = Group(), Group()
    models = [Tagged("a", g1), Tagged("b"), Tagged("c", g2), Tagged("d", g1), Tagged("e")]
    requests = [(m, k) for k, m in enumerate(models)]
    assert run_passes(requests) == [(m.tag, k) for k, m in enumerate(models)]
    assert g1.calls == [2] and g2.calls == [1]
    assert [m.direct for m in models] == [0, 1, 0, 0, 1]  # grouped ones only in run_batch
    assert run_passes([]) == []


def test_run_passes_rejects_a_batch_with_the_wrong_count():
    class Short(Group):
        def run_batch(self, models, conditions):
            return super().run_batch(models, conditions)[:-1]

    group = Short()
    with pytest.raises(ValueError, match="returned 1 results for 2 requests"):
        run_passes([(Tagged("a", group), 0), (Tagged("b", group), 1)])


# --------------------------------------------------------------------------------------------
# the vector env
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("mode", "steps"),
    [
        # whole episodes with auto-resets: the slow lane (the fast lane checks one batched
        # call per round and the step generators below)
        pytest.param("flat", 10, marks=pytest.mark.slow),
        pytest.param("dict", 3, marks=pytest.mark.slow),
    ],
)
def test_batched_equals_dummy_vec_env_with_auto_resets(mode, steps):
    actions = random_actions(ACTIONS_SEED, 3, steps)
    batched = rollout(BatchedVecEnv(factories(3, mode)), SEED, actions)
    dummy = reference_rollout(mode, SEED, ACTIONS_SEED, steps)
    assert_same(batched, dummy)
    dones = np.array([step[2] for step in batched[1:]])
    # two steps per episode: every env ended and auto-reset at least once
    assert dones.any(axis=0).all()
    step = batched[int(np.argmax(dones[:, 0])) + 1]
    assert "terminal_observation" in step[3][0] and step[4][0]["passes"] == 0.0


def test_one_batched_call_per_round_covers_every_pass(monkeypatch):
    group = Group()
    direct: list[int] = [0]
    physics = longterm.make_pass_model

    class Grouped:
        batch_group = group

        def __init__(self, system):
            self.inner = physics(system)

        def run_pass(self, speed_kmh=None, condition=None):
            direct[0] += 1  # only the flat reference pass of each env's first reset
            return self.inner.run_pass(speed_kmh, condition=condition)

        def batched_pass(self, condition):
            return self.inner.run_pass(condition=condition)

    actions = random_actions(ACTIONS_SEED, 3, STEPS)
    reference = reference_rollout("flat", SEED, ACTIONS_SEED, STEPS)  # before the patch below
    monkeypatch.setattr(longterm, "make_pass_model", Grouped)
    vec = BatchedVecEnv(factories(3))
    vec.seed(SEED)
    out = [(vec.reset(), [dict(i) for i in vec.reset_infos])]
    assert group.calls == vec.batch_sizes == [3]  # the three first passes: one call
    assert direct[0] == 3
    for a in actions:
        group.calls.clear()
        obs, rewards, dones, infos = vec.step(a)
        out.append((obs, rewards, dones, infos, [dict(i) for i in vec.reset_infos]))
        assert group.calls == vec.batch_sizes  # one run_batch call per round
        assert group.calls[0] == 3 and group.calls == sorted(group.calls, reverse=True)
        # per env: the possession's pass, one per iteration, and the auto-reset's first pass
        passes = [len(i["iterations"]) + did_work(i) + d for i, d in zip(infos, dones, strict=True)]
        assert max(passes) == len(group.calls) and sum(passes) == sum(group.calls)
    assert direct[0] == 3  # every other pass went through run_batch
    assert_same(out, reference)


def test_action_masks_through_sb3_contrib():
    from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported

    vec = BatchedVecEnv.make(2, config=tiny_config(), numerics="fast")
    vec.reset()
    assert is_masking_supported(vec)
    masks = get_action_masks(vec)
    assert masks.shape == (2, 3 + 5 * N_SEG) and masks.dtype == bool
    for k, env in enumerate(vec.envs):
        np.testing.assert_array_equal(masks[k], env.action_masks())
    assert vec.get_attr("n_segments") == [N_SEG, N_SEG]
    vec.set_attr("marker", 5, indices=[1])
    assert vec.get_attr("marker", indices=1) == [5]
    assert vec.env_is_wrapped(DummyVecEnv) == [False, False]


@pytest.mark.slow
def test_maskable_ppo_learns_a_few_steps_on_it():
    from sb3_contrib import MaskablePPO

    vec = BatchedVecEnv.make(2, config=tiny_config(), numerics="fast")
    model = MaskablePPO("MlpPolicy", vec, n_steps=4, batch_size=8, n_epochs=1, seed=0)
    model.learn(total_timesteps=8)
    assert model.num_timesteps == 8


def test_bad_input_is_rejected_and_a_bad_action_moves_no_env():
    import gymnasium as gym

    with pytest.raises(ValueError, match="n_envs = 0; allowed"):
        BatchedVecEnv.make(0)
    with pytest.raises(TypeError, match=r"env_fns\[0\] returned TimeLimit"):
        BatchedVecEnv([lambda: gym.wrappers.TimeLimit(TrackMaintenanceEnv(numerics="fast"), 5)])
    vec = BatchedVecEnv.make(2, config=tiny_config(), numerics="fast")
    with pytest.raises(RuntimeError, match="call reset"):
        vec.step(np.zeros((2, 1 + N_SEG), dtype=int))
    vec.reset()
    states = [env.state for env in vec.envs]
    bad = np.zeros((2, 1 + N_SEG), dtype=int)
    bad[1, 0] = 3
    with pytest.raises(ValueError):
        vec.step(bad)
    assert [env.state for env in vec.envs] == states and [e.steps for e in vec.envs] == [0, 0]
