"""Wall time of a 30-year no-maintenance baseline: full fidelity vs the fast preset.

Runs ``track_env.baseline.run_baseline`` (the resumable run folder, in a temporary directory,
so the file writing is included) once with the ``full`` and once with the ``fast`` numerics,
after compiling the kernel, and reports wall time, iterations, seconds per iteration and the
time of one pass (median of a few, for the share of the loop spent in passes). Target: the
fast baseline takes ≤ 60 s.

    python scripts/benchmark_baseline.py                     # table
    python scripts/benchmark_baseline.py --json              # JSON on stdout
    python scripts/benchmark_baseline.py --json results/benchmark_baseline.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

from track_env.baseline import run_baseline
from track_env.io.config_loader import load_config
from track_env.io.results import RunFolder, atomic_write_json, jsonable
from track_env.physics import TrackSystem

FAST_TARGET_S = 60.0
"""Largest acceptable wall time of the fast 30-year baseline [s]."""


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def pass_time(config, repeat: int = 3) -> float:
    """Median wall time of one pass over the initial state [s] (kernel compiled first)."""
    system = TrackSystem(config)
    system.run_pass(n_steps=10)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        system.run_pass()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def time_baseline(scenario: str, numerics: str, years: float) -> dict:
    """One baseline run of ``scenario`` with ``numerics``; timings and counts."""
    cfg = load_config(scenario, numerics=numerics)
    t_pass = pass_time(cfg)  # also compiles
    _log(f"{numerics}: one pass {t_pass:.3f} s; running {years:g} years ...")
    with tempfile.TemporaryDirectory(prefix="benchmark_baseline_") as tmp:
        t0 = time.perf_counter()
        outcome = run_baseline(cfg, Path(tmp) / "run", years=years)
        wall = time.perf_counter() - t0
        last = RunFolder(Path(tmp) / "run").rows()[-1]
    n = outcome.iterations
    _log(f"{numerics}: {n} iterations, {wall:.1f} s")
    lay = TrackSystem(cfg).layout
    return {
        "numerics": numerics,
        "wall_time_s": wall,
        "iterations": n,
        "s_per_iteration": wall / n,
        "s_per_pass": t_pass,
        "passes_share": min(1.0, (n + 2) * t_pass / wall),  # n passes + reference + final
        "years": outcome.years,
        "model_length_m": lay.length,
        "rail_modes": lay.rail_modes,
        "time_step_s": cfg.numerics.time_step,
        "final_max_settlement_mm": last["max_settlement_mm"],
        "final_max_total_settlement_mm": last["max_total_settlement_mm"],
        "final_indices": outcome.final_indices,
    }


def benchmark(scenario: str, years: float) -> dict:
    """Full and fast baselines of ``scenario``; JSON-ready dict."""
    full = time_baseline(scenario, "full", years)
    fast = time_baseline(scenario, "fast", years)

    def final(run: dict) -> dict[str, float]:
        keys = ("wheel_rail_force_max_kN", "subgrade_stress_max_kPa", "unsupported_length_m")
        return {
            "max_settlement_mm": run["final_max_settlement_mm"],
            "max_total_settlement_mm": run["final_max_total_settlement_mm"],
            **{k: run["final_indices"][k] for k in keys},
        }

    a, b = final(full), final(fast)
    diff = {k: (b[k] - v) / abs(v) if v else 0.0 for k, v in a.items()}
    return {
        "scenario": scenario,
        "years": years,
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
        "full": full,
        "fast": fast,
        "speedup_fast_vs_full": full["wall_time_s"] / fast["wall_time_s"],
        "fast_target_s": FAST_TARGET_S,
        "fast_meets_target": fast["wall_time_s"] <= FAST_TARGET_S,
        "fast_final_rel_diff_vs_full": diff,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="cosine_l20m_a10mm")
    parser.add_argument("--years", type=float, default=30.0)
    parser.add_argument(
        "--json",
        nargs="?",
        const="-",
        default=None,
        metavar="PATH",
        help="JSON to PATH (no PATH: stdout instead of the table)",
    )
    args = parser.parse_args()
    out = benchmark(args.scenario, args.years)
    # strict JSON: a non-finite number (e.g. an inf relative change) is written as null
    blob = json.dumps(jsonable(out), indent=2, allow_nan=False)
    if args.json == "-":
        print(blob)
        return
    print(f"{args.scenario}, {args.years:g} years, {out['machine']['cpus']} CPUs")
    for name in ("full", "fast"):
        r = out[name]
        print(
            f"  {name:4s}: {r['wall_time_s']:7.1f} s, {r['iterations']} iterations, "
            f"{r['s_per_iteration']:.3f} s/iteration ({r['s_per_pass']:.3f} s/pass, passes "
            f"{100 * r['passes_share']:.0f} % of the time)"
        )
    print(
        f"  fast is {out['speedup_fast_vs_full']:.1f}x faster; target ≤ {FAST_TARGET_S:g} s: "
        f"{'met' if out['fast_meets_target'] else 'NOT met'}"
    )
    for k, v in out["fast_final_rel_diff_vs_full"].items():
        print(f"  fast vs full, final {k}: {100 * v:+.2f} %")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(Path(args.json), out)


if __name__ == "__main__":
    main()
