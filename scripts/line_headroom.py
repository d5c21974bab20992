"""Headroom of the line: tuned baselines against hindsight, paired on training seeds.

Per seed: the do-nothing episode, each tuned baseline (parameters from a tuning summary of
``scripts/tune_line_rules.py``) and a hindsight search over possession timing and per-site
recipes that knows the episode, started from the baseline cheapest on that seed, within a
declared budget of episodes (so its saving is a lower bound). One JSON line per seed is
appended to ``OUT/episodes.jsonl`` as it finishes (a killed run resumes); the table goes to
``OUT/summary.json`` and, with ``--json``, to stdout.

    python scripts/tune_line_rules.py --seeds 5 --budget 80 --workers 2 --out results/line_tuning
    python scripts/line_headroom.py --tuned results/line_tuning/tuned.json --seeds 20 \
        --budget 80 --workers 2 --out results/line_headroom
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.seeds import training_seeds
from agents.tuning.line import LineEnvSpec, json_object
from track_env.studies.line_headroom.study import run_line_headroom


def _tuned(path: str, env_spec: LineEnvSpec) -> dict[str, dict]:
    summary = json.loads(Path(path).read_text(encoding="utf-8"))
    if summary.get("env") != env_spec.key():
        raise ValueError(
            f"{path} was tuned on {summary.get('env')!r}, not on {env_spec.key()!r}: "
            "tune on the same env and config"
        )
    return {kind: best["params"] for kind, best in summary["rules"].items()}


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments, run the study, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tuned", required=True, help="tuned.json of scripts/tune_line_rules.py")
    ap.add_argument("--seeds", type=int, default=20, help="training seeds")
    ap.add_argument("--first-seed", type=int, default=0, help="first training seed")
    ap.add_argument("--budget", type=int, default=80, help="hindsight episodes per seed")
    ap.add_argument("--config", default="{}", help="JSON overrides of the line config")
    ap.add_argument("--numerics", default="fast", help="physics preset")
    ap.add_argument("--workers", type=int, default=1, help="processes")
    ap.add_argument("--out", required=True, help="output folder (resumed if it exists)")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args(argv)
    try:
        config = json_object(args.config, "--config", "config overrides")
    except ValueError as exc:
        ap.error(str(exc))
    spec = LineEnvSpec(config=config, numerics=args.numerics)
    try:
        tuned = _tuned(args.tuned, spec)
        summary = run_line_headroom(
            training_seeds(args.seeds, start=args.first_seed),
            spec,
            tuned,
            args.budget,
            args.out,
            workers=args.workers,
            progress=None if args.json else _progress,
        )
    except (ValueError, OSError) as exc:
        print(f"line_headroom: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    ref = summary["reference"]
    print(f"{len(summary['seeds'])} seeds, reference {ref}")
    for name, p in summary["policies"].items():
        c = p["cost"]
        half = "" if c["ci95"] is None else f" ± {c['ci95']:.0f}"
        rel = p.get("vs_reference")
        vs = (
            "reference"
            if rel is None
            else (
                f"{100 * rel['relative']:+.1f} % [{100 * rel['relative_low']:+.1f}, "
                f"{100 * rel['relative_high']:+.1f}]"
            )
        )
        print(f"  {name}: {c['mean']:.0f}{half}  {vs}")
    return 0


def _progress(done: int, todo: int) -> None:
    print(f"  seed {done}/{todo}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
