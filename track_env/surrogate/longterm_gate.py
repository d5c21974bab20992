"""The surrogate's long-term gate: both 30-year runs of each paper scenario, resumable.

A do-nothing :class:`~track_env.physics.longterm.LongTermSimulation` per scenario on ``fast``
and on ``surrogate``, compared by :func:`track_env.surrogate.gates.compare_runs` (criteria and
tolerances are in :mod:`track_env.surrogate.gates`). Results are written one JSON line per
scenario as it finishes; a rerun skips the scenarios the file already holds for the same
settings (years, weights digest, long-term law) and refuses a file of other settings.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from track_env.surrogate.gates import (
    LONGTERM_TOLERANCE,
    PHYSICS_NUMERICS,
    SURROGATE_NUMERICS,
    compare_runs,
    gate_entry,
    surrogate_weights,
    weights_digest,
)

__all__ = ["LAW_BEFORE", "load_jsonl", "longterm_summary", "run_longterm", "run_longterm_gate"]


# --------------------------------------------------------------------------------------------
# The long-term gate
# --------------------------------------------------------------------------------------------


def run_longterm(
    scenario: str, numerics: str, years: float, longterm: str | None = None
) -> dict[str, Any]:
    """A do-nothing long-term run of one scenario and its final figures.

    Args:
        scenario: a ``configs/scenarios`` name.
        numerics: ``fast`` or ``surrogate``.
        years: service years of traffic.
        longterm: a ``configs/longterm`` law in place of the scenario's (None: the scenario's,
            i.e. the physics default); ``env_v1`` is the law the surrogate's env runs on.

    Returns:
        ``numerics``; ``settlement_max_mm`` (model profile, relative to the undisturbed line,
        downward positive), ``reference_settlement_mm`` (uniform part, not gated),
        ``gap_max_mm`` (static gap of the final condition); ``iterations``, ``years_reached``
        (< ``years`` if the loop's iteration cap stopped it); ``setup_s`` (model build and the
        flat reference pass), ``run_s`` (the loop), ``wall_s``; ``pass_model`` (the
        surrogate's counts of surrogate and fallback passes; ``None`` for the physics).
    """
    from track_env.io.config_loader import load_config  # noqa: PLC0415
    from track_env.physics.longterm import LongTermSimulation  # noqa: PLC0415

    t0 = time.perf_counter()
    sim = LongTermSimulation(load_config(scenario, numerics=numerics, longterm=longterm))
    t1 = time.perf_counter()
    state = sim.initial_state()
    for _, after in sim.run(state, years=years):
        state = after
    t2 = time.perf_counter()
    gap = sim.system.static_state(sim.condition(state)).gap
    stats = getattr(sim.pass_model, "stats", None)
    return {
        "numerics": numerics,
        "settlement_max_mm": float(np.max(sim.settlement(state))) * 1e3,
        "reference_settlement_mm": sim.reference_settlement(state) * 1e3,
        "gap_max_mm": float(np.max(gap)) * 1e3,
        "iterations": int(state.iteration),
        "years_reached": float(sim.years(state.passes)),
        "setup_s": t1 - t0,
        "run_s": t2 - t1,
        "wall_s": time.perf_counter() - t0,
        "pass_model": stats() if callable(stats) else None,
    }


Runner = Callable[[str, str, float, str | None], dict[str, Any]]

LAW_BEFORE = "env_v1"
"""The law of a record written before records named theirs (the physics default then)."""


def _scenario_record(
    scenario: str, years: float, digest: str, runner: Runner, law: str | None
) -> dict[str, Any]:
    physics = runner(scenario, PHYSICS_NUMERICS, years, law)
    surrogate = runner(scenario, SURROGATE_NUMERICS, years, law)
    return {
        "scenario": scenario,
        "years": float(years),
        "weights_sha256": digest,
        "longterm": law or "default",
        "physics": physics,
        "surrogate": surrogate,
        **compare_runs(physics, surrogate),
    }


def _run_task(task: tuple[str, float, str, Runner, str | None]) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits  # noqa: PLC0415

    with threadpool_limits(1):  # one BLAS thread per worker: workers share the cores
        return _scenario_record(*task)


def load_jsonl(path: str | Path) -> list[dict[str, Any]]:
    """The records of a JSONL file (none if absent); a cut-off last line is dropped.

    Raises:
        ValueError: a malformed line before the last.
    """
    p = Path(path)
    if not p.exists():
        return []
    lines = p.read_text(encoding="utf-8").splitlines()
    out = []
    for i, line in enumerate(lines):
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                break
            raise ValueError(f"{p}:{i + 1}: not a JSON record") from None
    return out


def run_longterm_gate(
    scenarios: Iterable[str],
    out_jsonl: str | Path,
    *,
    years: float = 30.0,
    digest: str | None = None,
    workers: int = 1,
    runner: Runner = run_longterm,
    progress: Callable[[dict[str, Any]], Any] | None = None,
    longterm: str | None = None,
) -> list[dict[str, Any]]:
    """Both runs of every scenario, one JSON line each as it finishes; finished ones skipped.

    Args:
        scenarios: scenario names.
        out_jsonl: the result file (created with its folder).
        years: service years of each run (30: the gate).
        digest: the surrogate weights' SHA-256 (default: of :func:`surrogate_weights`).
        workers: processes (1: this process); one scenario (both runs) per task, so both runs
            of a scenario are timed in the same process.
        runner: one run (:func:`run_longterm`; tests replace it).
        progress: called with each new record.
        longterm: the long-term law of both runs (:func:`run_longterm`; None: the default).

    Returns:
        The records of the file for these scenarios, in the order given.

    Raises:
        ValueError: ``years`` ≤ 0, ``workers`` < 1, or a file of other years, weights or law.
    """
    if not (math.isfinite(years) and years > 0.0):
        raise ValueError(f"years = {years!r} is invalid; allowed: > 0")
    if workers < 1:
        raise ValueError(f"workers = {workers!r} is invalid; allowed: ≥ 1")
    scenarios = list(scenarios)
    digest = digest or weights_digest(surrogate_weights())
    path = Path(out_jsonl)
    path.parent.mkdir(parents=True, exist_ok=True)
    records = load_jsonl(path)
    law = longterm or "default"
    for r in records:
        law_r = r.get("longterm", LAW_BEFORE)
        if r["years"] != float(years) or r["weights_sha256"] != digest or law_r != law:
            raise ValueError(
                f"{path} holds runs of other settings ({r['scenario']}: years {r['years']:g}, "
                f"weights {r['weights_sha256'][:12]}…, law {law_r}; this run: years "
                f"{years:g}, weights {digest[:12]}…, law {law}): use another output folder"
            )
    if path.exists():  # rewrite without a cut-off last line before appending
        path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    done = {r["scenario"] for r in records}
    tasks = [(s, float(years), digest, runner, longterm) for s in scenarios if s not in done]
    with path.open("a", encoding="utf-8") as fh:

        def write(rec: dict[str, Any]) -> None:
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
            records.append(rec)
            if progress is not None:
                progress(rec)

        if workers == 1 or len(tasks) <= 1:
            for task in tasks:
                write(_run_task(task))
        else:
            import multiprocessing as mp  # noqa: PLC0415

            with mp.get_context("spawn").Pool(min(workers, len(tasks))) as pool:
                for rec in pool.imap_unordered(_run_task, tasks):
                    write(rec)
    by = {r["scenario"]: r for r in records}
    return [by[s] for s in scenarios if s in by]


def longterm_summary(records: Sequence[Mapping[str, Any]], scenarios: Sequence[str]) -> dict:
    """The long-term gate over scenarios: the worst relative differences and met.

    Returns:
        ``complete`` (every scenario has a record), ``gates`` (``settlement`` and ``gap``:
        value = the largest |relative difference| over the scenarios (``None`` before any),
        limit, met — met only when complete), ``fallbacks`` (surrogate runs' fallback
        passes, summed) and ``surrogate_passes``.
    """
    have = {r["scenario"] for r in records}
    complete = all(s in have for s in scenarios)
    gates = {}
    for key in ("settlement", "gap"):
        if not records:  # nothing run yet: no value (strict JSON has no infinity)
            gates[key] = {"value": None, "limit": LONGTERM_TOLERANCE, "met": False}
            continue
        entry = gate_entry(max(abs(r[key]["rel_diff"]) for r in records), LONGTERM_TOLERANCE)
        entry["met"] = bool(entry["met"] and complete)
        gates[key] = entry
    counts = [r["surrogate"].get("pass_model") or {} for r in records]
    return {
        "complete": complete,
        "gates": gates,
        "fallbacks": int(sum(c.get("fallback", 0) for c in counts)),
        "verified": int(sum(c.get("verified", 0) for c in counts)),
        "surrogate_passes": int(sum(c.get("surrogate", 0) for c in counts)),
    }
