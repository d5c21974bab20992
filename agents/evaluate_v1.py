"""Evaluate maintenance policies on the v1 environment, on the same seeded episodes, resumably.

Policies (resolved by :func:`policies_from_names_v1` for ``track-env evaluate --env-id …-v1``):

* a v1 rule by name (``do_nothing``, ``schedule``, ``condition``: :data:`agents.rules_v1.RULES_V1`)
  with parameters from a tuned-rules JSON (:mod:`agents.tune_v1`), else its defaults;
  a :class:`RuleSpecV1` in code;
* ``zoo:NAME``: the model in ``agents/zoo/NAME/`` (``model.zip``, ``vecnormalize.pkl``);
* the path of a saved SB3 model (``.zip``; MaskablePPO or PPO, its ``VecNormalize``
  statistics beside it, as :func:`agents.policy.load_policy` finds them); the env's
  observation mode follows the model's;
* in code, any object with SB3's ``predict`` (one worker, or picklable).

Every policy meets the same episodes (``reset(seed=s)`` on a fresh env, evaluation seeds
only) and acts deterministically, so per-seed costs can be compared pairwise
(:func:`agents.stats.paired_difference`, :func:`agents.report.paired_table`). Each episode
becomes one JSON record (:func:`run_episode_v1`) appended to a JSONL file as it finishes;
a rerun skips the (policy, seed) pairs the file holds (resume) and refuses a file of another
env or of another policy under the same label. Life-cycle cost = sum of the env's top-level
cost terms (:data:`agents.headroom.COST_TERMS`) over the episode, in the env config's cost
unit (an assumed monetary unit, undiscounted).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.episodes import _accepts_masks, load_model_cached
from agents.headroom import COST_TERMS, load_records
from agents.rules_v1 import CAMPAIGN_INSPECT, CAMPAIGN_POSSESSION, RULES_V1, make_rule_v1
from agents.seeds import check_evaluation_seeds
from track_env.registration import ENV_IDS_V1

__all__ = [
    "ZOO_DIR",
    "EnvFactoryV1",
    "RuleSpecV1",
    "evaluate_v1",
    "policies_from_names_v1",
    "run_episode_v1",
    "spec_identity",
]

ZOO_DIR = Path(__file__).resolve().parent / "zoo"
"""``zoo:NAME`` is ``ZOO_DIR/NAME/model.zip`` (with ``vecnormalize.pkl`` and ``model_card.md``)."""


@dataclass(frozen=True)
class EnvFactoryV1:
    """A picklable recipe of a bare v1 env (no gym wrappers): ``factory(observation_mode)``.

    Args:
        env_id: a key of :data:`track_env.registration.ENV_IDS_V1` (it picks the numerics).
        config: ``configs/env`` name or path of a v1 env config.
        horizon_years: replaces the config's horizon when given [year] (short episodes).
        overrides: ``(field, value)`` pairs replacing top-level config fields (e.g.
            ``(("settlement_threshold_mm", 3.0),)`` for coarse, cheap test episodes).

    Raises:
        ValueError: an unknown env id.
    """

    env_id: str = "TrackMaintenanceFast-v1"
    config: str = "v1"
    horizon_years: float | None = None
    overrides: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.env_id not in ENV_IDS_V1:
            raise ValueError(f"env_id = {self.env_id!r}; allowed: {', '.join(ENV_IDS_V1)}")

    @property
    def numerics(self) -> str:
        """The numerics preset of the id (``full``, ``fast`` or ``surrogate``)."""
        return ENV_IDS_V1[self.env_id]

    def env_config(self) -> Any:
        """The resolved :class:`~track_env.env.config_v1.EnvConfigV1`.

        Raises:
            ValueError: an override naming no config field.
        """
        from track_env.env.config_v1 import load_env_config_v1  # noqa: PLC0415

        cfg = load_env_config_v1(self.config)
        known = {f.name for f in dataclasses.fields(cfg)} - {"name"}
        changes = dict(self.overrides)
        if self.horizon_years is not None:
            changes["horizon_years"] = float(self.horizon_years)
        for key in changes:
            if key not in known:
                raise ValueError(
                    f"env config override {key!r}; allowed: {', '.join(sorted(known))}"
                )
        return dataclasses.replace(cfg, **changes) if changes else cfg

    def __call__(self, observation_mode: str = "dict") -> Any:
        """A new :class:`~track_env.env.environment_v1.TrackMaintenanceEnvV1`."""
        from track_env.env.environment_v1 import TrackMaintenanceEnvV1  # noqa: PLC0415

        return TrackMaintenanceEnvV1(
            config=self.env_config(), numerics=self.numerics, observation_mode=observation_mode
        )

    def key(self) -> str:
        """A JSON identity (records of another env are refused on resume)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True, default=str)


@dataclass(frozen=True)
class RuleSpecV1:
    """A v1 rule by name and parameters, built in the worker with the env's horizon.

    Raises:
        ValueError: an unknown rule or parameter (checked on creation).
    """

    kind: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.build(horizon_years=1.0)  # fail here, not in a worker

    def build(self, horizon_years: float) -> Any:
        """The rule, with the env's ``horizon_years``."""
        return make_rule_v1(self.kind, horizon_years=horizon_years, **dict(self.params))


def spec_identity(spec: Any) -> str:
    """What a record's policy was: rule and parameters, or model path and content hash."""
    if isinstance(spec, RuleSpecV1):
        return json.dumps({"rule": spec.kind, "params": dict(spec.params)}, sort_keys=True)
    if isinstance(spec, str):
        digest = hashlib.sha256(Path(spec).read_bytes()).hexdigest()[:16]
        return json.dumps({"model": spec, "sha256": digest}, sort_keys=True)
    return json.dumps({"object": type(spec).__qualname__})


def same_policy(a: str, b: str) -> bool:
    """Whether two :func:`spec_identity` strings name one policy.

    Models are the same by content (sha256), wherever the file lies: a results folder made in
    one checkout resumes in another.
    """
    if a == b:
        return True
    try:
        ja, jb = json.loads(a), json.loads(b)
    except json.JSONDecodeError:
        return False
    models = isinstance(ja, dict) and isinstance(jb, dict) and "sha256" in ja and "sha256" in jb
    return models and ja["sha256"] == jb["sha256"]


def _model_spec(name: str) -> tuple[str, str]:
    """(label, absolute model path) of ``zoo:NAME`` or a model path."""
    if name.startswith("zoo:"):
        zoo = name.removeprefix("zoo:")
        model = ZOO_DIR / zoo / "model.zip"
        if not zoo or not model.is_file():
            have = (
                sorted(p.name for p in ZOO_DIR.iterdir() if (p / "model.zip").is_file())
                if ZOO_DIR.is_dir()
                else []
            )
            raise ValueError(
                f"policy {name!r}: no {model} (zoo policies: {', '.join(have) or 'none yet'}; "
                "each is a folder with model.zip, vecnormalize.pkl, model_card.md)"
            )
        return name, str(model)
    path = Path(name).expanduser()
    if not path.is_file():
        raise ValueError(
            f"policy {name!r} is neither a v1 rule ({', '.join(RULES_V1)}), zoo:NAME, "
            "nor a saved model file"
        )
    label = path.name.removesuffix(".zip")
    if label in ("model", "best_model", "bc_model"):
        label = f"{path.resolve().parent.name}/{label}"
    return label, str(path.resolve())


def policies_from_names_v1(
    names: Sequence[str], tuned: Mapping[str, Mapping[str, Any]] | None = None
) -> dict[str, Any]:
    """Label → policy spec for ``--policies``: v1 rules (tuned if given), ``zoo:NAME``, paths.

    Raises:
        ValueError: an empty or duplicate name, a missing zoo entry or file, a bad parameter.
    """
    tuned = tuned or {}
    out: dict[str, Any] = {}
    for raw in names:
        name = raw.strip()
        if not name:
            raise ValueError("empty policy name in --policies")
        if name in RULES_V1:
            label, spec = name, RuleSpecV1(name, dict(tuned.get(name, {})))
        else:
            label, spec = _model_spec(name)
        if label in out and out[label] != spec:
            raise ValueError(
                f"policy {name!r}: its label {label!r} is already another policy's "
                f"({out[label]}); rename one file, or copy it to agents/zoo/NAME and give zoo:NAME"
            )
        if label in out:
            raise ValueError(f"policy {name!r} given twice (label {label!r})")
        out[label] = spec
    return out


def _check_spaces(policy: Any, env: Any, label: str) -> None:
    """A saved model must fit the env's spaces (a v0 or another n_segments model does not)."""
    model = getattr(policy, "model", None)
    if model is None:
        return
    for what in ("observation_space", "action_space"):
        mine, theirs = getattr(model, what), getattr(env, what)
        if mine != theirs:
            raise ValueError(f"policy {label!r}: its {what} {mine} ≠ the env's {theirs}")


def _resolve(label: str, spec: Any, factory: Callable[..., Any]) -> tuple[Any, Any]:
    if isinstance(spec, str):
        policy = load_model_cached(spec)
        env = factory(observation_mode=policy.observation_mode)
        _check_spaces(policy, env, label)
        return policy, env
    env = factory(observation_mode="dict")
    if isinstance(spec, RuleSpecV1):
        return spec.build(env.env_config.horizon_years), env
    return spec, env


def run_episode_v1(
    label: str, spec: Any, seed: int, factory: Callable[..., Any], identity: str | None = None
) -> dict[str, Any]:
    """One seeded, deterministic episode of a policy on a fresh env, as a JSON-ready record.

    Returns:
        ``label``, ``policy`` (:func:`spec_identity`), ``seed``, ``env`` (the factory's key),
        ``total_cost`` (sum of :data:`~agents.headroom.COST_TERMS`), ``costs`` (every scalar
        ``cost_*`` key summed), ``return``, ``steps``, ``years`` (elapsed at the end),
        ``possessions``, ``inspections`` (inspection-only campaigns), ``invalid_actions``,
        ``safety_end`` (ended by the safety limit), ``truncated``, ``wall_s``; on a plug-in
        pass model also ``pass_model`` (surrogate / fallback counts).
    """
    t0 = time.perf_counter()
    policy, env = _resolve(label, spec, factory)
    masks_ok = _accepts_masks(policy)
    obs, info = env.reset(seed=int(seed))
    state, start = None, np.ones(1, dtype=bool)
    costs: dict[str, float] = {}
    total = {"return": 0.0, "steps": 0, "possessions": 0, "inspections": 0, "invalid_actions": 0}
    terminated = truncated = False
    while not (terminated or truncated):
        kwargs = {"action_masks": env.action_masks()} if masks_ok else {}
        action, state = policy.predict(
            obs, state=state, episode_start=start, deterministic=True, **kwargs
        )
        start = np.zeros(1, dtype=bool)
        obs, reward, terminated, truncated, info = env.step(np.asarray(action).reshape(-1))
        total["return"] += float(reward)
        total["steps"] += 1
        total["possessions"] += int(info["campaign"] == CAMPAIGN_POSSESSION)
        total["inspections"] += int(info["campaign"] == CAMPAIGN_INSPECT)
        total["invalid_actions"] += int(info["invalid_actions"])
        for key, value in info.items():
            if key.startswith("cost_") and np.isscalar(value):
                costs[key] = costs.get(key, 0.0) + float(value)
    env.close()
    record = {
        "label": label,
        "policy": identity or spec_identity(spec),
        "seed": int(seed),
        "env": factory.key() if hasattr(factory, "key") else repr(factory),
        "total_cost": math.fsum(costs.get(k, 0.0) for k in COST_TERMS),
        "costs": costs,
        **total,
        "years": float(info["years"]),
        "safety_end": bool(info.get("unsafe", False)),
        "truncated": bool(truncated),
        "wall_s": time.perf_counter() - t0,
    }
    if "pass_model" in info:
        record["pass_model"] = dict(info["pass_model"])
    return record


def _run_task(task: tuple) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits  # noqa: PLC0415

    with threadpool_limits(1):  # one BLAS thread per worker: workers share the cores
        return run_episode_v1(*task)


def evaluate_v1(
    policies: Mapping[str, Any],
    seeds: Sequence[int],
    factory: EnvFactoryV1,
    out_jsonl: str | Path,
    *,
    workers: int = 1,
    progress: Callable[[int, int], Any] | None = None,
) -> list[dict[str, Any]]:
    """Run every policy on every evaluation seed, appending each episode to ``out_jsonl``.

    Episodes already in the file (same label and seed) are skipped: a killed run resumes.

    Args:
        policies: label → spec (:func:`policies_from_names_v1`, or any object with
            ``predict``; picklable for ``workers`` > 1).
        seeds: evaluation seeds (≥ :data:`agents.seeds.EVAL_SEED_START`).
        factory: the env.
        out_jsonl: the episode file (created with its folder).
        workers: processes (1: this process).
        progress: called as ``progress(done_now, to_do)`` after every episode.

    Returns:
        The records of these policies and seeds, policy-major in the order given, seeds in order.

    Raises:
        ValueError: a training seed, no policies, ``workers`` < 1, or a file of another env or
            of another policy under one of the labels.
    """
    seeds = check_evaluation_seeds(seeds)
    if not policies:
        raise ValueError("no policies given")
    if workers < 1:
        raise ValueError(f"workers = {workers}: must be ≥ 1")
    ids = {label: spec_identity(spec) for label, spec in policies.items()}
    path = Path(out_jsonl)
    path.parent.mkdir(parents=True, exist_ok=True)
    records = load_records(path, factory)
    for r in records:
        if r["label"] in ids and not same_policy(r["policy"], ids[r["label"]]):
            raise ValueError(
                f"{path} holds episodes of another {r['label']!r} ({r['policy']}); this run's "
                f"is {ids[r['label']]}: use another output folder"
            )
    if path.exists():  # rewrite without a cut-off last line before appending
        path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    done = {(r["label"], r["seed"]) for r in records}
    # seed-major: the policies of one seed run side by side (a cut run stays paired)
    tasks = [
        (label, spec, s, factory, ids[label])
        for s in seeds
        for label, spec in policies.items()
        if (label, s) not in done
    ]
    with path.open("a", encoding="utf-8") as fh:

        def write(rec: dict[str, Any], k: int) -> None:
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            records.append(rec)
            if progress is not None:
                progress(k, len(tasks))

        if workers == 1 or len(tasks) <= 1:
            for k, task in enumerate(tasks, 1):
                write(_run_task(task), k)
        else:
            import multiprocessing as mp  # noqa: PLC0415

            with mp.get_context("spawn").Pool(workers) as pool:
                for k, rec in enumerate(pool.imap_unordered(_run_task, tasks), 1):
                    write(rec, k)
    by = {(r["label"], r["seed"]): r for r in records}
    return [by[(label, s)] for label in policies for s in seeds]
