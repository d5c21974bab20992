"""Hindsight timing of possessions: what knowing the episode could win over the tuned rule.

A learned policy can beat the tuned condition rule only by deciding differently on some
episodes: a possession earlier, later, added or left out, or other work at it. This module
bounds what the *timing* alone is worth. For one seeded episode it searches the open-loop
plans "a possession at these decision epochs, the tuned rule's recipe at each"
(:func:`agents.rules_v1.possession_action`) for the cheapest, starting from the epochs at
which the tuned rule possessed on that episode; the search knows the whole episode (hidden
traffic, settlement events, measurement noise), so its result is a clairvoyant reference,
not a policy. Local search, first improvement: every neighbour of the current plan (a
possession left out, moved by a few epochs, one added; with a deep recipe given, also one
possession's recipe toggled between the rule's and the deep one) is run; the first that is
cheaper is taken and the neighbours are generated again, until none is cheaper or the budget is
spent.

A neighbour shares the episode up to its first changed epoch with the current plan; the
runner keeps a snapshot (deep copy) of the env at every epoch of the current plan's episode
and runs only the rest. Resumed copies reproduce a fresh run's costs to ~1e-12 relative,
not bit for bit (copied arrays change floating-point summation order in the FFTs and BLAS),
so the plan found is re-run from ``reset(seed)`` and that fresh cost is the one reported.

Life-cycle cost: sum of :data:`agents.headroom.COST_TERMS` over the episode (lower is better).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.headroom import COST_TERMS, EnvSpecV1, Plan, run_episode
from agents.obs_v1 import apply_masks_v1, view_observation
from agents.rules_v1 import CAMPAIGN_POSSESSION, possession_action

__all__ = ["RECIPE_KINDS", "SHIFTS", "TimedEpisode", "hindsight_search", "rule_epochs"]

RECIPE_KINDS = ("condition", "condition_horizon")
"""Rules whose possessions use :func:`agents.rules_v1.possession_action`'s recipe (the
horizon rule only decides *when*; its recipe is the condition rule's)."""

SHIFTS = (1, 2, 4, -1, -2, -4)
"""Epochs a possession is moved by, in the order tried (later first: a deferred possession
is the commonest saving) [A]."""


def _step_cost(info: dict[str, Any]) -> float:
    return float(sum(info.get(k, 0.0) for k in COST_TERMS))


@dataclass
class _Run:
    """One episode of a plan: the env before each epoch it reached, and the costs so far."""

    plan: frozenset[int]
    deep: frozenset[int] = frozenset()  # possessions with the deep recipe (a subset of plan)
    snapshots: list[Any] = field(default_factory=list)  # (env, obs) before epoch k
    cost_before: list[float] = field(default_factory=list)  # cost of epochs < k
    cost: float = math.nan
    safety_end: bool = False
    possessions: list[int] = field(default_factory=list)  # epochs actually possessed


class TimedEpisode:
    """One seeded episode on which open-loop possession plans are run and compared.

    Args:
        env_spec: the env (the physics id for a reference that counts).
        seed: ``reset`` seed of the episode.
        work_deviation_mm: the recipe's lift + re-shim threshold [mm] (the tuned rule's).
        work_gap_mm: the recipe's lift-on-inspected-gap threshold [mm].
        deep_work_deviation_mm: the deep recipe's lift + re-shim threshold [mm] (the residual
            learner's ``deep`` choice), for the possessions a plan marks deep; ``None``: none.
    """

    def __init__(
        self,
        env_spec: EnvSpecV1,
        seed: int,
        work_deviation_mm: float,
        work_gap_mm: float,
        deep_work_deviation_mm: float | None = None,
    ) -> None:
        self.env_spec, self.seed = env_spec, int(seed)
        self.work_deviation_mm, self.work_gap_mm = float(work_deviation_mm), float(work_gap_mm)
        self.deep_work_deviation_mm = deep_work_deviation_mm
        env = env_spec.make().unwrapped
        obs, _ = env.reset(seed=self.seed)
        self._root = (env, obs)
        cfg = env.env_config
        if cfg.decision_interval_years is None:
            raise ValueError(
                f"{env_spec.env_id}: decision_interval_years = None (v0-style steps); "
                "hindsight plans need calendar decision epochs"
            )
        self.n_epochs = int(round(cfg.horizon_years / cfg.decision_interval_years))
        try:
            copy.deepcopy(self._root)
        except TypeError as err:  # e.g. the surrogate's pass model holds a module
            raise ValueError(
                f"{env_spec.env_id}: its env cannot be snapshotted (deep copy: {err}); "
                "use a physics id (TrackMaintenanceFast-v1)"
            ) from None
        self.episodes_run = 0
        self.epochs_run = 0

    def _action(self, env: Any, obs: Any, possess: bool, deep: bool) -> np.ndarray:
        view, _ = view_observation(obs)
        threshold = self.deep_work_deviation_mm if deep else self.work_deviation_mm
        action = possession_action(view, np.array([possess]), threshold, self.work_gap_mm)
        return apply_masks_v1(action, env.action_masks()[None, :])[0]

    def run(
        self,
        plan: frozenset[int],
        base: _Run | None = None,
        *,
        fresh: bool = False,
        deep: frozenset[int] = frozenset(),
    ) -> _Run:
        """The episode of ``plan``, resumed from ``base``'s snapshot at the first changed epoch.

        ``deep``: the possessions of ``plan`` done with the deep recipe. ``fresh``: on a new
        ``reset(seed)`` env instead, without snapshots and not counted in the search's budget
        (the cost a plan is reported with: a resumed copy agrees only to ~1e-11, its arrays'
        summation order changed).

        Raises:
            ValueError: deep possessions outside ``plan``, or without a deep recipe.
        """
        deep = frozenset(deep)
        if deep and (self.deep_work_deviation_mm is None or not deep <= plan):
            raise ValueError(
                f"deep possessions {sorted(deep)} need a deep recipe (deep_work_deviation_mm = "
                f"{self.deep_work_deviation_mm}) and must be in the plan {sorted(plan)}"
            )
        start = 0
        if base is not None and not fresh:
            changed = plan.symmetric_difference(base.plan) | deep.symmetric_difference(base.deep)
            start = min(min(changed, default=len(base.snapshots)), len(base.snapshots) - 1)
        out = _Run(plan, deep)
        cost = 0.0
        if fresh:
            env = self.env_spec.make().unwrapped
            obs, _ = env.reset(seed=self.seed)
        elif start > 0:
            out.snapshots = base.snapshots[:start]
            out.cost_before = base.cost_before[:start]
            out.possessions = [k for k in base.possessions if k < start]
            env, obs = copy.deepcopy(base.snapshots[start])
            cost = base.cost_before[start]
        else:
            env, obs = copy.deepcopy(self._root)
        k, done = start, False
        while not done:
            if not fresh:
                out.snapshots.append(copy.deepcopy((env, obs)))
                out.cost_before.append(cost)
            action = self._action(env, obs, k in plan, k in deep)
            if action[0] == CAMPAIGN_POSSESSION:
                out.possessions.append(k)
            obs, _, terminated, truncated, info = env.step(action)
            cost += _step_cost(info)
            out.safety_end |= bool(info.get("cost_safety", 0.0) > 0.0)
            done = terminated or truncated
            k += 1
        out.cost = cost
        if fresh:
            env.close()
        else:
            self.episodes_run += 1
            self.epochs_run += k - start
        return out

    def fresh_cost(self, plan: frozenset[int], deep: frozenset[int] = frozenset()) -> float:
        """The plan's cost on a fresh ``reset(seed)`` episode (no snapshot)."""
        return self.run(plan, fresh=True, deep=deep).cost


def rule_epochs(
    env_spec: EnvSpecV1, seed: int, params: dict[str, Any], kind: str = "condition"
) -> tuple[list[int], float]:
    """The epochs at which the rule ``kind`` with ``params`` possesses, and its episode cost.

    ``kind``: a condition-family rule (``condition`` or ``condition_horizon``), whose recipe
    at a possession is :func:`agents.rules_v1.possession_action`'s.
    """
    if kind not in RECIPE_KINDS:
        raise ValueError(f"rule kind = {kind!r}: hindsight plans need one of {RECIPE_KINDS}")
    record = run_episode(Plan(kind, kind, params), seed, env_spec)
    return record["possession_epochs"], record["total_cost"]


Moves = Iterator[tuple[frozenset[int], frozenset[int]]]


def _moves(
    plan: frozenset[int], deep: frozenset[int], n_epochs: int, add_every: int, toggle: bool
) -> Moves:
    """Plans ``(epochs, deep epochs)`` one move away, in the order tried.

    A possession left out, its recipe toggled (``toggle``), moved by :data:`SHIFTS` (keeping
    its recipe), one added (the rule's recipe).
    """
    for k in sorted(plan):
        yield plan - {k}, deep - {k}
    if toggle:
        for k in sorted(plan):
            yield plan, deep ^ {k}
    for shift in SHIFTS:
        for k in sorted(plan):
            moved = k + shift
            if 0 <= moved < n_epochs and moved not in plan:
                yield (plan - {k}) | {moved}, (deep - {k}) | ({moved} if k in deep else set())
    for k in range(0, n_epochs, add_every):
        if k not in plan:
            yield plan | {k}, deep


def _neighbours(plan: frozenset[int], n_epochs: int, add_every: int) -> Iterator[frozenset[int]]:
    """Plans one move away: a possession left out, moved by :data:`SHIFTS`, one added."""
    return (p for p, _ in _moves(plan, frozenset(), n_epochs, add_every, toggle=False))


def hindsight_search(
    episode: TimedEpisode,
    start: Sequence[int],
    *,
    max_episodes: int = 60,
    add_every: int = 4,
    start_deep: Sequence[int] = (),
    progress: Callable[[int, float], Any] | None = None,
) -> dict[str, Any]:
    """The cheapest plan found by first-improvement local search from ``start``.

    Args:
        episode: the seeded episode.
        start: possession epochs to start from (the tuned rule's on this episode).
        max_episodes: episodes (full or resumed) the search may run, the start's included.
        add_every: a possession may be added at every this-many-th epoch (0, k, 2k, …).
        start_deep: the start's possessions done with the deep recipe. Where the episode has a
            deep recipe, the search also toggles each possession's recipe.
        progress: ``progress(episodes_run, best_cost)`` after every episode.

    Returns:
        ``start`` (epochs, deep_epochs, cost, safety_end), ``best`` (epochs, deep_epochs,
        cost as run in the search, ``fresh_cost`` from a new ``reset``, safety_end),
        ``moves`` (accepted plans in order), ``episodes_run``, ``epoch_steps_run`` (env
        steps run, the resumes' shared prefixes not counted), ``converged`` (no neighbour
        cheaper), ``wall_s``.

    Raises:
        ValueError: ``max_episodes`` < 1, ``add_every`` < 1, or a start epoch out of range.
    """
    if max_episodes < 1 or add_every < 1:
        raise ValueError(f"max_episodes = {max_episodes}, add_every = {add_every}: must be ≥ 1")
    bad = [k for k in start if not 0 <= k < episode.n_epochs]
    if bad:
        raise ValueError(f"start epochs {bad} outside 0 … {episode.n_epochs - 1}")
    t0 = time.perf_counter()
    runs0, epochs0 = episode.episodes_run, episode.epochs_run
    budget = runs0 + max_episodes
    toggle = episode.deep_work_deviation_mm is not None
    best = episode.run(frozenset(start), deep=frozenset(start_deep))
    first = best
    moves: list[dict[str, Any]] = []
    converged = False
    while episode.episodes_run < budget:
        for plan, deep in _moves(best.plan, best.deep, episode.n_epochs, add_every, toggle):
            if episode.episodes_run >= budget:
                break
            trial = episode.run(plan, base=best, deep=deep)
            if progress is not None:
                progress(episode.episodes_run - runs0, min(best.cost, trial.cost))
            if trial.cost < best.cost:
                best = trial
                moves.append(
                    {
                        "epochs": sorted(best.plan),
                        "deep_epochs": sorted(best.deep),
                        "cost": best.cost,
                    }
                )
                break
        else:
            converged = True
            break
    return {
        "start": {
            "epochs": sorted(first.plan),
            "deep_epochs": sorted(first.deep),
            "cost": first.cost,
            "safety_end": first.safety_end,
        },
        "best": {
            "epochs": sorted(best.plan),
            "deep_epochs": sorted(best.deep),
            "possessions": best.possessions,
            "cost": best.cost,
            "fresh_cost": episode.fresh_cost(best.plan, best.deep),
            "safety_end": best.safety_end,
        },
        "moves": moves,
        "episodes_run": episode.episodes_run - runs0,
        "epoch_steps_run": episode.epochs_run - epochs0,
        "converged": converged,
        "wall_s": time.perf_counter() - t0,
    }
