"""Fast vs full numerics on the seven paper scenarios: headline indices of one pass, read only.

For each scenario (flat and the six cosine settlement waves) runs one pass at 350 km/h with
``numerics="full"`` and with ``"fast"``, and again with the fast preset's run-in raised
(an overridden ``NumericsParams`` through ``dataclasses.replace``; ``configs/numerics/fast.yaml``
is left alone), and reports the relative difference (fast − full) / |full| of every headline
index and the seconds per pass. A last variant runs ``full`` with its settlement wave moved by
less than half a spring bay to the position fast's wave has within a bay of the support grid
(``full_at_fast_wave_phase``): it separates the run-in's start-up transient from the wave's
place on the discrete supports. A study for issue 10 item 0 (bring ``fast`` within 5 % of
``full``); the figures are printed, nothing is written.

    python scripts/fast_vs_full.py --json
    python scripts/fast_vs_full.py --run-in 10 20 30     # table
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

from track_env.io.config_loader import load_config
from track_env.physics import ScenarioConfig, TrackSystem
from track_env.physics.layout import cosine_settlement, settlement_extent

SCENARIOS = (
    "flat",
    "cosine_l10m_a10mm",
    "cosine_l10m_a20mm",
    "cosine_l20m_a10mm",
    "cosine_l20m_a20mm",
    "cosine_l40m_a10mm",
    "cosine_l40m_a20mm",
)
HEADLINE = (
    "wheel_rail_force_max_kN",
    "wheel_rail_force_min_kN",
    "wheel_unloading_rate",
    "carbody_acceleration_max_ms2",
    "fastener_force_max_kN",
    "subgrade_stress_max_kPa",
    "rail_deflection_max_mm",
)
"""The headline indices of ``scripts/benchmark_pass.py``."""
TOLERANCE = 0.05
"""Issue 10 item 0: fast within 5 % of full on every headline index."""


def _pass(cfg: ScenarioConfig, speed_kmh: float, repeat: int, wave_shift: float = 0.0) -> dict:
    system = TrackSystem(cfg)
    cond = None
    if wave_shift:
        start = settlement_extent(cfg, system.layout)[0] + wave_shift
        cond = system.with_condition(
            settlement=cosine_settlement(
                system.layout.spring_x,
                cfg.settlement.amplitude_mm * 1e-3,
                cfg.settlement.wavelength,
                start,
            )
        )
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = system.run_pass(speed_kmh=speed_kmh, condition=cond)
        times.append(time.perf_counter() - t0)
    return {
        "indices": {k: result.indices[k] for k in HEADLINE},
        "s_per_pass": min(times),
        "steps": result.n_steps,
        "length_m": system.layout.length,
        "run_in_m": cfg.numerics.run_in,
        "wave_grid_phase": _wave_phase(cfg, system, wave_shift),
        "wave_shift_m": wave_shift,
    }


def _wave_phase(cfg: ScenarioConfig, system: TrackSystem, shift: float = 0.0) -> float | None:
    """Where the settlement wave starts within a bay of the spring grid (0 … 1), or None."""
    extent = settlement_extent(cfg, system.layout)
    if extent is None:
        return None
    lay = system.layout
    return float(((extent[0] + shift - lay.spring_x[0]) / lay.spring_spacing) % 1.0)


def _shift_to_phase(full_cfg: ScenarioConfig, fast_cfg: ScenarioConfig) -> float:
    """Shift [m] that puts full's wave at fast's position within a spring bay (|shift| ≤ ½ bay)."""
    full, fast = TrackSystem(full_cfg), TrackSystem(fast_cfg)
    p_full, p_fast = _wave_phase(full_cfg, full), _wave_phase(fast_cfg, fast)
    if p_full is None or p_fast is None:
        return 0.0
    d = (p_fast - p_full + 0.5) % 1.0 - 0.5
    return d * full.layout.spring_spacing


def _with_run_in(cfg: ScenarioConfig, run_in: float) -> ScenarioConfig:
    return cfg.replace(numerics=dataclasses.replace(cfg.numerics, run_in=run_in))


def study(speed_kmh: float, run_ins: list[float], repeat: int) -> dict:
    """Run the comparison; returns a JSON-ready dict."""
    TrackSystem(load_config("flat", numerics="fast")).run_pass(n_steps=10)  # compile
    out: dict = {"speed_kmh": speed_kmh, "tolerance": TOLERANCE, "scenarios": {}}
    variants = ["fast"] + [f"fast_run_in_{r:g}m" for r in run_ins] + ["full_at_fast_wave_phase"]
    for name in SCENARIOS:
        full_cfg = load_config(name, numerics="full")
        fast_cfg = load_config(name, numerics="fast")
        runs = {
            "full": _pass(full_cfg, speed_kmh, repeat),
            "fast": _pass(fast_cfg, speed_kmh, repeat),
        }
        for r, label in zip(run_ins, variants[1:-1], strict=True):
            runs[label] = _pass(_with_run_in(fast_cfg, r), speed_kmh, repeat)
        # full with its wave moved (< half a bay) to where fast's wave sits on the spring grid
        shift = _shift_to_phase(full_cfg, fast_cfg)
        runs[variants[-1]] = _pass(full_cfg, speed_kmh, repeat, wave_shift=shift)
        ref = runs["full"]["indices"]
        for label in variants:
            diff = {k: (runs[label]["indices"][k] - ref[k]) / abs(ref[k]) for k in HEADLINE}
            runs[label]["rel_diff_vs_full"] = diff
            worst = max(HEADLINE, key=lambda k: abs(diff[k]))
            runs[label]["worst"] = {"index": worst, "rel_diff": diff[worst]}
            runs[label]["speedup_vs_full"] = runs["full"]["s_per_pass"] / runs[label]["s_per_pass"]
        out["scenarios"][name] = runs
    out["all_within_tolerance"] = {
        label: all(
            abs(v) <= TOLERANCE
            for runs in out["scenarios"].values()
            for v in runs[label]["rel_diff_vs_full"].values()
        )
        for label in variants
    }
    return out


def _table(out: dict) -> None:
    short = [k.split("_max")[0].split("_min")[0][:10] for k in HEADLINE]
    for name, runs in out["scenarios"].items():
        print(f"\n{name}  (full {runs['full']['s_per_pass']:.3f} s/pass)")
        print(f"  {'variant':22s} " + " ".join(f"{s:>10s}" for s in short) + "   s/pass")
        for label, run in runs.items():
            if label == "full":
                continue
            cells = " ".join(f"{100 * run['rel_diff_vs_full'][k]:+9.2f}%" for k in HEADLINE)
            print(f"  {label:22s} {cells}   {run['s_per_pass']:.4f}")
    print(f"\nall within {100 * TOLERANCE:.0f} %: {out['all_within_tolerance']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed-kmh", type=float, default=350.0)
    parser.add_argument("--run-in", type=float, nargs="*", default=[10.0, 20.0, 30.0])
    parser.add_argument("--repeat", type=int, default=3, help="passes per variant (min time)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args()
    out = study(args.speed_kmh, args.run_in, args.repeat)
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
    else:
        _table(out)


if __name__ == "__main__":
    main()
