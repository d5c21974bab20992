"""Tuning the line's baseline rules on training seeds, one declared episode budget per rule.

Every tuned baseline of the line (:mod:`agents.rules.line`: the practice rule, the grouping
condition rule, the schedule) gets the same number of episodes, ``budget``: its grid
(:data:`LINE_GRIDS`) is shuffled with a fixed seed and the first ``budget // len(seeds)``
parameter sets are run on the same training seeds (:data:`agents.seeds.TRAIN_SEEDS`), so a
larger grid is sampled, not favoured. Every episode is one JSON line of an episode file
(:func:`agents.evaluation.store.run_resumable`): a killed run resumes where it stopped, and
a rerun with the same arguments runs nothing. :func:`summarise` gives each rule's best
parameters (lowest mean life-cycle cost over the seeds) with the mean's standard error.

Life-cycle cost is the sum of the line env's cost terms
(:data:`track_env.env.line.COST_TERMS`) over the episode, in the config's currency unit,
undiscounted.
"""

from __future__ import annotations

import itertools
import json
import math
import random
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation import store
from agents.evaluation.episodes import play
from agents.rules.line import make_line_rule
from agents.seeds import check_training_seeds
from track_env.env.line import COST_TERMS, TrackMaintenanceLineEnv
from track_env.env.observation import CAMPAIGN_INSPECT, CAMPAIGN_POSSESSION
from track_env.physics.pass_cache import PassCache

__all__ = [
    "LINE_GRIDS",
    "LINE_TUNED_FORMAT",
    "LineEnvSpec",
    "LinePlan",
    "budget_plans",
    "json_object",
    "process_pass_cache",
    "run_line_episode",
    "summarise",
    "tune_line_rules",
]

LINE_TUNED_FORMAT = "tuned_line_rules_v2"
"""``format`` key of the summary file :func:`tune_line_rules` writes."""

LINE_GRIDS: dict[str, dict[str, Sequence[Any]]] = {
    "line_practice": {
        "intervention_mm": (4.0, 5.0, 6.0, 7.0, 8.0, 9.0),
        "intervention_ms2": (1.0, 1.5, 2.0),
        "inspection_interval_years": (None, 1.0, 2.0),
    },
    "line_grouping": {
        "trigger_mm": (5.0, 6.0, 7.0, 8.0, 9.0),
        "trigger_ms2": (1.5, 2.0),
        "group_mm": (2.0, 3.0, 4.0, 5.0),
        "end_cutoff_years": (0.0, 1.0, 2.0, 4.0),
        "reshim_max_mm": (0.0, 3.0),
        "cooldown_years": (0.0, 1.0),
    },
    "line_schedule": {
        "period_years": (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0),
        "n_worst": (1, 2, 3, 4, 6),
        "min_level_mm": (0.0, 2.0, 4.0),
    },
}
"""Parameter grids per rule [A] (mm, m/s², years); a set the rule refuses (a grouping
threshold above its trigger) is dropped before sampling."""


@dataclass(frozen=True)
class LineEnvSpec:
    """The line environment episodes run on.

    Attributes:
        config: overrides of the version's config (``gym.make``'s ``config=``).
        numerics: the physics preset.
        version: the env config name.
    """

    config: Mapping[str, Any] = field(default_factory=dict)
    numerics: str = "fast"
    version: str = "line_v2"

    def make(self, pass_cache: PassCache | None = None) -> TrackMaintenanceLineEnv:
        """A fresh env (with ``pass_cache``: its passes looked up in that memo first)."""
        return TrackMaintenanceLineEnv(
            config=dict(self.config),
            numerics=self.numerics,
            version=self.version,
            pass_cache=pass_cache,
        )

    def key(self) -> str:
        """The identity every record carries (a file of another spec is refused)."""
        body = json.dumps(
            {"config": self.config, "numerics": self.numerics}, sort_keys=True, default=str
        )
        return f"{self.version}:{body}"


@dataclass(frozen=True)
class LinePlan:
    """One line rule with fixed parameters."""

    kind: str
    params: Mapping[str, Any]

    @property
    def label(self) -> str:
        """``kind(name=value, …)`` in parameter order."""
        inner = ", ".join(f"{k}={v}" for k, v in self.params.items())
        return f"{self.kind}({inner})"


def _valid(kind: str, params: Mapping[str, Any]) -> bool:
    try:
        make_line_rule(kind, horizon_years=30.0, **dict(params))
    except ValueError:
        return False
    return True


def budget_plans(
    kind: str, n_plans: int, grid: Mapping[str, Sequence[Any]] | None = None, shuffle_seed: int = 0
) -> list[LinePlan]:
    """The first ``n_plans`` valid parameter sets of the rule's grid, in a seeded shuffle.

    Raises:
        ValueError: an unknown rule or a grid key it does not have, or ``n_plans`` < 1.
    """
    if n_plans < 1:
        raise ValueError(f"n_plans = {n_plans}: the budget must hold at least one plan per seed")
    grid = LINE_GRIDS[kind] if grid is None else grid
    make_line_rule(kind, horizon_years=30.0)  # unknown kind → ValueError
    names = list(grid)
    combos = [dict(zip(names, values, strict=True)) for values in itertools.product(*grid.values())]
    bad = [n for n in names if not _valid(kind, {n: grid[n][0]})]
    if bad:
        raise ValueError(f"grid of {kind!r}: no such parameter(s) or bad first value: {bad}")
    combos = [c for c in combos if _valid(kind, c)]
    random.Random(shuffle_seed).shuffle(combos)
    return [LinePlan(kind, c) for c in combos[:n_plans]]


def json_object(text: str, flag: str, meaning: str) -> dict[str, Any]:
    """A command-line JSON object (``--config``, ``--grid``), parsed.

    Raises:
        ValueError: not JSON, or not an object, naming the flag, the text and what it means.
    """
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{flag} {text!r} is not JSON: {exc}") from None
    if not isinstance(value, dict):
        raise ValueError(f"{flag} {text!r}: must be a JSON object of {meaning}")
    return value


_PROCESS_CACHE: PassCache | None = None


def process_pass_cache() -> PassCache:
    """This process's memo of passes, shared by every episode it runs (made on first use).

    Plans run on the same seed share their passes up to their first different decision, and
    a line's sites whose work did not change share theirs after it; the results are bit for
    bit those of a fresh env (:mod:`track_env.physics.pass_cache`).
    """
    global _PROCESS_CACHE
    if _PROCESS_CACHE is None:
        _PROCESS_CACHE = PassCache()
    return _PROCESS_CACHE


def run_line_episode(plan: LinePlan, seed: int, env_spec: LineEnvSpec) -> dict[str, Any]:
    """One seeded episode of a plan, as a JSON-ready record (passes from this process's memo).

    Returns:
        ``label``, ``kind``, ``params``, ``seed``, ``env`` (:meth:`LineEnvSpec.key`),
        ``total_cost`` (sum of the line's cost terms), ``costs`` (every ``cost_*`` key),
        ``return``, ``steps``, ``possessions`` and ``inspections`` (asked for),
        ``safety_end``, ``wall_s``.
    """
    t0 = time.perf_counter()
    env = env_spec.make(process_pass_cache())
    rule = make_line_rule(plan.kind, horizon_years=env.line_config.horizon_years, **plan.params)
    trace = play(rule, env, seed)
    costs = trace.costs
    return {
        "label": plan.label,
        "kind": plan.kind,
        "params": dict(plan.params),
        "seed": int(seed),
        "env": env_spec.key(),
        "total_cost": math.fsum(costs.get(f"cost_{k}", 0.0) for k in COST_TERMS),
        "costs": costs,
        "return": trace.reward,
        "steps": trace.steps,
        "possessions": trace.requested.count(CAMPAIGN_POSSESSION),
        "inspections": trace.requested.count(CAMPAIGN_INSPECT),
        "safety_end": bool(costs.get("cost_safety", 0.0) > 0.0),
        "wall_s": time.perf_counter() - t0,
    }


def summarise(records: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per rule: its best plan (lowest mean total cost) over the seeds every plan ran.

    Returns:
        ``{kind: {"params", "label", "mean_cost", "sem", "n_seeds", "n_plans"}}``; ``sem`` is
        the standard error of the best plan's mean (``None`` with one seed).
    """
    by_plan: dict[tuple[str, str], dict[int, float]] = {}
    params: dict[str, Mapping[str, Any]] = {}
    for r in records:
        by_plan.setdefault((r["kind"], r["label"]), {})[int(r["seed"])] = float(r["total_cost"])
        params[r["label"]] = r["params"]
    out: dict[str, dict[str, Any]] = {}
    for kind in sorted({k for k, _ in by_plan}):
        plans = {label: costs for (k, label), costs in by_plan.items() if k == kind}
        common = set.intersection(*(set(c) for c in plans.values()))
        if not common:
            continue
        seeds = sorted(common)  # compare plans on the same seeds only
        means = {label: float(np.mean([c[s] for s in seeds])) for label, c in plans.items()}
        best = min(means, key=lambda label: (means[label], label))
        values = np.array([plans[best][s] for s in seeds])
        # None with one seed: no spread to estimate (and JSON has no NaN)
        sem = float(values.std(ddof=1) / math.sqrt(len(values))) if len(values) > 1 else None
        out[kind] = {
            "params": dict(params[best]),
            "label": best,
            "mean_cost": means[best],
            "sem": sem,
            "n_seeds": len(seeds),
            "n_plans": len(plans),
        }
    return out


def tune_line_rules(
    kinds: Sequence[str],
    seeds: Sequence[int],
    budget: int,
    env_spec: LineEnvSpec,
    out_dir: str | Path,
    *,
    shuffle_seed: int = 0,
    workers: int = 1,
    progress: Callable[[int, int], Any] | None = None,
    grids: Mapping[str, Mapping[str, Sequence[Any]]] | None = None,
) -> dict[str, Any]:
    """Run every rule's budget on the training seeds; write ``episodes.jsonl`` and ``tuned.json``.

    Args:
        kinds: rules of :data:`LINE_GRIDS`.
        seeds: training seeds (the same for every rule).
        budget: episodes per rule (``budget // len(seeds)`` plans each, the same for all).
        env_spec: the environment.
        out_dir: the output folder (a rerun resumes from its episode file).
        shuffle_seed: the seed of each grid's shuffle.
        workers: processes (1: this process).
        progress: called as ``progress(done_now, to_do)`` after every episode.
        grids: per rule, parameter values replacing those of :data:`LINE_GRIDS` (e.g. widened
            past the edge a first round's optimum sat on); the summary records the grids used.

    Returns:
        The summary written to ``tuned.json``.

    Raises:
        ValueError: evaluation seeds, a budget below one plan per seed, an unknown rule.
    """
    seeds = check_training_seeds(seeds)
    n_plans = budget // len(seeds)
    if n_plans < 1:
        raise ValueError(
            f"budget = {budget} episodes is less than one plan on {len(seeds)} seeds; "
            f"allowed: budget ≥ {len(seeds)}"
        )
    unknown = [k for k in kinds if k not in LINE_GRIDS]
    if unknown:
        raise ValueError(f"unknown line rule(s) {unknown}; tunable: {', '.join(LINE_GRIDS)}")
    extra = [k for k in (grids or {}) if k not in kinds]
    if extra:
        raise ValueError(f"grid(s) given for rule(s) not tuned: {extra}; tuned: {list(kinds)}")
    # a given parameter's values replace the default grid's; the others stay
    grids = {k: {**LINE_GRIDS[k], **dict((grids or {}).get(k, {}))} for k in kinds}
    plans = [
        p for k in kinds for p in budget_plans(k, n_plans, grid=grids[k], shuffle_seed=shuffle_seed)
    ]
    # seed by seed: the plans of one seed share a process's memo of passes
    tasks = [(p, s, env_spec) for s in seeds for p in plans]
    out = Path(out_dir)
    records = store.run_resumable(
        out / "episodes.jsonl",
        tasks,
        [(p.label, s) for p, s, _ in tasks],
        run_line_episode,
        lambda r: (r["label"], r["seed"]),
        env_key=env_spec.key(),
        workers=workers,
        progress=progress,
    )
    wanted = {(p.label, s) for p in plans for s in seeds}
    records = [r for r in records if (r["label"], r["seed"]) in wanted]
    summary = {
        "format": LINE_TUNED_FORMAT,
        "env": env_spec.key(),
        "seeds": list(seeds),
        "budget_per_rule": n_plans * len(seeds),
        "plans_per_rule": n_plans,
        "shuffle_seed": shuffle_seed,
        "grids": {k: {n: list(v) for n, v in g.items()} for k, g in grids.items()},
        "rules": summarise(records),
    }
    (out / "tuned.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary
