"""``track-env tune-rules``: the rules' parameters on training seeds → ``DIR/tuned_rules.json``.

The v0 env runs here; a v1 ``--env-id`` hands over to :mod:`agents.cli.evaluate_v1`
(grids, :mod:`agents.tune_v1`, or a coordinate search, :mod:`agents.rule_search`).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

from agents.cli.evaluate import (
    _add_env_arguments,
    _env_factory,
    _is_v1,
    _progress,
    _refuse_v1_options,
)
from agents.cli.shared import at_least
from track_env.cli.common import EXIT_OK, CommandError, UsageError

__all__ = ["add_tune_rules"]


def add_tune_rules(subparsers: argparse._SubParsersAction) -> None:
    """Add ``track-env tune-rules`` (its command: :func:`_cmd_tune_rules`)."""
    p = subparsers.add_parser(
        "tune-rules",
        help="grid-search the rules' parameters on training seeds → tuned_rules.json",
        description="Pick the threshold and periodic rules' parameters by mean return on "
        "training episodes (seeds --train-seed-start …, all below 10000: never the "
        "evaluation seeds) over the grids of agents.tuning.DEFAULT_GRIDS; writes "
        "DIR/tuned_rules.json, which `track-env evaluate --out DIR` then uses. With a v1 "
        "--env-id: the v1 rule grids (agents.tune_v1) by mean life-cycle cost, grids widened "
        "where the best sits on an edge; episodes in DIR/tune_episodes.jsonl (resume).",
    )
    p.add_argument(
        "--rules",
        default=None,
        metavar="LIST",
        help="comma-separated rules to tune (default: threshold,periodic; v1: schedule,condition)",
    )
    p.add_argument(
        "--train-seeds",
        type=int,
        default=10,
        metavar="N",
        help="training episodes per grid point (default: 10; a 95 %% CI needs ≥ 2)",
    )
    p.add_argument(
        "--train-seed-start",
        type=int,
        default=0,
        metavar="S",
        help="first training seed (default: 0; all seeds must be < 10000)",
    )
    _add_env_arguments(p)
    p.add_argument(
        "--extend",
        type=int,
        default=None,
        metavar="R",
        help="v1: rounds of widening a grid whose best plan is on its edge (default: 2)",
    )
    p.add_argument(
        "--grids",
        type=Path,
        default=None,
        metavar="FILE",
        help='v1: JSON {family: {"kind": rule, "grid": {param: [values]}}} '
        "(default: agents.tune_v1.DEFAULT_GRIDS_V1)",
    )
    p.add_argument(
        "--search",
        choices=("grid", "coordinate"),
        default=None,
        help="v1: 'grid' (the grids above) or 'coordinate': every parameter of each rule, one "
        "at a time over agents.rule_search.SEARCH_SPACES_V1 (default: grid)",
    )
    p.add_argument(
        "--screen-env-id",
        default=None,
        metavar="ID",
        help="v1, coordinate: run the search on this cheaper id (e.g. "
        "TrackMaintenanceSurrogate-v1) and judge its --refine-top best plans on --env-id",
    )
    p.add_argument(
        "--screen-rules",
        default=None,
        metavar="LIST",
        help="v1, coordinate: rules searched on --screen-env-id (default: all; the others are "
        "searched on --env-id directly)",
    )
    p.add_argument(
        "--refine-top",
        type=int,
        default=None,
        metavar="K",
        help="v1, coordinate: screened plans re-run on --env-id (default: 6)",
    )
    p.add_argument(
        "--sweeps",
        type=int,
        default=None,
        metavar="N",
        help="v1, coordinate: sweeps over the parameters (default: 2)",
    )
    p.set_defaults(func=_cmd_tune_rules)


def _tune_line(row: dict[str, Any]) -> str:
    """One grid point: ``mean ± 95 % half-width``, or ``(n=1, no CI)`` for one seed."""
    from agents.stats import MetricSummary  # noqa: PLC0415

    n = int(row.get("n", 0))
    s = MetricSummary(n, row["mean_return"], float("nan"), row["ci95"])
    return f"  {row['params']}  {s.text('{:.4g}')}"


def _cmd_tune_rules(args: argparse.Namespace) -> int:
    from agents.seeds import training_seeds  # noqa: PLC0415
    from agents.tuning import DEFAULT_GRIDS, tune_rules_to_file  # noqa: PLC0415

    if _is_v1(args):
        from agents.cli.evaluate_v1 import cmd_tune_rules_v1  # noqa: PLC0415

        return cmd_tune_rules_v1(args)
    _refuse_v1_options(
        args,
        (
            "--extend",
            "--grids",
            "--search",
            "--screen-env-id",
            "--screen-rules",
            "--refine-top",
            "--sweeps",
        ),
    )
    at_least(args.train_seeds, 1, "--train-seeds")
    kinds = [k.strip() for k in (args.rules or "threshold,periodic").split(",") if k.strip()]
    t0 = time.perf_counter()
    factory = _env_factory(args)
    try:
        seeds = training_seeds(args.train_seeds, args.train_seed_start)
        # episodes to run: every grid point of every rule on every seed
        n_points = sum(
            math.prod(len(v) for v in DEFAULT_GRIDS[k].values())
            for k in kinds
            if k in DEFAULT_GRIDS
        )
        with _progress(args, n_points * len(seeds), "tune-rules") as bar:
            path, data = tune_rules_to_file(
                kinds,
                seeds,
                factory,
                args.out,
                workers=args.workers,
                backend=args.backend,
                progress=bar.update,
            )
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    except RuntimeError as exc:
        raise CommandError(str(exc)) from exc
    for kind, entry in data["rules"].items():
        print(f"{kind}: best {entry['params']} (mean return {entry['mean_return']:.4g})")
        for row in entry["table"]:
            print(_tune_line(row))
    print(f"wall {time.perf_counter() - t0:.1f} s")
    print(f"wrote {path}")
    return EXIT_OK
