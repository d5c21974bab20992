"""What perfect timing could win over the tuned rule: hindsight possession plans per episode.

For each episode (``reset(seed)``, evaluation seeds 100000… by default: the README table's
episodes), :func:`agents.hindsight.hindsight_search` starts from the epochs at which the
tuned condition rule possessed and searches, knowing the episode, for the cheapest set of
possession epochs with the rule's recipe at each (a clairvoyant reference, not a policy; the
rule's triggers are replaced by the plan). The paired saving of these plans against the tuned
rule on the same episodes is what adapting the *timing* to each episode is worth; a learner
must also find it without knowing the episode.

Each seed runs in its own process (``--workers``) and is written to ``OUT/seeds/seed_S.json``
when done; a rerun skips the seeds done. The summary (per-seed costs, the paired saving with
t and bootstrap 95 % CIs) goes to ``OUT/hindsight.json``, a bar plot to ``OUT/hindsight.png``.

    python scripts/hindsight_v1.py --seeds 10 --workers 2 --out results/hindsight_v1   # ≈ 40 min
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.headroom import EnvSpecV1
from agents.hindsight import (
    TimedEpisode,
    ci_text,
    hindsight_search,
    map_seeds,
    plot_savings,
    rule_epochs,
)
from agents.rule_search import TUNED_CONDITION_V1 as TUNED_CONDITION
from agents.seeds import EVAL_SEED_START
from agents.stats import paired_difference
from track_env.io.results import atomic_write_json, git_commit


def search_seed(seed: int, out: Path, spec: EnvSpecV1, max_episodes: int) -> dict[str, Any]:
    """One episode's hindsight search from the tuned rule's possessions; written to ``seeds/``."""
    path = out / "seeds" / f"seed_{seed}.json"
    if path.exists():
        return json.loads(path.read_text(encoding="utf-8"))
    epochs, rule_cost = rule_epochs(spec, seed, TUNED_CONDITION)
    episode = TimedEpisode(
        spec, seed, TUNED_CONDITION["work_deviation_mm"], TUNED_CONDITION["work_gap_mm"]
    )
    result = hindsight_search(episode, epochs, max_episodes=max_episodes)
    result = {"seed": seed, "rule_cost": rule_cost, "rule_epochs": epochs, **result}
    atomic_write_json(path, result)
    return result


def summarise(results: list[dict[str, Any]], spec: EnvSpecV1, max_episodes: int) -> dict:
    """Per-seed costs and the paired difference hindsight − rule (negative: cheaper)."""
    results = sorted(results, key=lambda r: r["seed"])
    best = [r["best"]["fresh_cost"] for r in results]
    rule = [r["rule_cost"] for r in results]
    diff = paired_difference(best, rule)
    return {
        "env": json.loads(spec.key()),
        "rule": {"kind": "condition", "params": TUNED_CONDITION},
        "max_episodes": max_episodes,
        "seeds": [r["seed"] for r in results],
        "rule_mean_cost": diff.reference_mean,
        "hindsight_mean_cost": float(np.mean(best)),
        "paired": diff.to_json(),
        "saving_percent": -100.0 * diff.relative,
        "seeds_improved": int(sum(b < r for b, r in zip(best, rule, strict=True))),
        "converged": int(sum(r["converged"] for r in results)),
        "episodes_run": int(sum(r["episodes_run"] for r in results)),
        "per_seed": [
            {
                "seed": r["seed"],
                "rule_cost": r["rule_cost"],
                "rule_epochs": r["rule_epochs"],
                "best_cost": r["best"]["fresh_cost"],
                "best_epochs": r["best"]["epochs"],
                "converged": r["converged"],
            }
            for r in results
        ],
        "git_commit": git_commit(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="episodes")
    parser.add_argument("--first-seed", type=int, default=EVAL_SEED_START)
    parser.add_argument("--workers", type=int, default=1, help="processes (one seed each)")
    parser.add_argument("--max-episodes", type=int, default=40, help="search budget per seed")
    parser.add_argument("--env-id", default="TrackMaintenanceFast-v1")
    parser.add_argument("--horizon-years", type=float, default=None, help="shorter episodes")
    parser.add_argument("--out", type=Path, default=Path("results/hindsight_v1"))
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = parser.parse_args(argv)
    if min(args.seeds, args.workers, args.max_episodes) < 1 or args.first_seed < 0:
        parser.error("--seeds, --workers and --max-episodes must be ≥ 1, --first-seed ≥ 0")
    spec = EnvSpecV1(env_id=args.env_id, horizon_years=args.horizon_years)
    (args.out / "seeds").mkdir(parents=True, exist_ok=True)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    tasks = [(s, args.out, spec, args.max_episodes) for s in seeds]
    results = map_seeds(
        search_seed,
        tasks,
        args.workers,
        lambda r: print(
            f"seed {r['seed']}: rule {r['rule_cost']:.0f} at {r['rule_epochs']}, "
            f"hindsight {r['best']['fresh_cost']:.0f} at {r['best']['epochs']} "
            f"({r['episodes_run']} episodes, {r['wall_s']:.0f} s)",
            flush=True,
        ),
    )
    summary = summarise(results, spec, args.max_episodes)
    atomic_write_json(args.out / "hindsight.json", summary)
    rows = summary["per_seed"]
    plot_savings(
        [r["seed"] for r in rows],
        [r["rule_cost"] for r in rows],
        [r["best_cost"] for r in rows],
        "Possession timing chosen in hindsight, the rule's recipe (physics)",
        args.out / "hindsight.png",
        xlabel="seed",
    )
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        p = summary["paired"]
        print(
            f"hindsight timing: {summary['hindsight_mean_cost']:.0f} vs rule "
            f"{summary['rule_mean_cost']:.0f}: saving {summary['saving_percent']:.1f} % "
            f"(difference t-CI {ci_text(p)}), "
            f"{summary['seeds_improved']} of {len(results)} seeds improved"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
