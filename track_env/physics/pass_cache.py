"""A memo of vehicle passes: the same pass on the same track condition is run once.

A vehicle pass is a pure function of the pass model (vehicle, track, grid, numerics), the
speed and the track condition (settlement and shims). Studies that run many plans on one
seeded episode (tuning rules, a hindsight search) meet the same passes again and again: every
plan shares the episode up to its first different decision, and on a line of sites a changed
decision at one site leaves the passes of the others unchanged. :class:`CachedPassModel`
wraps a pass model and looks each pass up in a :class:`PassCache` first, keyed by a digest of
the model (its pickled bytes, taken once when wrapped), the speed as given and the exact bytes
of the condition's arrays, so a hit returns the very result a fresh run gives (the results
are bit for bit those of the wrapped model; ``tests/physics/test_pass_cache.py``).

The cache is bounded (least recently used results are dropped first) and is shared, not
copied: a deep copy of a wrapped model shares its cache, a pickled one gets an empty cache of
the same size (a memo of a pure function is safe to share and need not travel).
"""

from __future__ import annotations

import hashlib
import pickle
from collections import OrderedDict
from typing import Any

import numpy as np

from track_env.physics.condition import TrackCondition
from track_env.physics.pass_result import PassResult

__all__ = ["CachedPassModel", "PassCache", "condition_digest", "model_digest"]


def condition_digest(condition: TrackCondition) -> bytes:
    """A digest of a condition's exact values (settlement and shims, with their shapes)."""
    h = hashlib.blake2b(digest_size=20)
    for a in (condition.settlement, condition.shims):
        arr = np.ascontiguousarray(a)
        h.update(repr((arr.shape, arr.dtype.str)).encode())
        h.update(arr.tobytes())
    return h.digest()


def model_digest(model: Any) -> bytes:
    """A digest of a pass model's pickled bytes (its identity as far as passes go)."""
    return hashlib.blake2b(pickle.dumps(model, protocol=5), digest_size=20).digest()


class PassCache:
    """A bounded memo of pass results, least recently used dropped first.

    Args:
        max_entries: results kept (a physics pass on the default grids is ≈ 0.1 MB).

    Raises:
        ValueError: ``max_entries`` < 1.
    """

    def __init__(self, max_entries: int = 16384) -> None:
        if int(max_entries) < 1:
            raise ValueError(f"max_entries = {max_entries!r}: allowed ≥ 1")
        self.max_entries = int(max_entries)
        self._results: OrderedDict[tuple[Any, ...], PassResult] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._results)

    def lookup(self, key: tuple[Any, ...]) -> PassResult | None:
        """The result stored under ``key`` (now the most recently used), or ``None``."""
        result = self._results.get(key)
        if result is None:
            self.misses += 1
            return None
        self._results.move_to_end(key)
        self.hits += 1
        return result

    def store(self, key: tuple[Any, ...], result: PassResult) -> None:
        """Keep ``result`` under ``key``, dropping the least recently used beyond the bound."""
        self._results[key] = result
        self._results.move_to_end(key)
        while len(self._results) > self.max_entries:
            self._results.popitem(last=False)

    def stats(self) -> dict[str, int]:
        """Hits, misses and results held."""
        return {"hits": self.hits, "misses": self.misses, "entries": len(self._results)}

    def __deepcopy__(self, memo: dict[int, Any]) -> PassCache:
        return self  # a memo of a pure function: copies share it

    def __getstate__(self) -> dict[str, Any]:
        return {"max_entries": self.max_entries}  # the results do not travel

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["max_entries"])


class CachedPassModel:
    """A pass model whose passes are looked up in a :class:`PassCache` before they are run.

    Args:
        model: the pass model wrapped (the physics ``TrackSystem`` or a plug-in).
        cache: the memo, shared by any number of wrapped models.

    Every other attribute is the wrapped model's. The arguments of :meth:`run_pass` are
    forwarded exactly as given (``speed_kmh=None`` stays the scenario's speed), so a miss runs
    the very call an unwrapped model would.
    """

    def __init__(self, model: Any, cache: PassCache) -> None:
        self.model = model
        self.cache = cache
        self.key = model_digest(model)

    def run_pass(
        self, speed_kmh: float | None = None, condition: TrackCondition | None = None
    ) -> PassResult:
        """The pass on ``condition`` at ``speed_kmh``: from the cache, else run and stored."""
        if condition is None:  # the model's own initial condition: not memoised
            return self.model.run_pass(speed_kmh=speed_kmh)
        speed = None if speed_kmh is None else float(speed_kmh)
        key = (self.key, speed, condition_digest(condition))
        result = self.cache.lookup(key)
        if result is None:
            if speed_kmh is None:
                result = self.model.run_pass(condition=condition)
            else:
                result = self.model.run_pass(speed_kmh=speed_kmh, condition=condition)
            self.cache.store(key, result)
        return result

    def __getattr__(self, name: str) -> Any:
        # not set yet (unpickling), or a protocol hook (copy, pickle): never the model's
        if name in ("model", "cache", "key") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.model, name)
