"""``track-env evaluate``: policies on seeded episodes.

The v0 env runs here; a v1 ``--env-id`` hands over to :mod:`agents.cli.evaluate_v1`.
``tune-rules`` is in :mod:`agents.cli.tune_rules` (it shares the env arguments defined here).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any

from agents.cli.shared import at_least, command_line
from track_env.cli.common import EXIT_OK, CommandError, UsageError, positive_years

__all__ = ["add_evaluate"]


def _progress(args: argparse.Namespace, total: int, desc: str) -> Any:
    from agents.backends import progress_bar  # noqa: PLC0415

    return progress_bar(total, desc, enabled=False if args.quiet else None)


def _add_env_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments shared by ``evaluate`` and ``tune-rules``: env, parallelism, output."""
    from track_env.registration import ENV_IDS, ENV_IDS_V1  # noqa: PLC0415

    p.add_argument(
        "--env-id",
        choices=(*ENV_IDS, *ENV_IDS_V1),
        default=None,
        help="registered env id (default: the v0 env, --numerics); a v1 id runs the v1 env "
        "and its rules (do_nothing, schedule, condition, condition_horizon), paired against "
        "--reference",
    )
    p.add_argument(
        "--env-config",
        default=None,
        metavar="NAME|PATH",
        help="environment config (configs/env; default: default, or v1 for a v1 --env-id)",
    )
    p.add_argument(
        "--numerics",
        choices=("fast", "full"),
        default=None,
        help="physics fidelity of the v0 env (default: fast, or the v0 --env-id's)",
    )
    p.add_argument(
        "--years",
        type=float,
        default=None,
        metavar="Y",
        help="episode horizon in service years (default: the env config's)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="W",
        help="parallel processes / Ray CPUs (default: the number of CPU cores)",
    )
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local processes (default) or Ray (optional extra: pip install 'track-env[ray]')",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("results", "evaluate"),
        metavar="DIR",
        help="output folder (default: results/evaluate)",
    )
    p.add_argument(
        "--quiet",
        action="store_true",
        help="no progress bar (it is shown only on a terminal anyway)",
    )


def _is_v1(args: argparse.Namespace) -> bool:
    from track_env.registration import ENV_IDS_V1  # noqa: PLC0415

    return args.env_id in ENV_IDS_V1


def _v0_numerics(args: argparse.Namespace) -> str:
    from track_env.registration import ENV_IDS  # noqa: PLC0415

    if args.env_id is None:
        return args.numerics or "fast"
    if args.numerics is not None and args.numerics != ENV_IDS[args.env_id]:
        raise UsageError(
            f"--numerics {args.numerics}: --env-id {args.env_id} builds "
            f"{ENV_IDS[args.env_id]!r}; leave one of them out"
        )
    return ENV_IDS[args.env_id]


def _refuse_v1_options(args: argparse.Namespace, options: tuple[str, ...]) -> None:
    """Options of the v1 path given without a v1 ``--env-id``: an error, not ignored."""
    for opt in options:
        value = getattr(args, opt.removeprefix("--").replace("-", "_"), None)
        if value is not None and value is not False:  # 0 is a value given (--extend 0)
            raise UsageError(f"argument {opt}: needs a v1 --env-id (e.g. TrackMaintenanceFast-v1)")


def _env_factory(args: argparse.Namespace) -> Any:
    from agents.episodes import EnvFactory  # noqa: PLC0415

    positive_years(args.years)
    at_least(args.workers, 1, "--workers")
    factory = EnvFactory(
        config=args.env_config or "default", numerics=_v0_numerics(args), horizon_years=args.years
    )
    factory.env_config()  # a bad config name fails here, as a ConfigError
    return factory


def add_evaluate(subparsers: argparse._SubParsersAction) -> None:
    """Add ``track-env evaluate`` (its command: :func:`_cmd_evaluate`)."""
    p = subparsers.add_parser(
        "evaluate",
        help="compare maintenance policies (rules, saved agents) on the same seeded episodes",
        # a description is printed as written (argparse %-formats only help strings)
        description="Run every policy on the same evaluation episodes (reset(seed=s), "
        "s = --seed-start …), in parallel; print and write a table of mean ± 95 % CI per "
        "metric (table.md, table.csv), the episodes (episodes.csv, episodes.json) and figures "
        "(comparison.png, interventions.png). Rules by name use the parameters in "
        "DIR/tuned_rules.json (or --tuned FILE) when it exists (see tune-rules), else their "
        "defaults. With a v1 --env-id: v1 rules, zoo:NAME and v1 models; episodes are appended "
        "to DIR/episodes.jsonl as they finish (a rerun resumes) and DIR/summary.json pairs "
        "every policy with --reference (mean cost difference, 95 % t and bootstrap CIs).",
    )
    p.add_argument(
        "--policies",
        required=True,
        metavar="LIST",
        help="comma-separated: rules (v0: do_nothing, threshold, periodic; v1: do_nothing, "
        "schedule, condition, condition_horizon), zoo:NAME (v1: agents/zoo/NAME/model.zip) "
        "and/or paths of "
        "saved PPO/MaskablePPO models (.zip; a vecnormalize.pkl beside one is used)",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=20,
        metavar="N",
        help="episodes per policy (default: 20; the table's 95 %% CI needs ≥ 2)",
    )
    p.add_argument(
        "--seed-start",
        type=int,
        default=100_000,
        metavar="S",
        help="first evaluation seed, ≥ 100000 (below are training seeds; default: 100000)",
    )
    _add_env_arguments(p)
    p.add_argument(
        "--reference",
        default=None,
        metavar="NAME",
        help="v1: the policy every other is paired with (mean cost difference, 95 %% CI; "
        "default: the tuned file's best rule if among --policies, else the first policy)",
    )
    p.add_argument(
        "--tuned",
        type=Path,
        default=None,
        metavar="FILE",
        help="tuned-rules JSON of track-env tune-rules (default: DIR/tuned_rules.json if it "
        "exists; given, it must exist)",
    )
    p.add_argument(
        "--group",
        action="append",
        default=None,
        metavar="NAME=LABEL+LABEL…",
        help="v1: one learner's training runs, pooled against --reference (mean difference "
        "over runs and episodes, t-CI over the runs, two-way bootstrap CI); LABELs as the "
        "table names the policies (a rule's name, zoo:NAME, a model file's stem); repeat "
        "for more groups",
    )
    p.add_argument("--json", action="store_true", help="v1: print the summary as JSON")
    p.add_argument(
        "--plot-policy",
        default=None,
        metavar="NAME",
        help="policy of interventions.png (default: the first that is not do_nothing)",
    )
    p.add_argument(
        "--plot-seed",
        type=int,
        default=None,
        metavar="S",
        help="episode of interventions.png (default: the first seed)",
    )
    p.set_defaults(func=_cmd_evaluate)


def _evaluation_inputs(args: argparse.Namespace) -> tuple[Any, list[int], dict[str, Any], dict]:
    """(env factory, seeds, policies, tuned parameters), all checked."""
    from agents.evaluate import TUNED_RULES_FILE, load_tuned_rules, policies_from_names  # noqa: PLC0415
    from agents.seeds import evaluation_seeds  # noqa: PLC0415

    at_least(args.seeds, 1, "--seeds")
    _refuse_v1_options(args, ("--reference", "--json", "--group"))
    factory = _env_factory(args)
    try:
        seeds = evaluation_seeds(args.seeds, args.seed_start)
        tuned_path = args.tuned or args.out / TUNED_RULES_FILE
        if args.tuned is not None and not tuned_path.is_file():
            raise ValueError(f"--tuned {tuned_path}: no such file")
        tuned = load_tuned_rules(tuned_path)
        policies = policies_from_names(args.policies.split(","), tuned)
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    if args.plot_policy is not None and args.plot_policy not in policies:
        raise UsageError(f"--plot-policy {args.plot_policy}: not one of {', '.join(policies)}")
    if args.plot_seed is not None and args.plot_seed not in seeds:
        raise UsageError(f"--plot-seed {args.plot_seed}: not one of the evaluation seeds")
    for kind in sorted(set(tuned) & set(policies)):
        print(f"{kind}: tuned parameters {tuned[kind]} from {tuned_path}", file=sys.stderr)
    return factory, seeds, policies, tuned


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from agents.evaluate import evaluate  # noqa: PLC0415
    from agents.report import write_outputs  # noqa: PLC0415
    from track_env.io.results import git_commit  # noqa: PLC0415

    if _is_v1(args):
        from agents.cli.evaluate_v1 import cmd_evaluate_v1  # noqa: PLC0415

        return cmd_evaluate_v1(args)
    factory, seeds, policies, _ = _evaluation_inputs(args)
    workers = args.workers
    print(
        f"{len(policies)} policies × {len(seeds)} episodes, {factory.numerics} numerics, "
        f"{args.backend} backend, {workers or os.cpu_count()} workers…",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    try:
        with _progress(args, len(policies) * len(seeds), "evaluate") as bar:
            results = evaluate(
                policies, seeds, factory, workers=workers, backend=args.backend, progress=bar.update
            )
    except RuntimeError as exc:
        raise CommandError(str(exc)) from exc
    wall = time.perf_counter() - t0
    cfg = factory.env_config()
    meta = {
        "policies": {
            k: (v if isinstance(v, str) else dataclasses.asdict(v)) for k, v in policies.items()
        },
        "seeds": seeds,
        "env": {
            "config": cfg.name,
            "numerics": factory.numerics,
            "horizon_years": cfg.horizon_years,
        },
        "backend": args.backend,
        "workers": workers,
        "wall_time_s": wall,
        "command_line": command_line(args),
        "git_commit": git_commit(),
    }
    paths = write_outputs(results, args.out, args.plot_policy, args.plot_seed, meta)
    print(results.markdown())
    print(f"wall {wall:.1f} s")
    for path in paths:
        print(f"wrote {path}")
    return EXIT_OK
