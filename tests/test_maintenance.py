"""Interventions: re-shimming toward design with run-off ramps, grouting, ranges."""

from __future__ import annotations

import numpy as np
import pytest
from test_env import make_env

import track_env.env.interventions as work
from track_env.env.interventions import run_off


def test_run_off_ramps_from_the_untouched_fasteners():
    old = np.zeros(12)
    wanted = np.array([0, 0, 9, 9, 9, 9, 9, 9, 9, 9, 0, 0], dtype=float) * 1e-3
    free = wanted > 0
    out = run_off(old, wanted, free, 1e-3)
    np.testing.assert_array_equal(out[~free], old[~free])
    np.testing.assert_allclose(out[2:10] * 1e3, [1, 2, 3, 4, 4, 3, 2, 1])
    # a stretch far from the untouched fasteners gets the full correction
    wide = run_off(np.zeros(40), np.full(40, 5e-3), np.r_[False, np.ones(38, bool), False], 1e-3)
    assert wide[20] == 5e-3


def test_partial_re_shimming_ramps_and_stays_in_range():
    env = make_env()
    env.reset(seed=0, options={"amplitude_mm": 20.0, "wavelength": 20.0, "centre_offset": 0.0})
    action = np.zeros(8, dtype=int)
    action[3] = 1  # one segment in the trough
    env.step(action)
    shims = env.state.shims
    fas = env.sim.config.track.fastener
    seg = env.segments.fastener_segment
    edge = np.flatnonzero(seg == 3)[[0, -1]]
    assert abs(shims[edge[0]] - shims[edge[0] - 1]) <= fas.adjustment_step_mm * 1e-3 + 1e-12
    assert abs(shims[edge[1]] - shims[edge[1] + 1]) <= fas.adjustment_step_mm * 1e-3 + 1e-12
    assert (
        shims.max() <= fas.adjustment_max_mm * 1e-3 and shims.min() >= fas.adjustment_min_mm * 1e-3
    )
    assert shims.max() > 0.0
    # all segments: the whole trough is lifted back toward design within a few mm
    env.reset(seed=0, options={"amplitude_mm": 20.0, "wavelength": 20.0, "centre_offset": 0.0})
    obs, *_ = env.step(np.ones(8, dtype=int))
    assert obs["segments"].reshape(8, 5)[:, 0].max() < 2.0


def test_repeated_re_shimming_of_one_stretch_never_builds_a_step():
    """Issue 8 h: ramping only the change let every round lift the edge one step more."""
    g = 1e-3
    free = np.r_[np.zeros(5, bool), np.ones(10, bool), np.zeros(5, bool)]
    shims = np.zeros(20)
    for _ in range(6):  # the sag keeps growing: every round wants 3 mm more than fitted
        shims = run_off(shims, shims + 3e-3, free, g)
        assert np.all(shims[~free] == 0.0)
        assert np.abs(np.diff(shims)).max() <= g + 1e-12
    assert shims[10] == pytest.approx(5e-3)  # the middle still follows the wanted level
    # an old step is ramped out, not kept, when the stretch is re-shimmed
    stepped = np.where(free, 6e-3, 0.0)
    out = run_off(stepped, stepped, free, g)
    np.testing.assert_allclose(out[4:8] * 1e3, [0, 1, 2, 3])
    # fixed neighbours too far apart for the gradient: the straight line between them
    old = np.r_[np.zeros(5), np.zeros(10), np.full(5, 20e-3)]
    line = run_off(old, np.zeros(20), free, g)
    np.testing.assert_allclose(np.diff(line[4:16]), 20e-3 / 11)


def test_masks_and_work_use_the_same_shim_targets():
    env = make_env()
    env.reset(seed=0, options={"amplitude_mm": 20.0, "wavelength": 20.0, "centre_offset": 0.0})
    action = np.zeros(8, dtype=int)
    action[3] = 1
    env.step(action)  # one segment re-shimmed: its neighbours now meet a ramp
    sim, state, profile, design, seg = env.sim, env.state, env.profile, env.design, env.segments
    can = work.can_adjust(sim, state, profile, design, seg)
    assert can.any() and not can.all()
    for k in range(seg.count):
        chosen = np.arange(seg.count) == k
        _, done = work.adjust_fasteners(sim, state, profile, design, seg, chosen)
        assert (done.fasteners_adjusted > 0) == can[k], k
        assert done.any == can[k]
        assert done.segments_adjusted == ((k,) if can[k] else ())


@pytest.mark.slow
def test_threshold_rule_seed_100001_stays_safe_after_re_shimming():
    """Issue 8 h regression: the tuned threshold rule on evaluation seed 100001.

    Before the fix the change-only run-off let the shims of segment 2 climb 6 mm above its
    untouched neighbour within one fastener spacing; the unloading rate rose from 0.20 to 0.82
    and the episode ended in a safety violation at 2.99 years, five steps after segment 2
    alone was re-shimmed. Now the shim profile never steps by more than the run-off out of
    the fasteners left alone, and the episode runs its 30 years.
    """
    from threadpoolctl import threadpool_limits

    from agents.rules import ThresholdRule

    rule = ThresholdRule(profile_limit_mm=8.0, gap_limit_mm=1.0)  # tuned (README)
    env = make_env(years=30.0)
    unloading = []
    with threadpool_limits(limits=1):  # as agents.evaluate runs episodes
        obs, _ = env.reset(seed=100001)
        step = env.sim.config.track.fastener.adjustment_step_mm * 1e-3
        while True:
            before = env.state.shims.copy()
            action, _ = rule.predict(obs, action_masks=env.action_masks())
            obs, _, terminated, truncated, info = env.step(action)
            unloading.append(info["pass_indices"]["wheel_unloading_rate"])
            moved = env.state.shims != before
            edge = moved[:-1] != moved[1:]  # neighbours of which one moved and one did not
            assert np.all(np.abs(np.diff(env.state.shims))[edge] <= step + 1e-12)
            if terminated or truncated:
                break
    assert not terminated and truncated and info["years"] == pytest.approx(30.0)
    assert max(unloading) < 0.5 * env.env_config.safety.unloading_rate_limit
