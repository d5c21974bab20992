"""Run the long-term no-maintenance baseline into a folder, resumably.

Each finished iteration is written at once (CSV row, profiles, then the checkpoint, then the
summary), so a killed run loses at most the iteration in progress; ``resume=True`` continues
from the checkpoint and ends with the same numbers as an uninterrupted run.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from track_env.io.results import (
    RunFolder,
    atomic_write_json,
    atomic_write_npz,
    config_fingerprint,
    git_commit,
)
from track_env.physics.longterm import IterationRecord, LongTermSimulation, LongTermState
from track_env.physics.params import ScenarioConfig
from track_env.physics.validation import ConfigError

logger = logging.getLogger(__name__)


class RunExistsError(FileExistsError):
    """The output folder already holds a run and neither resume nor overwrite was asked for.

    Attributes:
        folder: the folder.
        reason: what was found there (e.g. "12 finished iterations").
    """

    def __init__(self, folder: Path, reason: str) -> None:
        super().__init__(f"{folder} already holds a run ({reason})")
        self.folder = folder
        self.reason = reason


def _existing_run(folder: RunFolder) -> str | None:
    """What in ``folder`` shows an earlier run, or ``None`` when it holds none."""
    n_rows = len(folder.rows())
    if n_rows:
        return f"{n_rows} finished iteration{'s' if n_rows != 1 else ''}"
    for path in (folder.checkpoint, folder.run_file, folder.summary):
        if path.is_file():
            return path.name
    return None


@dataclass(frozen=True)
class BaselineOutcome:
    """What a baseline run produced."""

    folder: Path
    iterations: int
    years: float
    resumed_from: int
    final_indices: dict[str, float]
    wall_time_s: float


def _save_state(folder: RunFolder, state: LongTermState, fingerprint: str) -> None:
    atomic_write_npz(
        folder.checkpoint,
        iteration=np.array(state.iteration),
        passes=np.array(state.passes),
        strain=state.strain,
        reference_strain=state.reference_strain,
        lift=state.lift,
        shims=state.shims,
        fingerprint=np.array(fingerprint),
    )


def _load_state(folder: RunFolder) -> tuple[LongTermState, str]:
    with np.load(folder.checkpoint) as z:
        state = LongTermState(
            iteration=int(z["iteration"]),
            passes=float(z["passes"]),
            strain=z["strain"].copy(),
            reference_strain=z["reference_strain"].copy(),
            lift=z["lift"].copy(),
            shims=z["shims"].copy(),
        )
        return state, str(z["fingerprint"])


def _profiles(sim: LongTermSimulation, record: IterationRecord) -> dict[str, np.ndarray]:
    env = record.pass_result.envelopes
    return {
        "years": np.array(record.years),
        "passes": np.array(record.passes),
        "spring_x_m": sim.system.layout.spring_x,
        "fastener_x_m": sim.system.layout.fastener_x,
        "settlement_m": record.settlement_m,
        "total_settlement_m": record.total_settlement_m,
        "rail_profile_m": record.rail_profile_m,
        "gap_m": record.gap_m,
        "driving_stress_Pa": record.driving_stress_Pa,
        "subgrade_pressure_max_Pa": env["subgrade_pressure_max_Pa"],
        "subgrade_pressure_min_Pa": env["subgrade_pressure_min_Pa"],
        "fastener_force_max_N": env["fastener_force_max_N"],
        "static_rail_before_m": env["static_rail_m"],
    }


def run_baseline(
    config: ScenarioConfig,
    out_dir: str | Path,
    *,
    years: float | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[IterationRecord], None] | None = None,
    stop_after: int | None = None,
) -> BaselineOutcome:
    """Run (or resume) the long-term baseline of ``config`` into ``out_dir``.

    Args:
        config: scenario with a ``longterm`` section.
        out_dir: output folder (created).
        years: horizon in years (default: the config's ``longterm.loop.horizon_years``).
        resume: continue from the folder's checkpoint if its run had the same settings.
        overwrite: replace a run already in the folder (without it, and without ``resume``,
            a folder holding a run is refused).
        progress: called with every finished iteration's record.
        stop_after: stop after this many iterations in this call (partial runs, tests).

    Raises:
        RunExistsError: the folder holds a run and neither ``resume`` nor ``overwrite``.
        FileNotFoundError: ``resume`` but the folder has no checkpoint to continue from.
        ConfigError: ``resume`` but the folder's run had other settings.
    """
    t0 = time.perf_counter()
    folder = RunFolder(out_dir)
    # refuse before building the simulation (its reference pass takes seconds)
    if resume and not folder.checkpoint.is_file():
        found = "does not exist" if not folder.path.exists() else "has no checkpoint.npz"
        raise FileNotFoundError(
            f"{folder.path} {found}: nothing to resume (start a fresh run without resume)"
        )
    if not resume and not overwrite and (found := _existing_run(folder)) is not None:
        raise RunExistsError(folder.path, found)
    sim = LongTermSimulation(config)
    horizon = sim.params.loop.horizon_years if years is None else float(years)
    fingerprint = config_fingerprint(config, years=horizon)
    state: LongTermState | None = None
    resumed_from = 0
    if resume:
        state, saved = _load_state(folder)
        if saved != fingerprint or folder.fingerprint() != fingerprint:
            raise ConfigError(
                "resume",
                str(folder.path),
                "a folder whose run.json has the same resolved config and horizon "
                "(settings differ: start a fresh run without --resume or use another --out)",
            )
        folder.truncate_rows(state.iteration)
        resumed_from = state.iteration
        then = json.loads(folder.run_file.read_text()).get("git_commit")
        now = git_commit()
        if then and now and then != now:
            # the fingerprint covers the configuration, not the code
            logger.warning("resuming a run started at commit %s with code at %s", then, now)
    else:
        folder.create(config, fingerprint, {"years": horizon})
    state = sim.initial_state() if state is None else state
    done_here = 0
    last: IterationRecord | None = None
    for record, new_state in sim.run(state, years=horizon):
        folder.append_row(record.row())
        folder.write_profiles(record.iteration, **_profiles(sim, record))
        _save_state(folder, new_state, fingerprint)
        state, last = new_state, record
        _write_summary(folder, sim, state, horizon, record, finished=False)
        if progress is not None:
            progress(record)
        done_here += 1
        if stop_after is not None and done_here >= stop_after:
            break
    finished = state.passes >= sim.horizon_passes(horizon) * (1 - 1e-12)
    final: dict[str, float] = {}
    if finished and done_here == 0 and folder.summary.is_file():
        # resumed a run that had already finished: nothing new, keep its summary
        final = json.loads(folder.summary.read_text()).get("final_indices") or {}
    elif finished:
        final = sim.final_pass(state).indices
        _write_summary(folder, sim, state, horizon, last, finished=True, final=final)
    return BaselineOutcome(
        folder=folder.path,
        iterations=state.iteration,
        years=sim.years(state.passes),
        resumed_from=resumed_from,
        final_indices=final,
        wall_time_s=time.perf_counter() - t0,
    )


def _write_summary(
    folder: RunFolder,
    sim: LongTermSimulation,
    state: LongTermState,
    horizon: float,
    record: IterationRecord | None,
    *,
    finished: bool,
    final: dict[str, float] | None = None,
) -> None:
    rows = folder.rows()
    reference = sim.reference_settlement(state)
    relative_max = float(np.max(sim.settlement(state)))
    summary: dict[str, Any] = {
        "scenario": sim.config.name,
        "numerics": sim.config.numerics.name,
        "horizon_years": horizon,
        "finished": finished,
        "iterations": state.iteration,
        "years": sim.years(state.passes),
        "passes": state.passes,
        "reference_stress_kPa": sim.reference_stress / 1e3,
        # the model profile is relative to the undisturbed line; a surveyor measures it plus
        # the line's uniform settlement (the relative maximum can fall while all settle)
        "reference_settlement_mm": reference * 1e3,
        "max_relative_settlement_mm": relative_max * 1e3,
        "max_surveyed_settlement_mm": (relative_max + reference) * 1e3,
        "initial_indices": {k[5:]: v for k, v in rows[0].items() if k.startswith("pass_")}
        if rows
        else {},
    }
    if record is not None:
        summary["last_iteration"] = record.row()
    if final is not None:
        summary["final_indices"] = final
    atomic_write_json(folder.summary, summary)
