"""Observation of the maintenance environment: features, bounds, spaces, building, splitting.

One decision's observation (``Dict``; the flat ``Box`` is the same, concatenated):

* ``segments`` (5 n,), per segment, row-major (:data:`SEGMENT_FEATURES`, name and upper
  bound; lower bound 0): max rail profile deviation from design [mm]; max gap [mm];
  unsupported fraction; least upward adjustment left [mm]; peak subgrade stress of the last
  pass [kPa].
* ``dynamics`` (4,), last pass (:data:`DYNAMIC_FEATURES`, name and bounds): peak wheel–rail
  force [kN]; wheel-unloading rate; peak car-body acceleration [m/s²]; ride index =
  acceleration / comfort limit.
* ``time`` (2,): elapsed and remaining fraction of the horizon.

Values are clipped to the bounds and stored as float32. The action codes per segment
(:data:`NOTHING`, :data:`ADJUST`, :data:`GROUT`, :data:`BOTH`) live here too, so rules and
policies can read observations and write actions without importing the environment class.
This module imports numpy (and gymnasium only in :func:`observation_space`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "ADJUST",
    "BOTH",
    "DYNAMIC_FEATURES",
    "GROUT",
    "NOTHING",
    "N_TIME",
    "SEGMENT_FEATURES",
    "build_observation",
    "observation_space",
    "segment_features",
    "split_observation",
]

NOTHING, ADJUST, GROUT, BOTH = 0, 1, 2, 3
"""Choices per segment: nothing, adjust fasteners (re-shim), grout the gap, both."""

SEGMENT_FEATURES = (
    ("profile_deviation_mm", 100.0),
    ("gap_depth_mm", 100.0),
    ("unsupported_fraction", 1.0),
    ("remaining_adjustment_mm", 50.0),
    ("peak_subgrade_stress_kPa", 2000.0),
)
"""Per-segment features: (name with unit, upper bound); every lower bound is 0."""

DYNAMIC_FEATURES = (
    ("wheel_rail_force_max_kN", 0.0, 1000.0),
    ("wheel_unloading_rate", -1.0, 1.0),
    ("carbody_acceleration_max_ms2", 0.0, 50.0),
    ("ride_index", 0.0, 50.0),
)
"""Features of the last pass: (name with unit, lower bound, upper bound)."""

N_TIME = 2
"""Time features: elapsed and remaining fraction of the horizon."""

N_SEGMENT_FEATURES = len(SEGMENT_FEATURES)
N_DYNAMICS = len(DYNAMIC_FEATURES)


def bounds(n_segments: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(low, high) float32 bounds of each part of the ``Dict`` observation."""
    seg_hi = np.tile(np.array([b for _, b in SEGMENT_FEATURES], np.float32), n_segments)
    dyn_lo = np.array([lo for _, lo, _ in DYNAMIC_FEATURES], np.float32)
    dyn_hi = np.array([hi for _, _, hi in DYNAMIC_FEATURES], np.float32)
    return {
        "segments": (np.zeros_like(seg_hi), seg_hi),
        "dynamics": (dyn_lo, dyn_hi),
        "time": (np.zeros(N_TIME, np.float32), np.ones(N_TIME, np.float32)),
    }


def observation_space(n_segments: int, mode: str) -> Any:
    """The Gymnasium space: ``Dict`` (``mode="dict"``) or the flat float32 ``Box``."""
    from gymnasium import spaces  # noqa: PLC0415 (rules read observations without gymnasium)

    b = bounds(n_segments)
    if mode == "dict":
        return spaces.Dict({k: spaces.Box(lo, hi, dtype=np.float32) for k, (lo, hi) in b.items()})
    lo = np.concatenate([b[k][0] for k in ("segments", "dynamics", "time")])
    hi = np.concatenate([b[k][1] for k in ("segments", "dynamics", "time")])
    return spaces.Box(lo, hi, dtype=np.float32)


def segment_features(
    deviation_mm: np.ndarray,
    gap_mm: np.ndarray,
    remaining_mm: np.ndarray,
    stress_kpa: np.ndarray,
    fastener_segment: np.ndarray,
    spring_segment: np.ndarray,
    n_segments: int,
) -> np.ndarray:
    """Per-segment features ``(n_segments, 5)`` from per-fastener and per-spring values.

    Args:
        deviation_mm: |static rail − design| per fastener [mm].
        gap_mm: static gap per spring [mm].
        remaining_mm: upward shim range left per fastener [mm].
        stress_kpa: peak subgrade stress of the last pass per spring [kPa].
        fastener_segment: segment index of each fastener (−1: outside).
        spring_segment: segment index of each spring (−1: outside).
        n_segments: number of segments.
    """
    out = np.zeros((n_segments, N_SEGMENT_FEATURES))
    for k in range(n_segments):
        f = fastener_segment == k
        s = spring_segment == k
        out[k] = (
            deviation_mm[f].max(initial=0.0),
            gap_mm[s].max(initial=0.0),
            float(np.mean(gap_mm[s] > 0.0)) if np.any(s) else 0.0,
            remaining_mm[f].min(initial=remaining_mm.max()),
            stress_kpa[s].max(initial=0.0),
        )
    return out


def build_observation(
    segments: np.ndarray,
    indices: Mapping[str, float],
    comfort_acceleration: float,
    elapsed_fraction: float,
    mode: str,
) -> dict[str, np.ndarray] | np.ndarray:
    """The observation from segment features and the last pass's indices, clipped, float32.

    Args:
        segments: ``(n_segments, 5)`` from :func:`segment_features`.
        indices: the last pass's indices (``wheel_rail_force_max_kN`` …).
        comfort_acceleration: the car-body acceleration of ride index 1 [m/s²].
        elapsed_fraction: elapsed fraction of the horizon (capped at 1).
        mode: ``"dict"`` or ``"flat"``.
    """
    acc = indices["carbody_acceleration_max_ms2"]
    frac = min(elapsed_fraction, 1.0)
    raw = {
        "segments": np.asarray(segments).ravel(),
        "dynamics": np.array(
            [
                indices["wheel_rail_force_max_kN"],
                indices["wheel_unloading_rate"],
                acc,
                acc / comfort_acceleration,
            ]
        ),
        "time": np.array([frac, 1.0 - frac]),
    }
    b = bounds(len(raw["segments"]) // N_SEGMENT_FEATURES)
    obs = {k: np.clip(v, *b[k]).astype(np.float32) for k, v in raw.items()}
    if mode == "flat":
        return np.concatenate([obs["segments"], obs["dynamics"], obs["time"]])
    return obs


def split_observation(
    observation: Mapping[str, Any] | np.ndarray, n_segments: int | None = None
) -> dict[str, np.ndarray]:
    """The observation as the env's ``Dict`` (``segments``, ``dynamics``, ``time``).

    Args:
        observation: a ``Dict`` observation (returned as arrays, unchanged), or a flat one:
            ``[segments (5 n, row-major), dynamics (4), time (2)]`` along the last axis, with
            any leading (batch) dimensions.
        n_segments: number of segments; inferred from the flat length when ``None``.

    Returns:
        ``{"segments": (..., 5 n), "dynamics": (..., 4), "time": (..., 2)}``.

    Raises:
        ValueError: if the flat length does not fit ``n_segments`` (or any segment count).
    """
    if isinstance(observation, Mapping):
        return {k: np.asarray(observation[k]) for k in ("segments", "dynamics", "time")}
    flat = np.asarray(observation)
    size = flat.shape[-1] if flat.ndim else 0
    tail = N_DYNAMICS + N_TIME
    if n_segments is None:
        n_segments, rest = divmod(size - tail, N_SEGMENT_FEATURES)
        if rest or n_segments < 1:
            raise ValueError(
                f"a flat observation of length {size} is not {N_SEGMENT_FEATURES} n + {tail}"
            )
    n_seg = N_SEGMENT_FEATURES * n_segments
    if size != n_seg + tail:
        raise ValueError(
            f"a flat observation of length {size} does not fit {n_segments} segments "
            f"({N_SEGMENT_FEATURES} × {n_segments} + {tail} = {n_seg + tail})"
        )
    return {
        "segments": flat[..., :n_seg],
        "dynamics": flat[..., n_seg : n_seg + N_DYNAMICS],
        "time": flat[..., n_seg + N_DYNAMICS :],
    }
