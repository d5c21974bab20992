"""Hand-written maintenance rules with Stable-Baselines3's ``predict`` interface.

Every rule is a small frozen dataclass with
``predict(observation, state=None, episode_start=None, deterministic=True, action_masks=None)
-> (action, state)``, the signature of SB3's (and sb3-contrib's ``MaskablePPO``) policies, so
rules and learned policies are evaluated by the same code (:mod:`agents.evaluate`; the
protocol is :class:`agents.policy.Policy`). A rule reads the environment's observation in any
of its forms:

* the ``Dict`` observation (``observation_mode="dict"``);
* the flat ``Box`` observation (``observation_mode="flat"``): per segment 5 values,
  row-major, then 4 dynamics, then 2 time values
  (:func:`track_env.env.observation.split_observation`, re-exported here);
* either of them batched, as a ``VecEnv`` gives them (a leading batch dimension).

It returns an action of shape ``(n_segments,)``, or ``(batch, n_segments)`` for a batch.
Choices per segment: 0 nothing, 1 adjust fasteners, 2 grout, 3 both
(:mod:`track_env.env.observation`: ``NOTHING``, ``ADJUST``, ``GROUT``, ``BOTH``).

When ``action_masks`` (``env.action_masks()``, flattened ``n_segments × 4``; batched
``(batch, n_segments × 4)``) is given, a masked choice is replaced by the nearest valid one
(:func:`apply_action_masks`): 3 → 1, else 2, else 0; 1 or 2 → 0. A rule then never asks for
work the environment would skip.

Rules:

* :class:`DoNothing`: no maintenance at all (the paper's baseline).
* :class:`ThresholdRule`: the kind of rule maintenance standards prescribe: re-shim where the
  rail profile deviation exceeds a limit (and adjustment range is left), grout where the gap
  exceeds a limit, both where both.
* :class:`PeriodicRule`: every ``period_years`` the threshold rule's work with low limits,
  nothing in between (stateful: pass the returned ``state`` back in, as SB3's
  ``evaluate_policy`` does).

:func:`agents.tuning.tune_rule` picks a rule's parameters by a grid search over training seeds
only (:mod:`agents.seeds`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from track_env.env.observation import (
    ADJUST,
    DYNAMIC_FEATURES,
    GROUT,
    N_TIME,
    NOTHING,
    SEGMENT_FEATURES,
    split_observation,
)

__all__ = [
    "RULES",
    "DoNothing",
    "PeriodicRule",
    "Rule",
    "ThresholdRule",
    "apply_action_masks",
    "make_rule",
    "split_observation",
]

N_SEGMENT_FEATURES = len(SEGMENT_FEATURES)
N_DYNAMICS = len(DYNAMIC_FEATURES)
_FEATURE = {name: k for k, (name, _) in enumerate(SEGMENT_FEATURES)}
DEVIATION = _FEATURE["profile_deviation_mm"]
GAP = _FEATURE["gap_depth_mm"]
REMAINING = _FEATURE["remaining_adjustment_mm"]


# --------------------------------------------------------------------------------------------
# Observations and masks
# --------------------------------------------------------------------------------------------


def _batched(
    observation: Mapping[str, Any] | np.ndarray, n_segments: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """(segments (B, n, 5), dynamics (B, 4), time (B, 2), whether the input was batched)."""
    obs = split_observation(observation, n_segments)
    seg = obs["segments"]
    batched = seg.ndim == 2
    if seg.ndim not in (1, 2):
        raise ValueError(f"segments of shape {seg.shape}: expected (5 n,) or (batch, 5 n)")
    seg = seg.reshape(seg.shape[0] if batched else 1, -1, N_SEGMENT_FEATURES)
    dyn = obs["dynamics"].reshape(seg.shape[0], N_DYNAMICS)
    time = obs["time"].reshape(seg.shape[0], N_TIME)
    return seg.astype(np.float64), dyn.astype(np.float64), time.astype(np.float64), batched


def apply_action_masks(actions: np.ndarray, action_masks: np.ndarray) -> np.ndarray:
    """Replace every masked choice by the nearest valid one.

    A masked 3 (both) becomes 1 (adjust) if that is valid, else 2 (grout) if that is valid,
    else 0; a masked 1 or 2 becomes 0. Choice 0 is always kept.

    Args:
        actions: ``(n,)`` or ``(batch, n)`` choices in 0…3.
        action_masks: valid choices, ``n × 4`` (or ``batch × n × 4``) booleans in any shape
            with that many elements, segment-major as ``env.action_masks()`` gives them.

    Returns:
        The actions (a new int64 array of the same shape), all valid under the masks.
    """
    act = np.asarray(actions, dtype=np.int64)
    masks = np.asarray(action_masks, dtype=bool).reshape(*act.shape, 4)
    out = act.copy()
    valid = np.take_along_axis(masks, out[..., None], axis=-1)[..., 0]
    both = (out == 3) & ~valid
    out = np.where(both, np.where(masks[..., 1], 1, np.where(masks[..., 2], 2, NOTHING)), out)
    valid = np.take_along_axis(masks, out[..., None], axis=-1)[..., 0]
    return np.where(valid, out, NOTHING).astype(np.int64)


def _threshold_actions(
    segments: np.ndarray, profile_limit_mm: float, gap_limit_mm: float
) -> np.ndarray:
    """Choices (B, n) of the threshold rule on segment features (B, n, 5)."""
    adjust = (segments[..., DEVIATION] > profile_limit_mm) & (segments[..., REMAINING] > 0.0)
    grout = segments[..., GAP] > gap_limit_mm
    return adjust * ADJUST + grout * GROUT  # both → 3


def _check_limit(name: str, value: float) -> None:
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{name} = {value!r}: must be a finite number ≥ 0")


# --------------------------------------------------------------------------------------------
# Rules
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Rule:
    """Base class of the rules: SB3's ``predict`` on top of :meth:`decide`."""

    name: ClassVar[str] = "rule"

    def params(self) -> dict[str, Any]:
        """The rule's parameters (its dataclass fields)."""
        return dataclasses.asdict(self)

    def decide(
        self,
        segments: np.ndarray,
        dynamics: np.ndarray,
        time: np.ndarray,
        state: Any,
        episode_start: np.ndarray | None,
    ) -> tuple[np.ndarray, Any]:
        """Choices for a batch.

        Args:
            segments: ``(B, n, 5)`` segment features (see the env's observation space).
            dynamics: ``(B, 4)`` dynamics of the last pass.
            time: ``(B, 2)`` elapsed and remaining fraction of the horizon.
            state: the state returned by the previous call, or ``None``.
            episode_start: ``(B,)`` booleans, true where an episode starts, or ``None``.

        Returns:
            ``(B, n)`` choices in 0…3, and the new state.
        """
        raise NotImplementedError

    def predict(
        self,
        observation: Mapping[str, Any] | np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        """The rule's action, with SB3's ``predict`` signature.

        Args:
            observation: a ``Dict`` or flat observation, optionally batched.
            state: what the previous call returned (stateful rules); ``None`` at the start.
            episode_start: booleans per batch entry (``VecEnv`` ``dones``), or ``None``.
            deterministic: ignored (rules are deterministic).
            action_masks: ``env.action_masks()`` (batched: one row per entry), or ``None``.

        Returns:
            ``(action, state)``: action ``(n_segments,)`` or ``(batch, n_segments)`` int64.
        """
        del deterministic
        seg, dyn, time, batched = _batched(observation)
        start = None
        if episode_start is not None:
            start = np.asarray(episode_start, dtype=bool).reshape(seg.shape[0])
        actions, state = self.decide(seg, dyn, time, state, start)
        actions = np.asarray(actions, dtype=np.int64).reshape(seg.shape[0], seg.shape[1])
        if action_masks is not None:
            actions = apply_action_masks(actions, action_masks)
        return (actions if batched else actions[0]), state


@dataclass(frozen=True)
class DoNothing(Rule):
    """No maintenance: the paper's baseline (the settlement runs its course)."""

    name: ClassVar[str] = "do_nothing"

    def decide(self, segments, dynamics, time, state, episode_start):  # noqa: D102
        return np.zeros(segments.shape[:2], dtype=np.int64), state


@dataclass(frozen=True)
class ThresholdRule(Rule):
    """Intervene where a measured quantity exceeds its limit, at every decision.

    Adjust the fasteners of a segment whose rail profile deviation from the design level
    exceeds ``profile_limit_mm`` and that has adjustment range left (least upward range
    > 0); grout a segment whose gap exceeds ``gap_limit_mm``; both where both. The defaults
    are assumptions [A] of the order of Chinese high-speed maintenance limits (a few mm of
    vertical profile), not values of a cited standard.

    Args:
        profile_limit_mm: rail profile deviation above which to re-shim [mm].
        gap_limit_mm: gap depth above which to grout [mm].
    """

    name: ClassVar[str] = "threshold"
    profile_limit_mm: float = 4.0
    gap_limit_mm: float = 2.0

    def __post_init__(self) -> None:
        _check_limit("profile_limit_mm", self.profile_limit_mm)
        _check_limit("gap_limit_mm", self.gap_limit_mm)

    def decide(self, segments, dynamics, time, state, episode_start):  # noqa: D102
        return _threshold_actions(segments, self.profile_limit_mm, self.gap_limit_mm), state


@dataclass(frozen=True)
class PeriodicRule(Rule):
    """Every ``period_years`` a maintenance campaign, nothing in between.

    A campaign is the threshold rule's work with low limits (by default anything above
    1 mm of profile deviation or 0.5 mm of gap). It runs at the first decision at or after
    each multiple of the period (0, k, 2k, … years), time = elapsed fraction × horizon.

    The rule is stateful: ``state`` holds the last campaign's period index per batch entry
    (a ``(B,)`` array; ``None`` or ``episode_start`` start afresh). Pass the returned state
    back in at the next call; calling with ``state=None`` every time runs a campaign at every
    decision.

    Args:
        period_years: years between campaigns.
        horizon_years: the environment's horizon (``EnvConfig.horizon_years``): converts the
            observed time fraction into years.
        profile_limit_mm: deviation above which a campaign re-shims [mm].
        gap_limit_mm: gap above which a campaign grouts [mm].
    """

    name: ClassVar[str] = "periodic"
    period_years: float = 5.0
    horizon_years: float = 30.0
    profile_limit_mm: float = 1.0
    gap_limit_mm: float = 0.5
    _eps: ClassVar[float] = 1e-6  # float32 time fraction: a boundary reached counts as reached

    def __post_init__(self) -> None:
        for name in ("period_years", "horizon_years"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
        _check_limit("profile_limit_mm", self.profile_limit_mm)
        _check_limit("gap_limit_mm", self.gap_limit_mm)

    def decide(self, segments, dynamics, time, state, episode_start):  # noqa: D102
        batch = segments.shape[0]
        years = time[:, 0] * self.horizon_years
        period = np.floor(years / self.period_years + self._eps)
        last = np.full(batch, -1.0) if state is None else np.array(state, dtype=np.float64)
        last = last.reshape(batch)
        if episode_start is not None:
            last[episode_start] = -1.0
        due = period > last
        actions = _threshold_actions(segments, self.profile_limit_mm, self.gap_limit_mm)
        actions = np.where(due[:, None], actions, NOTHING)
        return actions, np.where(due, period, last)


RULES: dict[str, type[Rule]] = {
    DoNothing.name: DoNothing,
    ThresholdRule.name: ThresholdRule,
    PeriodicRule.name: PeriodicRule,
}
"""Rule classes by name."""


def make_rule(kind: str, horizon_years: float | None = None, **params: float) -> Rule:
    """A rule by name with the given parameters (defaults for the rest).

    Args:
        kind: a key of :data:`RULES`.
        horizon_years: the environment's horizon; used by (and required for) ``periodic``
            unless ``params`` has it.
        **params: the rule's parameters.

    Raises:
        ValueError: for an unknown name or parameter.
    """
    return build_rule(RULES, kind, horizon_years, params)


def build_rule(
    registry: Mapping[str, type],
    kind: str,
    horizon_years: float | None,
    params: dict[str, Any],
    family: str = "rule",
) -> Any:
    """``registry[kind](**params)``, with the horizon filled in and every name checked.

    Shared by the v0 rules and the v1 rules (:func:`agents.rules_v1.make_rule_v1`).

    Raises:
        ValueError: for an unknown name or parameter, or a missing horizon.
    """
    if kind not in registry:
        raise ValueError(f"unknown {family} {kind!r}; known: {', '.join(registry)}")
    cls = registry[kind]
    names = {f.name for f in dataclasses.fields(cls)}
    if "horizon_years" in names and "horizon_years" not in params:
        if horizon_years is None:
            raise ValueError(f"rule {kind!r} needs horizon_years")
        params["horizon_years"] = float(horizon_years)
    unknown = set(params) - names
    if unknown:
        raise ValueError(
            f"rule {kind!r} has no parameter(s) {sorted(unknown)}; it has {sorted(names)}"
        )
    return cls(**params)
