"""Run a calibrated combination over the seven paper scenarios and judge the findings.

Per combination: :func:`calibrate` on the flat track, then each scenario's baseline (the
paper-baseline study's :func:`run_scenario`, one resumable folder per scenario under
``out/<combination>/``), then the one findings criterion, :func:`findings`. A combination's
summary (calibration, verdicts per scenario, the full findings) is written as
``out/<combination>/summary.json`` when it is complete; with ``resume`` a complete summary of
the same numerics, horizon and scenarios is reused as it stands (its runs are not reopened, so
a sweep continues even after a config key was added, which changes the runs' fingerprints).
"""

from __future__ import annotations

import dataclasses
import json
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from track_env.io.config_loader import load_config
from track_env.io.results import RunFolder, atomic_write_json
from track_env.studies.paper_baseline import SCENARIOS, findings, run_scenario
from track_env.studies.paper_baseline.findings import Findings
from track_env.studies.settlement_sensitivity.calibration import Calibration, calibrate
from track_env.studies.settlement_sensitivity.combinations import Combination, configure

__all__ = ["SUMMARY_FILE", "run_combination", "table_lines", "verdicts"]

logger = logging.getLogger(__name__)

SUMMARY_FILE = "summary.json"
"""A finished combination's summary inside its folder."""


def verdicts(found: Findings) -> dict[str, dict[str, Any]]:
    """Per cosine scenario: finding 1 (small?), 2 (holds for the set), 3 (responses down/up)."""
    f2 = found.evolution.every_severe_gap_above_every_other
    out: dict[str, dict[str, Any]] = {}
    for inc in found.small_increments.per_scenario:
        _, res = found.scenario(inc.scenario)
        entry: dict[str, Any] = {
            "f1_small": inc.small,
            "f1_ratio": inc.ratio,
            "severe_gap": inc.severe_gap,
            "f2_severe_evolve_most": f2,
        }
        if res is not None:
            signs = list(res.signs.values())
            entry["f3_down"] = signs.count("down")
            entry["f3_up"] = signs.count("up")
            entry["f3_up_keys"] = [k for k, s in res.signs.items() if s == "up"]
        out[inc.scenario] = entry
    return out


def run_combination(
    combo: Combination,
    numerics: str,
    years: float,
    out: Path,
    *,
    resume: bool = False,
    scenarios: Sequence[str] = SCENARIOS,
) -> dict[str, Any]:
    """Calibrate ``combo``, run its scenarios into ``out/<combo.name>/``, judge the findings.

    Args:
        combo: the settlement-law choices.
        numerics: ``fast`` or ``full``.
        years: horizon [years].
        out: the study folder.
        resume: continue unfinished scenario runs (and reuse finished ones).
        scenarios: scenario names (default: the seven paper scenarios).

    Returns:
        The combination's summary (also written to its folder).
    """
    folder = out / combo.name
    done = folder / SUMMARY_FILE
    if resume and done.exists():
        summary = json.loads(done.read_text())
        covered = set(summary["scenarios"]) | set(summary["unfinished_years"])
        if (
            summary["numerics"] == numerics
            and summary["years"] == years
            and covered == set(scenarios)
        ):
            logger.info("%s: finished before, summary reused", combo.name)
            return summary
    flat = load_config("flat", numerics=numerics)
    cal: Calibration = calibrate(flat, combo)
    logger.info("%s: strength scale %.4f", combo.name, cal.strength_scale)
    results = []
    unfinished: dict[str, float] = {}
    for name in scenarios:
        cfg = configure(load_config(name, numerics=numerics), combo, cal.strength_scale)
        try:
            results.append(
                run_scenario(name, numerics, years, folder / name, resume=resume, config=cfg)
            )
        except RuntimeError:
            # a runaway loop hits max_iterations before the horizon: record how far it got
            # and judge the findings without it (a rerun with --resume stops there again)
            rows = RunFolder(folder / name).rows()
            unfinished[name] = float(rows[-1]["years"]) if rows else 0.0
            logger.warning("%s/%s: stopped at %.3g years", combo.name, name, unfinished[name])
    found = findings(results)
    summary = {
        "combination": dataclasses.asdict(combo),
        "name": combo.name,
        "numerics": numerics,
        "years": years,
        "calibration": dataclasses.asdict(cal),
        "verdicts": verdicts(found),
        "unfinished_years": unfinished,
        "findings": found.to_json(),
        "scenarios": {r.scenario: {"initial": r.initial, "final": r.final} for r in results},
    }
    atomic_write_json(folder / SUMMARY_FILE, summary)
    return summary


def _cell(v: dict[str, Any]) -> str:
    """One table cell: F1 ✓/✗ (ratio) · F3 down/up counts."""
    f1 = "✓" if v["f1_small"] else "✗"
    cell = f"{f1} {v['f1_ratio']:.3f}"
    if "f3_down" in v:
        cell += f" · {v['f3_down']}↓{v['f3_up']}↑"
    return cell


def table_lines(summaries: Sequence[dict[str, Any]]) -> list[str]:
    """Markdown table: combination × (calibration, F2, per-scenario F1 and F3)."""
    names = [s for s in SCENARIOS if s != "flat"]
    short = [n.replace("cosine_", "").replace("_", " ") for n in names]
    lines = [
        "| combination | k | flat 30 y / 100 y [mm] | F2 | " + " | ".join(short) + " |",
        "|---" * (4 + len(names)) + "|",
    ]
    for s in summaries:
        cal, v = s["calibration"], s["verdicts"]
        f2 = "✓" if next(iter(v.values()))["f2_severe_evolve_most"] else "✗"
        stopped = s.get("unfinished_years", {})
        cells = [
            _cell(v[n])
            if n in v
            else f"runaway (stopped at {stopped[n]:.2g} y)"
            if n in stopped
            else "–"
            for n in names
        ]
        lines.append(
            f"| {s['name']} | {cal['strength_scale']:.3f} | {cal['settlement_30y_mm']:.2f} / "
            f"{cal['settlement_design_life_mm']:.2f} | {f2} | " + " | ".join(cells) + " |"
        )
    lines += [
        "",
        "F1: ✓ = max |Δ profile| ≤ 5 % of the initial amplitude (the ratio shown); F2: every case",
        "with an initial gap ≥ 1 mm changes more than every other; F3: of the 8 responses of a",
        "gapped case, how many fell (↓) and rose (↑) between the first and the final pass.",
    ]
    return lines
