"""The line's headroom table: do-nothing, tuned baselines and hindsight, paired per seed.

Per seed (:func:`headroom_seed`): the do-nothing episode, each tuned baseline's episode (its
parameters from a tuning summary, :func:`agents.tuning.line.tune_line_rules`), and a hindsight
search (:func:`~track_env.studies.line_headroom.search.line_hindsight_search`) that starts
from the treatments of the baseline cheapest on that seed. One JSON line per seed is appended
to ``episodes.jsonl`` as it finishes, so a killed run resumes; :func:`summarise` gives every
policy's mean with its 95 % t-interval and the paired differences against the reference (the
tuned baseline of lowest mean over the seeds), t-interval and seeded bootstrap.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.evaluation import store
from agents.evaluation.stats import MetricSummary, paired_difference
from agents.rules.line import make_line_rule
from agents.seeds import check_training_seeds
from agents.tuning.line import LineEnvSpec, process_pass_cache
from track_env.studies.line_headroom.search import line_hindsight_search, run_policy

__all__ = ["HEADROOM_FORMAT", "headroom_seed", "run_line_headroom", "summarise"]

HEADROOM_FORMAT = "line_headroom_v2"
"""``format`` key of the summary :func:`run_line_headroom` writes."""

DO_NOTHING = "line_do_nothing"
HINDSIGHT = "hindsight"


def headroom_seed(
    seed: int, env_spec: LineEnvSpec, tuned: Mapping[str, Mapping[str, Any]], budget: int
) -> dict[str, Any]:
    """One seed's record: the do-nothing, every tuned baseline and the hindsight search.

    Args:
        seed: a training seed.
        env_spec: the line environment.
        tuned: rule name → its tuned parameters.
        budget: episodes the hindsight search may run (declared; the start plan's included).
    """
    t0 = time.perf_counter()
    cache = process_pass_cache()

    def make():
        return env_spec.make(cache)

    env = make()
    horizon = env.line_config.horizon_years
    policies: dict[str, Any] = {}
    runs = {}
    for kind, params in {DO_NOTHING: {}, **tuned}.items():
        rule = make_line_rule(kind, horizon_years=horizon, **dict(params))
        run = run_policy(make(), seed, rule)
        runs[kind] = run
        policies[kind] = {
            "cost": run.cost,
            "costs": run.costs,
            "possessions": run.possessions,
            "treated": len(run.treated),
            "safety_end": run.safety_end,
        }
    start = min(tuned, key=lambda k: (runs[k].cost, k))
    found = line_hindsight_search(make, seed, runs[start].treated, budget)
    policies[HINDSIGHT] = {
        "cost": found["cost"],
        "costs": found["costs"],
        "possessions": found["possessions"],
        "treated": len(found["plan"]),
        "safety_end": bool(found["costs"]["cost_safety"] > 0.0),
        "start": start,
        "start_cost": found["start_cost"],
        "episodes": found["episodes"],
        "exhausted": found["exhausted"],
        "moves": found["moves"],
        "plan": found["plan"],
    }
    return {
        "seed": int(seed),
        "env": env_spec.key(),
        "budget": int(budget),
        "tuned": {k: dict(v) for k, v in tuned.items()},
        "policies": policies,
        "cache": cache.stats(),
        "wall_s": time.perf_counter() - t0,
    }


def _ci(values: Sequence[float]) -> dict[str, float | None]:
    s = MetricSummary.of(values)
    half = s.half_width if math.isfinite(s.half_width) else None  # strict JSON: no NaN
    return {"mean": s.mean, "ci95": half, "n": s.n}


def summarise(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Means with 95 % t-intervals, and paired differences against the best tuned baseline.

    The reference is the tuned baseline (neither do-nothing nor hindsight) with the lowest mean
    over the records' seeds; a negative difference is cheaper than the reference.
    """
    records = sorted(records, key=lambda r: r["seed"])
    names = list(records[0]["policies"])
    costs = {n: [r["policies"][n]["cost"] for r in records] for n in names}
    tuned = [n for n in names if n not in (DO_NOTHING, HINDSIGHT)]
    reference = min(tuned, key=lambda n: (sum(costs[n]), n))
    out: dict[str, Any] = {
        "seeds": [r["seed"] for r in records],
        "reference": reference,
        "policies": {},
    }
    for n in names:
        entry: dict[str, Any] = {"cost": _ci(costs[n])}
        terms = records[0]["policies"][n]["costs"]
        entry["terms"] = {
            t: sum(r["policies"][n]["costs"][t] for r in records) / len(records) for t in terms
        }
        entry["possessions"] = sum(r["policies"][n]["possessions"] for r in records) / len(records)
        entry["safety_ends"] = sum(bool(r["policies"][n]["safety_end"]) for r in records)
        if n != reference:
            entry["vs_reference"] = paired_difference(costs[n], costs[reference]).to_json()
        out["policies"][n] = entry
    hs = [r["policies"][HINDSIGHT] for r in records]
    out["hindsight"] = {
        "episodes_mean": sum(h["episodes"] for h in hs) / len(hs),
        "exhausted": sum(bool(h["exhausted"]) for h in hs),
        "starts": {k: sum(h["start"] == k for h in hs) for k in tuned},
    }
    return out


def run_line_headroom(
    seeds: Sequence[int],
    env_spec: LineEnvSpec,
    tuned: Mapping[str, Mapping[str, Any]],
    budget: int,
    out_dir: str | Path,
    *,
    workers: int = 1,
    progress: Callable[[int, int], Any] | None = None,
) -> dict[str, Any]:
    """Run the seeds the episode file lacks; write ``summary.json``; return the summary.

    Raises:
        ValueError: evaluation seeds, a budget < 1, no tuned baseline, or a file of another
            env, budget or tuned parameters.
    """
    seeds = check_training_seeds(seeds)
    if budget < 1:
        raise ValueError(f"budget = {budget}: allowed ≥ 1 episode per seed")
    if not tuned:
        raise ValueError("no tuned baseline given: the headroom is measured against one")
    out = Path(out_dir)
    identity = json.dumps(
        {"env": env_spec.key(), "budget": budget, "tuned": tuned}, sort_keys=True, default=str
    )

    def check(records: list[dict[str, Any]]) -> None:
        for r in records:
            mine = json.dumps(
                {"env": r["env"], "budget": r["budget"], "tuned": r["tuned"]},
                sort_keys=True,
                default=str,
            )
            if mine != identity:
                raise ValueError(
                    f"{out / 'episodes.jsonl'} holds seed {r['seed']} of another env, budget "
                    "or tuned parameters: use another --out"
                )

    records = store.run_resumable(
        out / "episodes.jsonl",
        [(s, env_spec, dict(tuned), budget) for s in seeds],
        list(seeds),
        headroom_seed,
        lambda r: r["seed"],
        env_key=env_spec.key(),
        check=check,
        workers=workers,
        progress=progress,
    )
    records = [r for r in records if r["seed"] in set(seeds)]
    summary = {
        "format": HEADROOM_FORMAT,
        "env": env_spec.key(),
        "budget": budget,
        "tuned": {k: dict(v) for k, v in tuned.items()},
        **summarise(records),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary
