"""The pass memo returns exactly what the wrapped pass model gives, and only for the same pass."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from track_env.io.config_loader import load_config
from track_env.physics import TrackSystem
from track_env.physics.pass_cache import CachedPassModel, PassCache


@pytest.fixture(scope="module")
def system() -> TrackSystem:
    return TrackSystem(load_config("cosine_l10m_a20mm", numerics="fast"))


def _settled(system: TrackSystem, depth: float):
    x = system.layout.spring_x
    centre = 0.5 * sum(system.layout.window)
    s = depth * np.exp(-(((x - centre) / 5.0) ** 2))
    return system.with_condition(settlement=s, shims=np.zeros(len(system.layout.fastener_x)))


def _same(a, b) -> None:
    assert a.indices == b.indices
    for name in a.history:
        np.testing.assert_array_equal(a.history[name], b.history[name])
    for name in a.envelopes:
        np.testing.assert_array_equal(a.envelopes[name], b.envelopes[name])
    np.testing.assert_array_equal(a.final_state, b.final_state)


def test_a_hit_is_the_result_of_a_fresh_pass_and_a_new_condition_misses(system):
    cache = PassCache()
    model = CachedPassModel(system, cache)
    cond = _settled(system, 0.004)
    first = model.run_pass(condition=cond)
    _same(first, system.run_pass(condition=cond))
    again = model.run_pass(condition=_settled(system, 0.004))  # equal values, a new object
    assert again is first and cache.stats() == {"hits": 1, "misses": 1, "entries": 1}
    deeper = model.run_pass(condition=_settled(system, 0.0041))
    assert deeper.indices != first.indices and cache.misses == 2


def test_the_speed_is_part_of_the_key_and_forwarded_as_given(system):
    cache = PassCache()
    model = CachedPassModel(system, cache)
    cond = _settled(system, 0.003)
    slow = model.run_pass(speed_kmh=200.0, condition=cond)
    line = model.run_pass(condition=cond)
    assert cache.misses == 2 and slow.speed_kmh == 200.0
    assert line.speed_kmh == system.config.speed_kmh
    _same(slow, system.run_pass(speed_kmh=200.0, condition=cond))


def test_the_cache_drops_the_least_recently_used_beyond_its_bound(system):
    cache = PassCache(max_entries=2)
    model = CachedPassModel(system, cache)
    conds = [_settled(system, d) for d in (0.001, 0.002, 0.003)]
    model.run_pass(condition=conds[0])
    model.run_pass(condition=conds[1])
    model.run_pass(condition=conds[0])  # now the most recent
    model.run_pass(condition=conds[2])  # drops conds[1]
    assert len(cache) == 2
    model.run_pass(condition=conds[0])
    assert cache.hits == 2
    model.run_pass(condition=conds[1])
    assert cache.misses == 4


def test_copies_share_the_cache_and_pickles_carry_none_of_it(system):
    cache = PassCache(max_entries=7)
    model = CachedPassModel(system, cache)
    model.run_pass(condition=_settled(system, 0.002))
    twin = copy.deepcopy(model)
    assert twin.cache is cache and twin.key == model.key
    moved = pickle.loads(pickle.dumps(model))
    assert len(moved.cache) == 0 and moved.cache.max_entries == 7
    assert moved.layout.spring_x.shape == system.layout.spring_x.shape  # the model's attributes


def test_a_bad_bound_is_refused_naming_it():
    with pytest.raises(ValueError, match="max_entries = 0"):
        PassCache(0)
