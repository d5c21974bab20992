"""A line env with a pass memo gives the plain env's episodes bit for bit, and shares passes."""

from __future__ import annotations

import copy

import numpy as np

from tests.env.test_line_env import assert_same as _same
from track_env.env.line import TrackMaintenanceLineEnv
from track_env.physics.pass_cache import PassCache

CONFIG = {
    "n_sites": 2,
    "horizon_years": 1.5,
    "settlement_threshold_mm": 3.0,
    "site_types": {"embankment": {"draws": {"amplitude_mm": {"low": 18.0, "high": 20.0}}}},
}


def _episode(env: TrackMaintenanceLineEnv, seed: int, actions) -> list:
    out = [env.reset(seed=seed)]
    for a in actions:
        out.append(env.step(a))
    return out


def test_cached_episodes_equal_plain_ones_and_a_replay_runs_no_pass():
    rng = np.random.default_rng(4)
    actions = [rng.integers([0, 0, 0], [3, 4, 4]) for _ in range(3)]
    actions[1] = np.array([2, 3, 3])  # a possession with work at every site
    plain = _episode(TrackMaintenanceLineEnv(config=CONFIG, numerics="fast"), 7, actions)
    cache = PassCache()
    cached = _episode(
        TrackMaintenanceLineEnv(config=CONFIG, numerics="fast", pass_cache=cache), 7, actions
    )
    _same(plain, cached)
    misses = cache.misses
    env = TrackMaintenanceLineEnv(config=CONFIG, numerics="fast", pass_cache=cache)
    _same(plain, _episode(env, 7, actions))
    assert cache.misses == misses  # every pass of the replay came from the memo
    # a plan that differs from step 2 on shares the passes before it
    other = [*actions[:2], np.array([0, 0, 0])]
    before = cache.hits
    _same(
        _episode(TrackMaintenanceLineEnv(config=CONFIG, numerics="fast"), 7, other),
        _episode(env, 7, other),
    )
    assert cache.hits > before


def test_a_copied_cached_env_steps_like_the_original():
    cache = PassCache()
    env = TrackMaintenanceLineEnv(config=CONFIG, numerics="fast", pass_cache=cache)
    env.reset(seed=3)
    twin = copy.deepcopy(env)
    assert twin.pass_cache is cache
    a = np.array([2, 1, 3])
    _same(env.step(a), twin.step(a))
