"""The episode runner: one policy, one seeded episode, one :class:`EpisodeResult`.

An episode is a :class:`Task` (label, policy spec, seed, env factory, reset options); it runs
anywhere (this process, a worker process, a Ray task) because everything in it is picklable
and the policy is built inside the worker:

* a :class:`RuleSpec` (a rule by name and parameters, built with the env's horizon);
* a model path string (a saved PPO / MaskablePPO, loaded once per process:
  :func:`agents.policy.load_policy`); the env's observation mode follows the model's;
* any picklable object with SB3's ``predict`` (:class:`agents.policy.Policy`).

Policies whose ``predict`` takes ``action_masks`` get ``env.action_masks()`` at every step.
Every policy acts deterministically and each episode gets a fresh env, so results do not
depend on where or in which order episodes ran.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from agents.policy import SavedPolicy, load_policy
from agents.rules import DEVIATION, GAP, RULES, PeriodicRule, Rule, apply_action_masks, make_rule
from agents.rules import split_observation as _split
from track_env.env.config import EnvConfig

__all__ = [
    "METRICS",
    "EnvFactory",
    "EpisodeResult",
    "RuleSpec",
    "Task",
    "load_model_cached",
    "normalise_spec",
    "run_task",
]

METRICS: dict[str, str] = {
    "return": "return",
    "maintenance_cost": "maintenance cost",
    "ride_quality_cost": "ride-quality cost",
    "safety_cost": "safety cost",
    "total_cost": "total cost",
    "safety_violations": "safety violations",
    "interventions": "interventions",
    "possessions": "possessions",
    "invalid_actions": "invalid actions",
    "steps": "steps",
    "years": "years",
}
"""Metrics of an episode (key: label). Costs are in the env config's cost unit, an assumed
monetary unit (:class:`~track_env.env.config.CostParams`); the return is −cost × the env's
``reward_scale`` (dimensionless)."""

_TRACES = (
    "years_before",
    "years_after",
    "actions",
    "applied",
    "deviation_mm",
    "gap_mm",
    "rewards",
    "cost_maintenance",
    "cost_ride_quality",
    "cost_safety",
)


@dataclass(frozen=True)
class EnvFactory:
    """A picklable recipe of the maintenance environment.

    ``env_factory(observation_mode)`` is the contract the runner relies on: any picklable
    callable taking ``observation_mode`` (``"dict"`` or ``"flat"``) works.

    Args:
        config: ``configs/env`` name, path or an :class:`~track_env.env.config.EnvConfig`.
        numerics: physics fidelity preset (``fast`` or ``full``).
        horizon_years: replaces the config's horizon when given [year].
    """

    config: str | EnvConfig = "default"
    numerics: str = "fast"
    horizon_years: float | None = None

    def env_config(self) -> EnvConfig:
        """The resolved environment config."""
        from track_env.env.config import load_env_config  # noqa: PLC0415

        cfg = self.config if isinstance(self.config, EnvConfig) else load_env_config(self.config)
        if self.horizon_years is not None:
            cfg = dataclasses.replace(cfg, horizon_years=float(self.horizon_years))
        return cfg

    def __call__(self, observation_mode: str = "dict") -> Any:
        """A new :class:`~track_env.env.TrackMaintenanceEnv`."""
        from track_env.env import TrackMaintenanceEnv  # noqa: PLC0415

        return TrackMaintenanceEnv(
            config=self.env_config(), numerics=self.numerics, observation_mode=observation_mode
        )


@dataclass(frozen=True)
class RuleSpec:
    """A rule by name and parameters, built in the worker with the env's horizon.

    Args:
        kind: a key of :data:`agents.rules.RULES`.
        params: the rule's parameters (defaults for the rest).
    """

    kind: str
    params: Mapping[str, float] = field(default_factory=dict)

    def build(self, horizon_years: float) -> Rule:
        """The rule, with ``horizon_years`` for rules that need it."""
        return make_rule(self.kind, horizon_years=horizon_years, **dict(self.params))


@dataclass
class EpisodeResult:
    """One episode of one policy.

    Attributes:
        policy: the policy's label.
        seed: the reset seed.
        metrics: see :data:`METRICS`.
        draws: the episode's initial condition (``info["draws"]``).
        years_before: ``(steps,)`` service years at each decision.
        years_after: ``(steps,)`` service years after each step.
        actions: ``(steps, n)`` choices as the policy returned them.
        applied: ``(steps, n)`` choices after the env's masks (what was done).
        deviation_mm: ``(steps, n)`` observed profile deviation at each decision [mm].
        gap_mm: ``(steps, n)`` observed gap at each decision [mm].
        rewards: ``(steps,)``.
        cost_maintenance: ``(steps,)`` [cost unit].
        cost_ride_quality: ``(steps,)`` [cost unit].
        cost_safety: ``(steps,)`` [cost unit]; non-zero on the step that ended the episode
            for safety (a termination).
    """

    policy: str
    seed: int
    metrics: dict[str, float]
    draws: dict[str, Any]
    years_before: np.ndarray
    years_after: np.ndarray
    actions: np.ndarray
    applied: np.ndarray
    deviation_mm: np.ndarray
    gap_mm: np.ndarray
    rewards: np.ndarray
    cost_maintenance: np.ndarray
    cost_ride_quality: np.ndarray
    cost_safety: np.ndarray

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready mapping (arrays as lists)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


@dataclass(frozen=True)
class Task:
    """One episode to run: a policy (spec) on one seed."""

    label: str
    spec: Any
    seed: int
    env_factory: Callable[..., Any]
    options: Mapping[str, Any] | None = None


_MODELS: dict[tuple[str, float], SavedPolicy] = {}
"""Models loaded in this process, by (path, modification time)."""


def load_model_cached(path: str) -> SavedPolicy:
    """A saved model (:func:`agents.policy.load_policy`), loaded once per process and file version.

    Torch runs on one thread: one process per core, and results independent of threads.
    """
    key = (path, os.path.getmtime(path))
    if key not in _MODELS:
        import torch  # noqa: PLC0415

        torch.set_num_threads(1)  # one process per core; also keeps results thread-independent
        _MODELS[key] = load_policy(path)
    return _MODELS[key]


def _is_model_path(spec: Any) -> bool:
    if isinstance(spec, Path):
        return True
    return isinstance(spec, str) and spec not in RULES and (spec.endswith(".zip") or "/" in spec)


def normalise_spec(spec: Any) -> Any:
    """A policy spec as tasks carry it: rule names → RuleSpec, model paths → absolute strings.

    Absolute paths because a Ray worker's working directory differs; a bad rule or parameter
    fails here, not in a worker.

    Raises:
        FileNotFoundError: a model path that does not exist.
        ValueError: a string that is neither a rule nor a model path.
        TypeError: an object without ``predict``.
    """
    if isinstance(spec, str) and spec in RULES:
        return RuleSpec(spec)
    if isinstance(spec, RuleSpec):
        spec.build(horizon_years=1.0)
        return spec
    if _is_model_path(spec):
        path = Path(spec).expanduser().resolve()
        if not path.is_file():
            raise FileNotFoundError(f"no saved model {spec}")
        return str(path)
    if isinstance(spec, str):
        raise ValueError(f"policy {spec!r}: not a rule ({', '.join(RULES)}) nor a model .zip")
    if not callable(getattr(spec, "predict", None)):
        raise TypeError(f"policy {spec!r} has no predict()")
    return spec


def _accepts_masks(policy: Any) -> bool:
    try:
        return "action_masks" in inspect.signature(policy.predict).parameters
    except (TypeError, ValueError):
        return False


def _resolve(spec: Any, env_factory: Callable[..., Any]) -> tuple[Any, Any]:
    """(policy, env) for one episode."""
    if isinstance(spec, str):
        policy = load_model_cached(spec)
        return policy, env_factory(observation_mode=policy.observation_mode)
    env = env_factory(observation_mode="dict")
    horizon = env.unwrapped.env_config.horizon_years
    if isinstance(spec, RuleSpec):
        return spec.build(horizon), env
    if isinstance(spec, PeriodicRule) and not math.isclose(spec.horizon_years, horizon):
        raise ValueError(
            f"{spec!r}: horizon_years {spec.horizon_years:g} ≠ the env's {horizon:g} "
            "(use RuleSpec('periodic', ...) or the rule's name to take the env's)"
        )
    return spec, env


def run_task(task: Task) -> EpisodeResult:
    """Run one episode (in a worker process, a Ray task or in-process).

    BLAS runs on one thread: results must not depend on how many threads a process's BLAS
    uses (Ray workers default to one; a plain process to all cores), and the matrices of
    the static solver are too small to gain from threads anyway.
    """
    with threadpool_limits(limits=1):
        return _run_episode(task)


def _record_decision(rows: dict[str, list[Any]], obs: Any, action: np.ndarray, masks: Any) -> None:
    seg = _split(obs)["segments"].reshape(action.size, -1)
    rows["deviation_mm"].append(seg[:, DEVIATION].astype(np.float64))
    rows["gap_mm"].append(seg[:, GAP].astype(np.float64))
    rows["actions"].append(action)
    rows["applied"].append(apply_action_masks(action, masks))


def _run_episode(task: Task) -> EpisodeResult:
    policy, env = _resolve(task.spec, task.env_factory)
    masks_ok = _accepts_masks(policy)
    obs, info = env.reset(
        seed=task.seed, options=None if task.options is None else dict(task.options)
    )
    draws = dict(info.get("draws", {}))
    state, start = None, np.ones(1, dtype=bool)
    rows: dict[str, list[Any]] = {k: [] for k in _TRACES}
    totals = dict.fromkeys(METRICS, 0.0)
    years = float(info["years"])
    terminated = False
    while True:
        masks = env.unwrapped.action_masks()
        kwargs = {"action_masks": masks} if masks_ok else {}
        action, state = policy.predict(
            obs, state=state, episode_start=start, deterministic=True, **kwargs
        )
        start = np.zeros(1, dtype=bool)
        action = np.asarray(action, dtype=np.int64).reshape(-1)
        _record_decision(rows, obs, action, masks)
        rows["years_before"].append(years)
        obs, reward, terminated, truncated, info = env.step(action)
        years = float(info["years"])
        rows["years_after"].append(years)
        rows["rewards"].append(float(reward))
        for k in ("cost_maintenance", "cost_ride_quality", "cost_safety"):
            rows[k].append(float(info[k]))
        totals["interventions"] += info["segments_adjusted"] + info["segments_grouted"]
        totals["possessions"] += float(info["cost_possession"] > 0.0)
        totals["invalid_actions"] += info["invalid_actions"]
        totals["steps"] += 1
        if terminated or truncated:
            break
    env.close()
    totals["maintenance_cost"] = math.fsum(rows["cost_maintenance"])
    totals["ride_quality_cost"] = math.fsum(rows["cost_ride_quality"])
    totals["safety_cost"] = math.fsum(rows["cost_safety"])
    totals["total_cost"] = (
        totals["maintenance_cost"] + totals["ride_quality_cost"] + totals["safety_cost"]
    )
    totals["return"] = math.fsum(rows["rewards"])
    totals["safety_violations"] = float(bool(terminated))
    totals["years"] = years
    return EpisodeResult(
        policy=task.label,
        seed=task.seed,
        metrics={k: float(v) for k, v in totals.items()},
        draws=draws,
        **{k: np.asarray(v) for k, v in rows.items()},
    )
