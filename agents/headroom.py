"""The policy-headroom study of the v1 environment: how much can adapting to an episode win?

Families of plans (:mod:`agents.rules_v1`) run on the same training seeds:

* ``do_nothing``;
* ``schedule``: a possession every P years (or once at t = 0) with a fixed recipe;
* ``condition``: triggers on measured geometry, inspection results, the unloading rate and
  the ride index, with an inspection interval.

For each family the plan with the lowest mean life-cycle cost across the seeds is its
*best* (tuned on these seeds: an in-sample, optimistic figure for every family alike); the
*clairvoyant* reference takes, for each seed, the cheapest plan of all families on that seed
(knowledge of the episode a real operator lacks). The clairvoyant's advantage over the best
schedule is the headroom an adaptive policy could win; the share of it the condition rule
already takes says how much is left for learning.

Life-cycle cost is the sum of the env's top-level cost terms (:data:`COST_TERMS`) over the
episode, in the env config's cost unit (an assumed monetary unit, undiscounted). Episodes
are written as they finish, one JSON line each, and a rerun skips what the file already
holds (resume). This module runs the plans; :mod:`agents.headroom_summary` summarises the
episodes (best plans, clairvoyant, headroom) and checks the grid edges.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.rules_v1 import CAMPAIGN_INSPECT, CAMPAIGN_POSSESSION, make_rule_v1
from agents.seeds import check_training_seeds

__all__ = [
    "CONDITION_FIXED",
    "EnvSpecV1",
    "Plan",
    "grid_plans",
    "load_records",
    "run_episode",
    "run_plans",
]

FAMILIES = ("do_nothing", "schedule", "condition", "condition_horizon")
"""Plan families, in report order."""

CONDITION_FIXED = {
    "trigger_chord_mm": 6.0,
    "trigger_gap_mm": 3.0,
    "trigger_unloading": 0.6,
    "inspection_interval_years": 5.0,
    "work_deviation_mm": 1.5,
    "work_gap_mm": 1.0,
    "cooldown_years": 1.0,
}
"""The condition rule's parameters the headroom study and the v1 tuning hold fixed [A]
(mm, years; the unloading rate [-]): only the ride-index and deviation triggers are tuned."""

COST_TERMS = ("cost_maintenance", "cost_inspection", "cost_ride_quality", "cost_safety")
"""The env's top-level cost terms (their sum is −reward / reward_scale); the other ``cost_*``
keys (possession, fasteners, grout, lift) break maintenance down."""


@dataclass(frozen=True)
class EnvSpecV1:
    """A picklable recipe of the v1 environment.

    Args:
        env_id: a registered v1 id (its numerics preset).
        config: ``configs/env`` name or path of an :class:`~track_env.env.config_v1.EnvConfigV1`.
        horizon_years: replaces the config's horizon when given [year] (short test episodes).
    """

    env_id: str = "TrackMaintenanceFast-v1"
    config: str = "v1"
    horizon_years: float | None = None

    def env_config(self) -> Any:
        """The resolved :class:`~track_env.env.config_v1.EnvConfigV1` (horizon replaced)."""
        from track_env.env.config_v1 import load_env_config_v1  # noqa: PLC0415

        cfg = load_env_config_v1(self.config)
        if self.horizon_years is not None:
            cfg = dataclasses.replace(cfg, horizon_years=float(self.horizon_years))
        return cfg

    def make(self) -> Any:
        """A new environment (``gym.make`` of the id with the resolved config)."""
        import gymnasium as gym  # noqa: PLC0415

        import track_env  # noqa: F401, PLC0415  (registers the ids)

        return gym.make(self.env_id, config=self.env_config())

    def key(self) -> str:
        """A JSON identity of the spec (records of another env are refused on resume)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)


@dataclass(frozen=True)
class Plan:
    """One rule with fixed parameters: a member of a family.

    Args:
        family: one of :data:`FAMILIES`.
        kind: the rule's name in :data:`agents.rules_v1.RULES_V1`.
        params: its parameters (``horizon_years`` comes from the env).
    """

    family: str
    kind: str
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``kind[a=1,b=2]``; ``None`` prints as ``none``."""
        inner = ",".join(f"{k}={_fmt(v)}" for k, v in self.params.items())
        return f"{self.kind}[{inner}]"


def _fmt(value: Any) -> str:
    return "none" if value is None else f"{value:g}"


def grid_plans(family: str, kind: str, grid: Mapping[str, Sequence[Any]]) -> list[Plan]:
    """Every combination of a parameter grid as plans (checked by building each rule).

    Raises:
        ValueError: an unknown family, an empty grid or a bad parameter value.
    """
    import itertools  # noqa: PLC0415

    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; known: {', '.join(FAMILIES)}")
    names = list(grid)
    if any(not list(grid[n]) for n in names):
        raise ValueError(f"empty grid {dict(grid)!r}")
    plans = []
    for combo in itertools.product(*(list(grid[n]) for n in names)):
        params = dict(zip(names, combo, strict=True))
        make_rule_v1(kind, horizon_years=1.0, **params)  # fail before any episode runs
        plans.append(Plan(family, kind, params))
    return plans


# --------------------------------------------------------------------------------------------
# Episodes
# --------------------------------------------------------------------------------------------


def run_episode(plan: Plan, seed: int, env_spec: EnvSpecV1) -> dict[str, Any]:
    """One seeded episode of a plan, as a JSON-ready record.

    Returns:
        ``label``, ``family``, ``kind``, ``params``, ``seed``, ``env`` (:meth:`EnvSpecV1.key`),
        ``total_cost`` (sum of the :data:`COST_TERMS`), ``costs`` (every ``cost_*`` key),
        ``return``, ``steps``, ``years`` (elapsed at the end), ``possessions`` (and
        ``possession_epochs``: the decision indices they were taken at), ``inspections``,
        ``safety_end`` (ended before the horizon by the safety limit), ``wall_s``; on a
        plug-in pass model (the surrogate) also ``pass_model`` (its surrogate / fallback
        counts).
    """
    t0 = time.perf_counter()
    env = env_spec.make()
    base = env.unwrapped
    rule = make_rule_v1(plan.kind, horizon_years=base.env_config.horizon_years, **dict(plan.params))
    obs, info = env.reset(seed=int(seed))
    state, start = None, np.ones(1, dtype=bool)
    costs: dict[str, float] = {}
    total_return, steps, inspections = 0.0, 0, 0
    possession_epochs: list[int] = []
    terminated = truncated = False
    while not (terminated or truncated):
        action, state = rule.predict(obs, state, start, action_masks=base.action_masks())
        start = np.zeros(1, dtype=bool)
        if action[0] == CAMPAIGN_POSSESSION:
            possession_epochs.append(steps)
        inspections += int(action[0] == CAMPAIGN_INSPECT)
        obs, reward, terminated, truncated, info = env.step(action)
        total_return += float(reward)
        steps += 1
        for key, value in info.items():
            if key.startswith("cost_") and np.isscalar(value):
                costs[key] = costs.get(key, 0.0) + float(value)
    stats = getattr(base.sim.pass_model, "stats", None)  # surrogate / fallback counts
    env.close()
    years = float(info.get("years", math.nan))
    record = {
        "label": plan.label,
        "family": plan.family,
        "kind": plan.kind,
        "params": dict(plan.params),
        "seed": int(seed),
        "env": env_spec.key(),
        "total_cost": float(sum(costs.get(k, 0.0) for k in COST_TERMS)),
        "costs": costs,
        "return": total_return,
        "steps": steps,
        "years": years,
        "possessions": len(possession_epochs),
        "possession_epochs": possession_epochs,
        "inspections": inspections,
        "safety_end": bool(costs.get("cost_safety", 0.0) > 0.0),
        "wall_s": time.perf_counter() - t0,
    }
    if stats is not None:
        record["pass_model"] = stats()
    return record


def _run_task(task: tuple[Plan, int, EnvSpecV1]) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits  # noqa: PLC0415

    with threadpool_limits(1):  # one BLAS thread per worker: workers share the cores
        return run_episode(*task)


def load_records(path: str | Path, env_spec: EnvSpecV1 | None = None) -> list[dict[str, Any]]:
    """The records of a JSONL file (none if it does not exist).

    A last line cut short by a killed run is dropped (it is rerun).

    Raises:
        ValueError: a malformed line before the last, or a record of another env spec.
    """
    p = Path(path)
    if not p.exists():
        return []
    lines = p.read_text(encoding="utf-8").splitlines()
    records = []
    for i, line in enumerate(lines):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                break
            raise ValueError(f"{p}:{i + 1}: not a JSON record") from None
    if env_spec is not None:
        other = {r["env"] for r in records} - {env_spec.key()}
        if other:
            raise ValueError(
                f"{p} holds episodes of another environment ({sorted(other)[0]}); "
                f"this run is {env_spec.key()}: use another output folder"
            )
    return records


def run_plans(
    plans: Iterable[Plan],
    seeds: Sequence[int],
    env_spec: EnvSpecV1,
    out_jsonl: str | Path,
    *,
    workers: int = 1,
    progress: Callable[[int, int], Any] | None = None,
) -> list[dict[str, Any]]:
    """Run every plan on every seed, appending each episode to ``out_jsonl`` as it finishes.

    Episodes already in the file (same label and seed) are skipped: a killed run resumes.

    Args:
        plans: the plans.
        seeds: training seeds (:data:`agents.seeds.TRAIN_SEEDS`).
        env_spec: the environment.
        out_jsonl: the episode file (created with its folder).
        workers: processes (1: this process).
        progress: called as ``progress(done_now, to_do)`` after every episode.

    Returns:
        All records of the file for these plans and seeds.

    Raises:
        ValueError: an evaluation seed, or a file of another env.
    """
    seeds = check_training_seeds(seeds)
    plans = list(plans)
    path = Path(out_jsonl)
    path.parent.mkdir(parents=True, exist_ok=True)
    records = load_records(path, env_spec)
    if path.exists():  # rewrite without a cut-off last line before appending
        path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    done = {(r["label"], r["seed"]) for r in records}
    tasks = [(p, s, env_spec) for p in plans for s in seeds if (p.label, s) not in done]
    with path.open("a", encoding="utf-8") as fh:

        def write(rec: dict[str, Any], k: int) -> None:
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
            records.append(rec)
            if progress is not None:
                progress(k, len(tasks))

        if workers <= 1 or len(tasks) <= 1:
            for k, task in enumerate(tasks, 1):
                write(_run_task(task), k)
        else:
            import multiprocessing as mp  # noqa: PLC0415

            with mp.get_context("spawn").Pool(workers) as pool:
                for k, rec in enumerate(pool.imap_unordered(_run_task, tasks), 1):
                    write(rec, k)
    wanted = {(p.label, s) for p in plans for s in seeds}
    return [r for r in records if (r["label"], r["seed"]) in wanted]
