"""Tune the line's baseline rules on training seeds, the same episode budget for each.

Every rule named (``--rules``, default all three tuned baselines of :mod:`agents.rules.line`)
runs ``--budget`` episodes: ``budget // seeds`` parameter sets of its grid
(:data:`agents.tuning.line.LINE_GRIDS`, sampled in a seeded shuffle) on the same training
seeds. Each episode is appended to ``OUT/episodes.jsonl`` as it finishes, so a killed run
resumes; the best parameters per rule (lowest mean life-cycle cost on the seeds, with the
standard error of that mean) go to ``OUT/tuned.json`` and, with ``--json``, to stdout.

    python scripts/tune_line_rules.py --seeds 5 --budget 100 --workers 2 --out results/line_tuning
    python scripts/tune_line_rules.py --seeds 2 --budget 4 --config '{"n_sites": 2, \
        "horizon_years": 2.0}' --out /tmp/line_tuning_smoke   # smoke run: 12 episodes

A line episode (6 sites, 60 decisions) on the ``fast`` preset is ≈ 30 s of passes; plans on
the same seed share their passes in each process's memo, so later plans of a seed cost less.
"""

from __future__ import annotations

import argparse
import json
import sys

from agents.seeds import training_seeds
from agents.tuning.line import LINE_GRIDS, LineEnvSpec, json_object, tune_line_rules


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run the tuning, print the summary."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rules", default=",".join(LINE_GRIDS), help="comma-separated rule names")
    ap.add_argument("--seeds", type=int, default=5, help="training seeds per plan")
    ap.add_argument("--first-seed", type=int, default=0, help="first training seed")
    ap.add_argument("--budget", type=int, required=True, help="episodes per rule (declared)")
    ap.add_argument("--config", default="{}", help="JSON overrides of the line config")
    ap.add_argument("--numerics", default="fast", help="physics preset")
    ap.add_argument("--workers", type=int, default=1, help="processes")
    ap.add_argument(
        "--grid",
        default="{}",
        help="JSON: per rule, parameter values replacing the default grid's",
    )
    ap.add_argument("--shuffle-seed", type=int, default=0, help="seed of the grids' shuffle")
    ap.add_argument("--out", required=True, help="output folder (resumed if it exists)")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args(argv)
    try:
        config = json_object(args.config, "--config", "config overrides")
        grids = json_object(args.grid, "--grid", "rule → {parameter: [values]}")
    except ValueError as exc:
        ap.error(str(exc))
    if not all(isinstance(g, dict) for g in grids.values()):
        ap.error(f"--grid {args.grid!r}: must be a JSON object rule → {{parameter: [values]}}")
    try:
        seeds = training_seeds(args.seeds, start=args.first_seed)
        summary = tune_line_rules(
            [k for k in args.rules.split(",") if k],
            seeds,
            args.budget,
            LineEnvSpec(config=config, numerics=args.numerics),
            args.out,
            shuffle_seed=args.shuffle_seed,
            workers=args.workers,
            progress=None if args.json else _progress,
            grids=grids,
        )
    except ValueError as exc:
        print(f"tune_line_rules: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for kind, best in summary["rules"].items():
            sem = "" if best["sem"] is None else f" ± {best['sem']:.0f}"
            print(
                f"{kind}: mean cost {best['mean_cost']:.0f}{sem} "
                f"({best['n_seeds']} seeds, {best['n_plans']} plans): {best['label']}"
            )
    return 0


def _progress(done: int, todo: int) -> None:
    print(f"  episode {done}/{todo}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
