"""Convergence of the long-term loop in the settlement threshold (physics/README.md §1).

Runs the no-maintenance loop (``LongTermSimulation`` directly, no output folder) of one
scenario with the largest settlement increment per iteration set to 0.2, 0.1, 0.05 and
0.025 mm, and reports the final maximum settlement (model profile, and total column), the
largest profile change, the final unsupported length and peak subgrade stress, iterations and
wall time, with the relative change of each halving. The criterion (issue): halving the
threshold changes the final maximum settlement by less than 3 %; checked for the default
0.1 mm (0.1 → 0.05 mm).

    python scripts/threshold_convergence.py --numerics fast --json results/threshold.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from track_env.io.config_loader import load_config
from track_env.io.results import atomic_write_json, jsonable
from track_env.physics import TrackSystem
from track_env.physics.longterm import LongTermSimulation

THRESHOLDS_MM = (0.2, 0.1, 0.05, 0.025)
"""Thresholds studied [mm], each half the one before."""

DEFAULT_MM = 0.1
"""The configured default threshold, whose halving the criterion checks [mm]."""

CRITERION = 0.03
"""Largest relative change of the final maximum settlement allowed per halving."""

REPORTED = (
    "max_settlement_mm",
    "max_total_settlement_mm",
    "max_abs_profile_change_mm",
    "unsupported_length_m",
    "subgrade_stress_max_kPa",
    "gap_max_mm",
    "wheel_rail_force_max_kN",
    "carbody_acceleration_max_ms2",
)
"""Final quantities compared between thresholds."""


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def with_threshold(config, threshold_mm: float):
    """``config`` with ``longterm.loop.threshold_mm`` replaced."""
    lt = config.longterm
    loop = dataclasses.replace(lt.loop, threshold_mm=threshold_mm)
    return config.replace(longterm=dataclasses.replace(lt, loop=loop))


def run_one(config, years: float) -> dict:
    """Run the loop to ``years`` and return the final quantities.

    Args:
        config: scenario with its ``longterm`` section.
        years: horizon [years].

    Returns:
        Final quantities (``REPORTED`` keys), iterations, years, wall time, the first
        iteration's ΔN and increment, and the reference stress.
    """
    t0 = time.perf_counter()
    sim = LongTermSimulation(config)
    state, record, first = sim.initial_state(), None, None
    for record, new_state in sim.run(sim.initial_state(), years=years):
        first = record if first is None else first
        state = new_state
    if record is None:
        raise RuntimeError("the loop made no iteration")
    final = sim.final_pass(state).indices
    row = record.row()
    s0 = sim.initial_settlement
    return {
        "max_settlement_mm": row["max_settlement_mm"],
        "max_total_settlement_mm": row["max_total_settlement_mm"],
        "max_abs_profile_change_mm": float(np.max(np.abs(record.settlement_m - s0))) * 1e3,
        "unsupported_length_m": final["unsupported_length_m"],
        "subgrade_stress_max_kPa": final["subgrade_stress_max_kPa"],
        "gap_max_mm": final["gap_max_mm"],
        "wheel_rail_force_max_kN": final["wheel_rail_force_max_kN"],
        "carbody_acceleration_max_ms2": final["carbody_acceleration_max_ms2"],
        "iterations": state.iteration,
        "years": sim.years(state.passes),
        "wall_time_s": time.perf_counter() - t0,
        "first_iteration_delta_passes": first.delta_passes,
        "first_iteration_increment_mm": first.row()["max_total_settlement_mm"],
        "reference_stress_Pa": sim.reference_stress,
    }


def _rel(new: float, old: float) -> float:
    if old == 0.0:
        return 0.0 if new == 0.0 else math.inf
    return (new - old) / abs(old)


def study(scenario: str, numerics: str | None, years: float) -> dict:
    """Run every threshold; return the runs and the relative change of each halving."""
    base = load_config(scenario, numerics=numerics)
    TrackSystem(base).run_pass(n_steps=10)  # compile the kernel outside the timings
    runs: dict[str, dict] = {}
    for t in THRESHOLDS_MM:
        _log(f"threshold {t} mm ...")
        out = run_one(with_threshold(base, t), years)
        runs[f"{t:g}"] = out
        _log(
            f"  {out['iterations']} iterations, {out['wall_time_s']:.1f} s, max settlement "
            f"{out['max_settlement_mm']:.4f} mm (total {out['max_total_settlement_mm']:.4f} mm)"
        )
    halvings = []
    for a, b in zip(THRESHOLDS_MM[:-1], THRESHOLDS_MM[1:], strict=True):
        ra, rb = runs[f"{a:g}"], runs[f"{b:g}"]
        halvings.append(
            {
                "from_mm": a,
                "to_mm": b,
                "relative_change": {k: _rel(rb[k], ra[k]) for k in REPORTED},
            }
        )
    default = next(h for h in halvings if h["from_mm"] == DEFAULT_MM)["relative_change"]
    verdict = {
        k: {"relative_change": default[k], "holds": abs(default[k]) < CRITERION}
        for k in ("max_settlement_mm", "max_total_settlement_mm", "max_abs_profile_change_mm")
    }
    return {
        "scenario": scenario,
        "numerics": base.numerics.name,
        "years": years,
        "thresholds_mm": list(THRESHOLDS_MM),
        "runs": runs,
        "halvings": halvings,
        "criterion": {
            "text": "halving the default threshold changes the final max settlement by < 3 %",
            "default_threshold_mm": DEFAULT_MM,
            "limit": CRITERION,
            "checks": verdict,
        },
    }


def report(out: dict) -> str:
    """Plain-text table of :func:`study`'s result."""
    lines = [
        f"threshold convergence: {out['scenario']} ({out['numerics']} numerics), "
        f"{out['years']:g} years",
        "",
    ]
    cols = [f"{t:g} mm" for t in out["thresholds_mm"]]
    lines.append(f"{'quantity':32s}" + "".join(f"{c:>12s}" for c in cols))
    for k in (*REPORTED, "iterations", "wall_time_s", "first_iteration_increment_mm"):
        vals = [out["runs"][f"{t:g}"][k] for t in out["thresholds_mm"]]
        lines.append(f"{k:32s}" + "".join(f"{v:12.5g}" for v in vals))
    lines += ["", "relative change of each halving:"]
    lines.append(
        f"{'quantity':32s}"
        + "".join(f"{h['from_mm']:g}→{h['to_mm']:g}".rjust(14) for h in out["halvings"])
    )
    for k in REPORTED:
        lines.append(
            f"{k:32s}"
            + "".join(f"{100 * h['relative_change'][k]:+13.2f}%" for h in out["halvings"])
        )
    crit = out["criterion"]
    lines += ["", f"criterion: {crit['text']} ({crit['default_threshold_mm']:g} mm → half):"]
    for k, v in crit["checks"].items():
        lines.append(
            f"  {k:30s} {100 * v['relative_change']:+.3f} %  "
            f"{'holds' if v['holds'] else 'does NOT hold'}"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="cosine_l10m_a20mm")
    parser.add_argument("--numerics", default="fast", help="numerics preset (fast, full)")
    parser.add_argument("--years", type=float, default=30.0)
    parser.add_argument(
        "--json",
        nargs="?",
        const="-",
        default=None,
        metavar="PATH",
        help="write the results as JSON to PATH (no PATH: stdout instead of the table)",
    )
    args = parser.parse_args()
    out = study(args.scenario, args.numerics, args.years)
    # strict JSON: a non-finite number (e.g. an inf relative change) is written as null
    blob = json.dumps(jsonable(out), indent=2, allow_nan=False)
    if args.json == "-":
        print(blob)
        return
    print(report(out))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(Path(args.json), out)


if __name__ == "__main__":
    main()
