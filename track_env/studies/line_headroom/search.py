"""Hindsight on the line: the cheapest possession timing and per-site recipes of one episode.

For one seeded episode of the line environment this searches open-loop plans "at these
decision epochs, a possession treating these sites with these recipes" for the cheapest,
knowing the whole episode (hidden traffic, settlement events, measurement noise): a
clairvoyant reference, not a policy. The plan is a set of treatments ``(epoch, site,
recipe)``; the possessions are the epochs that hold one. The env is the judge of every plan:
it fills each possession worst first within the capacity and the budget, imposes the speed
restrictions and charges every cost, so a plan that asks for more than the resources allow is
charged what the env makes of it. Inspections are never planned (knowing the episode, a
survey tells nothing).

Local search, first improvement, from a start plan (a tuned rule's treatments on that
episode): the neighbours of the current plan are run in turn and the first cheaper one is
taken, until none is cheaper or the declared budget of episodes is spent. Neighbours, by
kind and in this order: a treatment left out; its recipe changed; moved onto the nearest
other possession before or after it (one closure cost instead of two); moved by
:data:`SHIFTS` epochs; and, before each speed restriction of the current plan's episode, the
restricted site treated one or two epochs earlier (grout-lift + re-shim) or at the
possession before it. A move that did not pay is not tried again on later plans unless a
move at its site has been taken since ("don't look" marks), so the budget spreads over the
whole episode instead of re-trying the first treatments after every improvement.
The search is bounded by its budget, so its cost is an upper bound on the episode's best
plan and its saving over a rule a lower bound on what knowing the episode is worth.

Every episode runs on a fresh env sharing one memo of passes
(:mod:`track_env.physics.pass_cache`): a neighbour re-runs only the passes its change alters
(the sites it touches, from the epoch it changes on), and its cost is exactly what a fresh
env gives.

Life-cycle cost: sum of the line's cost terms (:data:`track_env.env.line.COST_TERMS`) over
the episode, in the config's currency unit, undiscounted.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from track_env.env.line import COST_TERMS, TrackMaintenanceLineEnv
from track_env.env.observation import CAMPAIGN_NONE, CAMPAIGN_POSSESSION
from track_env.env.site import Recipe

__all__ = [
    "SHIFTS",
    "LineRun",
    "Treatment",
    "line_hindsight_search",
    "run_open_loop",
    "run_policy",
]

SHIFTS = (1, 2, 4, -1, -2, -4)
"""Epochs a treatment is moved by, in the order tried (later first) [A]."""

RECIPES_TRIED = (Recipe.LIFT_RESHIM, Recipe.RESHIM, Recipe.GROUT)
"""Recipes a treatment may be changed to, in the order tried."""

Treatment = tuple[int, int, int]
"""``(epoch, site, recipe)``: at decision epoch ``epoch`` (0 = the first step), a possession
treats ``site`` with ``recipe`` (:class:`~track_env.env.site.Recipe`)."""


@dataclass
class LineRun:
    """One episode of a plan and what the env made of it.

    Attributes:
        cost: life-cycle cost (sum of the cost terms).
        costs: each ``cost_<term>`` summed over the episode.
        treated: the treatments the env carried out (deferred ones left out).
        restricted: ``(steps, K)`` whether each site ran restricted during each step.
        steps: steps run; ``safety_end``: whether the episode ended for safety.
    """

    cost: float
    costs: dict[str, float]
    treated: list[Treatment]
    restricted: np.ndarray
    steps: int
    safety_end: bool
    possessions: int = 0
    requested: list[Treatment] = field(default_factory=list)


def _episode(
    env: TrackMaintenanceLineEnv, seed: int, act: Callable[[Any, int], np.ndarray]
) -> LineRun:
    obs, info = env.reset(seed=int(seed))
    costs = {f"cost_{k}": 0.0 for k in COST_TERMS}
    treated: list[Treatment] = []
    requested: list[Treatment] = []
    restricted = []
    steps = possessions = 0
    done = False
    while not done:
        action = np.asarray(act(obs, steps), dtype=np.int64).reshape(-1)
        before = list(info["restricted"])
        obs, _, terminated, truncated, info = env.step(action)
        for key in costs:
            costs[key] += float(info[key])
        if info["campaign"] == CAMPAIGN_POSSESSION:
            possessions += 1
            for k in range(env.n_sites):
                if action[1 + k] != Recipe.NOTHING:
                    requested.append((steps, k, int(action[1 + k])))
            treated.extend((steps, k, int(action[1 + k])) for k in info["treated"])
        # a site ran restricted in this step if it entered it restricted and was not treated,
        # or was restricted during it (a pass past the unloading limit)
        now = [
            (b and k not in info["treated"]) or r
            for k, (b, r) in enumerate(zip(before, info["restricted"], strict=True))
        ]
        restricted.append(now)
        steps += 1
        done = terminated or truncated
    return LineRun(
        cost=math.fsum(costs.values()),
        costs=costs,
        treated=sorted(treated),
        restricted=np.array(restricted, dtype=bool).reshape(steps, env.n_sites),
        steps=steps,
        safety_end=bool(costs["cost_safety"] > 0.0),
        possessions=possessions,
        requested=sorted(requested),
    )


def run_policy(env: TrackMaintenanceLineEnv, seed: int, policy: Any) -> LineRun:
    """One episode of a closed-loop ``policy`` (SB3 ``predict``, given the env's masks)."""
    state = [None]

    def act(obs: Any, step: int) -> np.ndarray:
        start = np.array([step == 0])
        action, state[0] = policy.predict(
            obs, state=state[0], episode_start=start, action_masks=env.action_masks()
        )
        return action

    return _episode(env, seed, act)


def plan_actions(plan: list[Treatment], n_sites: int) -> dict[int, np.ndarray]:
    """The actions of an open-loop plan, by epoch (epochs without a treatment: nothing)."""
    out: dict[int, np.ndarray] = {}
    for epoch, site, recipe in plan:
        a = out.setdefault(epoch, np.array([CAMPAIGN_POSSESSION] + [0] * n_sites))
        a[1 + site] = recipe
    return out


def run_open_loop(env: TrackMaintenanceLineEnv, seed: int, plan: list[Treatment]) -> LineRun:
    """One episode of an open-loop plan of treatments (:data:`Treatment`)."""
    actions = plan_actions(plan, env.n_sites)
    nothing = np.array([CAMPAIGN_NONE] + [0] * env.n_sites)
    return _episode(env, seed, lambda obs, step: actions.get(step, nothing))


def _normal(plan: list[Treatment]) -> tuple[Treatment, ...]:
    """A plan as a canonical tuple: one treatment per (epoch, site), sorted."""
    seen: dict[tuple[int, int], int] = {}
    for epoch, site, recipe in plan:
        seen[(epoch, site)] = recipe
    return tuple(sorted((e, s, r) for (e, s), r in seen.items()))


Move = tuple[str, int, int, int]
"""A move's identity: ``(kind, epoch, site, argument)`` of the treatment it changes."""


def _neighbours(
    plan: tuple[Treatment, ...], run: LineRun, n_epochs: int
) -> Iterator[tuple[Move, str, tuple[Treatment, ...]]]:
    """Neighbouring plans, by kind of move: drops, recipes, joins, shifts, then pre-emptions.

    The kinds come in the order of what they usually save: a treatment that is not worth its
    cost, a cheaper recipe, one closure instead of two, a better time, an avoided restriction.
    """
    epochs = sorted({e for e, _, _ in plan})
    others = [(i, t, plan[:i] + plan[i + 1 :]) for i, t in enumerate(plan)]
    for _, (epoch, site, _), rest in others:
        yield ("drop", epoch, site, 0), f"drop {epoch}:{site}", rest
    for _, (epoch, site, recipe), rest in others:
        for other in RECIPES_TRIED:
            if other != recipe:
                yield (
                    ("recipe", epoch, site, int(other)),
                    f"recipe {epoch}:{site}={int(other)}",
                    _normal([*rest, (epoch, site, int(other))]),
                )
    for kind in ("join", "shift"):
        for _, (epoch, site, recipe), rest in others:
            taken = {(e, s) for e, s, _ in rest}
            if kind == "join":
                before = [e for e in epochs if e < epoch]
                after = [e for e in epochs if e > epoch]
                targets = before[-1:] + after[:1]
            else:
                targets = [epoch + shift for shift in SHIFTS]
            for to in targets:
                if 0 <= to < n_epochs and (to, site) not in taken and to != epoch:
                    yield (
                        (kind, epoch, site, to),
                        f"{kind} {epoch}:{site}→{to}",
                        _normal([*rest, (to, site, recipe)]),
                    )
    # restrictions of the current episode: pre-empt each spell's start
    steps, n_sites = run.restricted.shape
    taken = {(e, s) for e, s, _ in plan}
    for site in range(n_sites):
        spells = [
            t
            for t in range(steps)
            if run.restricted[t, site] and (t == 0 or not run.restricted[t - 1, site])
        ]
        for t in spells:
            for to in [t - 1, t - 2] + [e for e in epochs if e < t][-1:]:
                if 0 <= to and (to, site) not in taken:
                    add = (to, site, int(Recipe.LIFT_RESHIM))
                    yield (
                        ("pre-empt", t, site, to),
                        f"pre-empt {site}@{t}→{to}",
                        _normal([*plan, add]),
                    )


def line_hindsight_search(
    make_env: Callable[[], TrackMaintenanceLineEnv],
    seed: int,
    start: list[Treatment],
    budget: int,
    progress: Callable[[int, float], Any] | None = None,
) -> dict[str, Any]:
    """Local search over open-loop plans of one episode, from ``start``, within ``budget``.

    Args:
        make_env: a fresh env (sharing a pass memo, so neighbours re-run only what changes).
        seed: the episode's ``reset`` seed.
        start: the start plan (e.g. a tuned rule's treatments on this episode).
        budget: episodes the search may run, the start plan's included (declared).
        progress: called as ``progress(episodes_run, best_cost)`` after every episode.

    Returns:
        ``start_cost``, ``cost`` (the best plan's, from a fresh env), ``costs`` (its terms),
        ``plan`` (its treatments), ``possessions``, ``episodes`` (run, budget included),
        ``moves`` (the improving moves taken, in order), ``exhausted`` (no neighbour was cheaper
        before the budget ran out), ``wall_s``.

    Raises:
        ValueError: ``budget`` < 1.
    """
    if budget < 1:
        raise ValueError(f"budget = {budget}: the search needs at least the start plan's episode")
    t0 = time.perf_counter()
    env = make_env()
    n_epochs = int(round(env.line_config.horizon_years / env.line_config.decision_interval_years))
    best = _normal(start)
    best_run = run_open_loop(env, seed, list(best))
    best = _normal(best_run.treated)  # what the env did (deferred requests dropped)
    start_cost = best_run.cost
    episodes, moves, tried = 1, [], {best}
    failed: set[Move] = set()  # "don't look" marks: moves that did not pay, skipped later
    exhausted = False
    while episodes < budget:
        improved = False
        for move, label, plan in _neighbours(best, best_run, n_epochs):
            if plan in tried or move in failed:
                continue
            tried.add(plan)
            run = run_open_loop(make_env(), seed, list(plan))
            episodes += 1
            if progress is not None:
                progress(episodes, min(best_run.cost, run.cost))
            if run.cost < best_run.cost:
                moves.append({"move": label, "cost": run.cost})
                best, best_run, improved = _normal(run.treated), run, True
                tried.add(best)
                # the changed site's moves may pay now; the other sites' marks stay
                failed = {m for m in failed if m[2] != move[2]}
                break
            failed.add(move)
            if episodes >= budget:
                break
        if not improved:
            exhausted = episodes < budget
            break
    fresh = run_open_loop(make_env(), seed, list(best))
    return {
        "start_cost": start_cost,
        "cost": fresh.cost,
        "search_cost": best_run.cost,
        "costs": fresh.costs,
        "plan": [list(t) for t in best],
        "possessions": fresh.possessions,
        "episodes": episodes,
        "moves": moves,
        "exhausted": exhausted,
        "wall_s": time.perf_counter() - t0,
    }
