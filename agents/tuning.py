"""Rule tuning: a grid search of a rule's parameters by mean return on training seeds only.

:func:`tune_rule` accepts only seeds of :data:`agents.seeds.TRAIN_SEEDS` (0…9 999), and the
evaluator accepts only seeds from :data:`agents.seeds.EVAL_SEED_START` (100 000) up, so a
tuned rule is never fitted to the episodes it is evaluated on. :func:`tune_rules_to_file`
tunes several rules and writes ``tuned_rules.json`` (``track-env tune-rules``), which
``track-env evaluate`` reads.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.episodes import EnvFactory, RuleSpec
from agents.evaluate import TUNED_RULES_FILE, run_episodes
from agents.rules import make_rule
from agents.seeds import check_training_seeds
from track_env.io.results import atomic_write_json

__all__ = ["DEFAULT_GRIDS", "TuneResult", "params_label", "tune_rule", "tune_rules_to_file"]

DEFAULT_GRIDS: dict[str, dict[str, list[float]]] = {
    "threshold": {"profile_limit_mm": [2.0, 4.0, 8.0], "gap_limit_mm": [1.0, 3.0, 8.0]},
    "periodic": {"period_years": [1.0, 2.0, 5.0, 10.0]},
}
"""Parameter grids of ``track-env tune-rules`` [A]: limits in mm, periods in years."""


@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune_rule`.

    Attributes:
        kind: the rule's name.
        best_params: the parameters with the highest mean return (the first of ties, in grid
            order); ``horizon_years`` is not included (it comes from the environment).
        best_mean_return: their mean return over the training seeds.
        train_seeds: the seeds used.
        table: one entry per grid point: ``params``, ``mean_return``, ``ci95`` (half-width;
            NaN for one seed: undefined), ``n`` (episodes).
    """

    kind: str
    best_params: dict[str, float]
    best_mean_return: float
    train_seeds: list[int]
    table: list[dict[str, Any]] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready mapping."""
        return dataclasses.asdict(self)


def params_label(params: Mapping[str, Any]) -> str:
    """A compact label of parameters: ``[a=1,b=2]``."""
    return "[" + ",".join(f"{k}={v:g}" for k, v in params.items()) + "]"


def _grid_points(kind: str, grid: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    names = list(grid)
    values = [list(grid[n]) for n in names]
    if not names or any(not v for v in values):
        raise ValueError(f"empty grid {dict(grid)!r}")
    points = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]
    for p in points:  # fail early on a bad parameter, before any episode runs
        make_rule(kind, horizon_years=1.0, **p)
    return points


def tune_rule(
    kind: str,
    grid: Mapping[str, Sequence[float]],
    train_seeds: Sequence[int],
    env_factory: Callable[..., Any],
    *,
    workers: int | None = None,
    backend: str = "local",
    progress: Callable[[int], Any] | None = None,
) -> TuneResult:
    """Pick a rule's parameters by mean return on training seeds (a full grid search).

    Args:
        kind: a key of :data:`agents.rules.RULES` (``threshold``, ``periodic``).
        grid: values to try per parameter; every combination is run.
        train_seeds: training seeds, one episode each (``reset(seed=s)``).
        env_factory: as for :func:`agents.evaluate.evaluate`.
        workers: parallel processes (default: the number of CPU cores).
        backend: ``"local"`` or ``"ray"``.
        progress: called with the number of newly finished episodes.

    Returns:
        The best parameters and the whole table.

    Raises:
        ValueError: for an evaluation (non-training) seed, an empty grid or a bad parameter.
    """
    seeds = check_training_seeds(train_seeds)
    points = _grid_points(kind, grid)
    policies = {f"{kind}{params_label(p)}": RuleSpec(kind, p) for p in points}
    results = run_episodes(
        policies, seeds, env_factory, workers=workers, backend=backend, progress=progress
    )
    summary = results.summary()
    table = []
    for label, p in zip(policies, points, strict=True):
        s = summary[label]["return"]
        table.append({"params": p, "mean_return": s.mean, "ci95": s.half_width, "n": s.n})
    best = max(range(len(table)), key=lambda i: (table[i]["mean_return"], -i))
    return TuneResult(
        kind=kind,
        best_params=dict(points[best]),
        best_mean_return=table[best]["mean_return"],
        train_seeds=seeds,
        table=table,
    )


def tune_rules_to_file(
    kinds: Sequence[str],
    train_seeds: Sequence[int],
    env_factory: EnvFactory,
    out_dir: str | Path,
    workers: int | None = None,
    backend: str = "local",
    grids: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
    progress: Callable[[int], Any] | None = None,
) -> tuple[Path, dict[str, Any]]:
    """Tune rules (:func:`tune_rule`) and write ``OUT/tuned_rules.json`` (strict JSON).

    Returns:
        The file and its content (``ci95`` NaN for one seed; ``null`` in the file).

    Raises:
        ValueError: a rule without a grid, or as :func:`tune_rule`.
    """
    grids = grids or DEFAULT_GRIDS
    for kind in kinds:
        if kind not in grids:
            raise ValueError(f"no parameter grid for rule {kind!r}; tunable: {', '.join(grids)}")
    rules: dict[str, Any] = {}
    for kind in kinds:
        result = tune_rule(
            kind,
            grids[kind],
            train_seeds,
            env_factory,
            workers=workers,
            backend=backend,
            progress=progress,
        )
        rules[kind] = {
            "params": result.best_params,
            "mean_return": result.best_mean_return,
            "grid": {k: list(v) for k, v in grids[kind].items()},
            "table": result.table,
        }
    cfg = env_factory.env_config()
    data = {
        "env": {
            "config": cfg.name,
            "numerics": env_factory.numerics,
            "horizon_years": cfg.horizon_years,
        },
        "train_seeds": [int(s) for s in train_seeds],
        "rules": rules,
    }
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / TUNED_RULES_FILE
    atomic_write_json(path, data)
    return path, data
