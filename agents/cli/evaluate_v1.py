"""``track-env evaluate`` and ``tune-rules`` with a v1 ``--env-id``: the v1 env and its rules.

``evaluate``: every policy on the same evaluation seeds (``DIR/episodes.jsonl`` as episodes
finish, resumable), then ``DIR/summary.json`` (per policy, and paired against
``--reference``), ``DIR/table.md``, ``DIR/episodes.csv``. ``tune-rules``: the v1 rule grids on
training seeds (:mod:`agents.tune_v1`) → ``DIR/tuned_rules.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from agents.cli.shared import at_least, command_line
from track_env.cli.common import EXIT_OK, CommandError, UsageError, positive_years

__all__ = ["cmd_evaluate_v1", "cmd_tune_rules_v1"]


def _check_common(args: argparse.Namespace) -> None:
    positive_years(args.years)
    at_least(args.workers, 1, "--workers")
    if args.numerics is not None:
        raise UsageError(f"argument --numerics: --env-id {args.env_id} picks its own numerics")
    if args.backend != "local":
        raise UsageError("argument --backend: a v1 --env-id runs on local processes only")


def _bar(args: argparse.Namespace, desc: str) -> Any:
    from agents.backends import progress_bar  # noqa: PLC0415

    return progress_bar(0, desc, enabled=False if args.quiet else None)


def _tick(bar: Any) -> Any:
    def progress(k: int, total: int) -> None:
        bar.total = total
        bar.update(1)

    return progress


def _reference(args: argparse.Namespace, policies: dict, tuned_data: dict) -> str:
    """``--reference``, else the tuned file's best rule if evaluated, else the first policy."""
    if args.reference is not None:
        if args.reference not in policies:
            raise UsageError(f"--reference {args.reference}: not one of {', '.join(policies)}")
        return args.reference
    best = tuned_data.get("best_rule")
    return best if best in policies else next(iter(policies))


def _groups(args: argparse.Namespace, policies: dict, reference: str) -> dict[str, list[str]]:
    """``--group NAME=LABEL+LABEL…`` → name → labels: evaluated policies, not the reference."""
    from agents.report_runs import check_group  # noqa: PLC0415

    out: dict[str, list[str]] = {}
    for text in args.group or []:
        name, sep, rest = text.partition("=")
        name = name.strip()
        members = [m.strip() for m in rest.split("+") if m.strip()]
        if not sep or not name or not members:
            raise UsageError(f"--group {text!r}: must be NAME=LABEL+LABEL… (e.g. ppo=zoo:a+zoo:b)")
        if name in out:
            raise UsageError(f"--group {text!r}: group {name!r} given twice")
        try:  # before any episode runs
            check_group(name, members, list(policies), reference)
        except ValueError as exc:
            raise UsageError(f"--group {text!r}: {exc}") from exc
        out[name] = members
    return out


def cmd_evaluate_v1(args: argparse.Namespace) -> int:
    """``track-env evaluate --env-id …-v1``."""
    from agents.evaluate import TUNED_RULES_FILE  # noqa: PLC0415
    from agents.evaluate_v1 import EnvFactoryV1, evaluate_v1, policies_from_names_v1  # noqa: PLC0415
    from agents.report import paired_table, summarise_v1, write_outputs_v1  # noqa: PLC0415
    from agents.seeds import evaluation_seeds  # noqa: PLC0415
    from agents.tune_v1 import load_tuned_rules_v1  # noqa: PLC0415
    from track_env.io.results import git_commit  # noqa: PLC0415

    _check_common(args)
    at_least(args.seeds, 1, "--seeds")
    for opt in ("plot_policy", "plot_seed"):
        if getattr(args, opt) is not None:
            raise UsageError(f"argument --{opt.replace('_', '-')}: not available for v1 yet")
    factory = EnvFactoryV1(args.env_id, args.env_config or "v1", args.years)
    cfg = factory.env_config()  # a bad config fails here, as a ConfigError
    try:
        seeds = evaluation_seeds(args.seeds, args.seed_start)
        tuned_path = args.tuned or args.out / TUNED_RULES_FILE
        if args.tuned is not None and not tuned_path.is_file():
            raise ValueError(f"--tuned {tuned_path}: no such file")
        tuned, tuned_data = load_tuned_rules_v1(tuned_path)
        policies = policies_from_names_v1(args.policies.split(","), tuned)
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    reference = _reference(args, policies, tuned_data)
    groups = _groups(args, policies, reference)
    for kind in sorted(set(tuned) & set(policies)):
        print(f"{kind}: tuned parameters {tuned[kind]} from {tuned_path}", file=sys.stderr)
    tuned_env = tuned_data.get("env", {})
    if tuned_data and tuned_env.get("horizon_years") not in (None, cfg.horizon_years):
        print(f"note: {tuned_path} was tuned on {tuned_env}", file=sys.stderr)
    workers = args.workers or os.cpu_count() or 1
    print(
        f"{len(policies)} policies × {len(seeds)} episodes on {args.env_id}, {workers} "
        f"workers; reference {reference}…",
        file=sys.stderr,
    )
    t0 = time.perf_counter()
    try:
        with _bar(args, "evaluate") as bar:
            records = evaluate_v1(
                policies,
                seeds,
                factory,
                args.out / "episodes.jsonl",
                workers=workers,
                progress=_tick(bar),
            )
    except ValueError as exc:  # a file of another env / policy, a model of another space
        raise CommandError(str(exc)) from exc
    summary = summarise_v1(records, list(policies), seeds, reference, groups=groups)
    meta = {
        "env": json.loads(factory.key()),
        "policies": {
            k: (v if isinstance(v, str) else {"kind": v.kind, "params": dict(v.params)})
            for k, v in policies.items()
        },
        "tuned_rules": str(tuned_path) if tuned_data else None,
        "workers": workers,
        "wall_time_s": time.perf_counter() - t0,
        "command_line": command_line(args),
        "git_commit": git_commit(),
    }
    paths = write_outputs_v1(records, summary, args.out, meta)
    print(json.dumps({**summary, "run": meta}, indent=1) if args.json else paired_table(summary))
    for path in [args.out / "episodes.jsonl", *paths]:
        print(f"wrote {path}", file=sys.stderr)
    return EXIT_OK


def _coordinate_options(args: argparse.Namespace) -> None:
    """Options of the coordinate search given with ``--search grid``: an error, not ignored."""
    if (args.search or "grid") == "grid":
        for opt in ("screen_env_id", "screen_rules", "refine_top", "sweeps"):
            if getattr(args, opt) is not None:
                raise UsageError(f"argument --{opt.replace('_', '-')}: needs --search coordinate")
    else:
        for opt in ("extend", "grids"):
            if getattr(args, opt) is not None:
                raise UsageError(f"argument --{opt}: a grid option; not with --search coordinate")


def _print_tuned(data: dict[str, Any], out_file: Path, t0: float) -> None:
    for kind, entry in data["rules"].items():
        half = "" if entry["ci95"] is None else f" ± {entry['ci95']:,.0f}"
        edges = entry.get("edges") or (entry.get("screen") or {}).get("edges")
        note = f"  (on the search's edge: {edges})" if edges else ""
        print(f"{kind}: best {entry['label']}  mean cost {entry['mean_cost']:,.0f}{half}{note}")
    b = data["budget"]
    stages = b.get("stages")
    detail = (
        ", ".join(f"{k} {v['episodes']} on {v['env_id']}" for k, v in stages.items())
        if stages
        else f"{b['plans']} plans × {b['seeds']} training seeds"
    )
    print(
        f"budget: {b['episodes']} episodes ({detail}), {b['env_steps']} env steps; "
        f"best rule {data['best_rule']}; wall {time.perf_counter() - t0:.1f} s"
    )
    print(f"wrote {out_file}")


def cmd_tune_rules_v1(args: argparse.Namespace) -> int:
    """``track-env tune-rules --env-id …-v1`` (grid, or ``--search coordinate``)."""
    from agents.evaluate import TUNED_RULES_FILE  # noqa: PLC0415
    from agents.headroom import EnvSpecV1  # noqa: PLC0415
    from agents.rule_search import SEARCH_SPACES_V1, search_rules_v1  # noqa: PLC0415
    from agents.seeds import training_seeds  # noqa: PLC0415
    from agents.tune_v1 import load_grids, tune_rules_v1  # noqa: PLC0415

    _check_common(args)
    _coordinate_options(args)
    at_least(args.train_seeds, 1, "--train-seeds")
    at_least(args.extend, 0, "--extend")
    at_least(args.refine_top, 1, "--refine-top")
    at_least(args.sweeps, 1, "--sweeps")
    env = EnvSpecV1(args.env_id, args.env_config or "v1", args.years)
    env.env_config()  # a bad config fails here, as a ConfigError
    screen = None
    if args.screen_env_id is not None:
        screen = EnvSpecV1(args.screen_env_id, args.env_config or "v1", args.years)
        screen.env_config()
    workers = args.workers or os.cpu_count() or 1
    try:
        seeds = training_seeds(args.train_seeds, args.train_seed_start)
        if args.search == "coordinate":
            known = {e["kind"]: f for f, e in SEARCH_SPACES_V1.items()}
        else:
            grids = load_grids(args.grids)
            known = {e["kind"]: f for f, e in grids.items()}
        noun = "search space" if args.search == "coordinate" else "grid"
        kinds = _kinds(args.rules, known, "--rules", noun)
        out_file = Path(args.out) / TUNED_RULES_FILE
        t0 = time.perf_counter()
        with _bar(args, "tune-rules") as bar:
            if args.search == "coordinate":
                data = search_rules_v1(
                    env,
                    seeds,
                    out_file,
                    screen_spec=screen,
                    families=[known[k] for k in kinds],
                    screen_families=(
                        None
                        if args.screen_rules is None
                        else [
                            known[k]
                            for k in _kinds(args.screen_rules, known, "--screen-rules", noun)
                        ]
                    ),
                    refine_top=args.refine_top or 6,
                    sweeps=args.sweeps or 2,
                    workers=workers,
                    progress=_tick(bar),
                )
            else:
                data = tune_rules_v1(
                    env,
                    seeds,
                    out_file,
                    grids={f: e for f, e in grids.items() if e["kind"] in kinds},
                    extend=2 if args.extend is None else args.extend,
                    workers=workers,
                    progress=_tick(bar),
                )
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    except RuntimeError as exc:
        raise CommandError(str(exc)) from exc
    _print_tuned(data, out_file, t0)
    return EXIT_OK


def _kinds(text: str | None, known: dict[str, str], option: str, noun: str) -> list[str]:
    """The rule kinds of a comma-separated ``option`` (None: all ``known``), checked."""
    if text is None:
        return list(known)
    kinds = list(dict.fromkeys(k.strip() for k in text.split(",") if k.strip()))
    missing = set(kinds) - set(known)
    if missing:
        raise ValueError(f"{option}: no {noun} for {sorted(missing)}; have {sorted(known)}")
    return kinds
