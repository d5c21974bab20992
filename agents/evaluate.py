"""Evaluate maintenance policies on the same seeded episodes, in parallel.

:func:`evaluate` runs every policy on every evaluation seed (``env.reset(seed=s)``, so all
policies meet the same initial conditions), one episode per (policy, seed), in local
processes (one per core by default) or on Ray (``backend="ray"``, an optional extra:
``pip install 'track-env[ray]'``). Each episode gets a fresh environment and every policy acts
deterministically, so the numbers do not depend on the number of workers or the order the
episodes ran in.

A policy is given as

* a rule name (``"do_nothing"``, ``"threshold"``, ``"periodic"``: default parameters) or a
  :class:`~agents.episodes.RuleSpec` (name and parameters); the periodic rule's horizon is
  the env's;
* a path to a saved SB3 model (``.zip``): ``MaskablePPO`` if its policy class is
  sb3-contrib's maskable one, ``PPO`` otherwise; a ``VecNormalize`` statistics file beside
  it (:func:`agents.policy.find_vecnormalize`) normalises its observations; the env's
  observation mode (Dict or flat) follows the model's observation space;
* any picklable object with SB3's ``predict`` (:class:`agents.policy.Policy`).

Modules: :mod:`agents.episodes` (one episode), :mod:`agents.backends` (where episodes run),
:mod:`agents.report` (tables, files) and :mod:`agents.plots` (figures).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.backends import BACKENDS, import_ray, run_tasks
from agents.episodes import EnvFactory, EpisodeResult, RuleSpec, Task, normalise_spec
from agents.report import EvaluationResults
from agents.rules import RULES
from agents.seeds import check_evaluation_seeds

__all__ = [
    "TUNED_RULES_FILE",
    "evaluate",
    "load_tuned_rules",
    "policies_from_names",
    "run_episodes",
]

TUNED_RULES_FILE = "tuned_rules.json"
"""Name of the file ``track-env tune-rules`` writes and ``track-env evaluate`` reads."""


def run_episodes(
    policies: Mapping[str, Any],
    seeds: Sequence[int],
    env_factory: Callable[..., Any],
    workers: int | None = None,
    backend: str = "local",
    reset_options: Mapping[str, Any] | None = None,
    progress: Callable[[int], Any] | None = None,
) -> EvaluationResults:
    """Run every policy on every seed, without checking what kind of seeds they are.

    Use :func:`evaluate` for evaluation (it accepts evaluation seeds only) and
    :func:`agents.tuning.tune_rule` for tuning (training seeds only); arguments as there.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}; allowed: 'local', 'ray'")
    if not policies:
        raise ValueError("no policies given")
    if backend == "ray":
        import_ray()  # before any work
    seeds = [int(s) for s in seeds]
    specs = {str(label): normalise_spec(spec) for label, spec in policies.items()}
    # seed-major order: the policies of one seed run side by side (balanced workers)
    tasks = [
        Task(label, spec, s, env_factory, reset_options)
        for s in seeds
        for label, spec in specs.items()
    ]
    if workers is None:
        workers = os.cpu_count() or 1
    if workers < 1:
        raise ValueError(f"workers = {workers}: must be ≥ 1")
    done = run_tasks(tasks, workers, backend, progress)
    episodes: dict[str, list[EpisodeResult]] = {label: [] for label in specs}
    for result in done:
        episodes[result.policy].append(result)
    return EvaluationResults(seeds=seeds, episodes=episodes)


def evaluate(
    policies: Mapping[str, Any],
    seeds: Sequence[int],
    env_factory: Callable[..., Any] | None = None,
    workers: int | None = None,
    backend: str = "local",
    reset_options: Mapping[str, Any] | None = None,
    progress: Callable[[int], Any] | None = None,
) -> EvaluationResults:
    """Evaluate policies on the same seeded episodes.

    Args:
        policies: label → policy: a rule name, a :class:`~agents.episodes.RuleSpec`, a saved
            model's path, or an object with SB3's ``predict`` (picklable for more than one
            worker).
        seeds: evaluation seeds (≥ :data:`agents.seeds.EVAL_SEED_START`), one episode per
            seed and policy, ``env.reset(seed=s)``.
        env_factory: picklable ``factory(observation_mode) -> env`` (default:
            :class:`~agents.episodes.EnvFactory` ``()``, the default config, fast numerics).
        workers: parallel processes or Ray CPUs (default: the number of CPU cores); 1 runs
            in this process.
        backend: ``"local"`` (processes) or ``"ray"`` (Ray; started with ``num_cpus=workers``
            unless already initialised).
        reset_options: ``options`` of every ``reset`` (pins part of the initial condition,
            e.g. ``{"amplitude_mm": 20, "wavelength": 10}``); ``None``: all drawn.
        progress: called with the number of newly finished episodes (e.g. a progress bar's
            ``update``).

    Returns:
        The episodes of every policy.

    Raises:
        ValueError: for a training seed (below 100 000), an unknown rule or backend.
        RuntimeError: for ``backend="ray"`` without Ray installed.
    """
    seeds = check_evaluation_seeds(seeds)
    return run_episodes(
        policies, seeds, env_factory or EnvFactory(), workers, backend, reset_options, progress
    )


def load_tuned_rules(path: str | Path) -> dict[str, dict[str, float]]:
    """Tuned parameters per rule from a ``tuned_rules.json`` (empty if there is none)."""
    path = Path(path)
    if not path.is_file():
        return {}
    data = json.loads(path.read_text(encoding="utf-8"))
    return {kind: dict(entry["params"]) for kind, entry in data.get("rules", {}).items()}


def policies_from_names(
    names: Sequence[str], tuned: Mapping[str, Mapping[str, float]] | None = None
) -> dict[str, Any]:
    """Label → policy spec for ``--policies``: rule names (tuned if given) and model paths.

    A model's label is its file name without ``.zip`` (its parent folder's name too when
    that is ``model``, ``best_model`` or already taken).

    Raises:
        ValueError: for an empty or duplicate name, or one that is neither a rule nor a file.
    """
    tuned = tuned or {}
    out: dict[str, Any] = {}
    for raw in names:
        name = raw.strip()
        if not name:
            raise ValueError("empty policy name in --policies")
        if name in RULES:
            label, spec = name, RuleSpec(name, dict(tuned.get(name, {})))
        else:
            path = Path(name).expanduser()
            if not path.is_file():
                raise ValueError(
                    f"policy {name!r} is neither a rule ({', '.join(RULES)}) nor a saved model"
                )
            label = path.name.removesuffix(".zip")
            if label in ("model", "best_model") or label in out:
                label = f"{path.resolve().parent.name}/{label}"
            spec = str(path.resolve())
        if label in out:
            raise ValueError(f"policy {name!r} given twice")
        out[label] = spec
    return out
