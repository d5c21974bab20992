"""Convergence of every pass index in time step, modes and subgrade-spring spacing.

Runs the default scenario with its numerics and with each accuracy knob refined, and prints
(or writes, ``--json``) the relative change of every index. Refining rail modes beyond the
fastener count raises the highest natural frequency, so those variants also shrink Δt to
stay stable (the change then includes the Δt effect, reported separately).

    python scripts/convergence_study.py --config cosine_l20m_a10mm --json results/convergence.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from track_env.io.config_loader import load_config
from track_env.physics import TrackSystem

VARIANTS: dict[str, dict[str, float]] = {
    "dt/2": {"time_step": 0.5},
    "dt/4": {"time_step": 0.25},
    "rail modes x2 (dt/4)": {"rail_modes_per_fastener": 2.0, "time_step": 0.25},
    "slab modes x2": {"slab_modes_per_metre": 2.0},
    "all modes x2 (dt/4)": {
        "rail_modes_per_fastener": 2.0,
        "slab_modes_per_metre": 2.0,
        "time_step": 0.25,
    },
    "subgrade springs x2": {"subgrade_springs_per_bay": 2.0},
    "subgrade springs x4": {"subgrade_springs_per_bay": 4.0},
}
"""Each variant multiplies the named numerics fields of the baseline by the factor."""


def refine(config, factors: dict[str, float]):
    """The scenario with the named numerics fields multiplied by their factors."""
    num = config.numerics
    changes = {}
    for key, factor in factors.items():
        value = getattr(num, key) * factor
        changes[key] = int(round(value)) if key == "subgrade_springs_per_bay" else value
    return config.replace(numerics=dataclasses.replace(num, **changes))


def study(config_name: str, numerics: str | None = None) -> dict:
    """Run the baseline and every variant; return indices and relative changes."""
    base_cfg = load_config(config_name, numerics=numerics)
    runs = {}
    for label, factors in {"baseline": {}, **VARIANTS}.items():
        cfg = refine(base_cfg, factors)
        system = TrackSystem(cfg)
        t0 = time.perf_counter()
        result = system.run_pass()
        runs[label] = {
            "wall_time_s": time.perf_counter() - t0,
            "rail_modes": system.layout.rail_modes,
            "slab_modes": system.layout.slab_modes,
            "n_springs": system.layout.n_springs,
            "time_step_s": cfg.numerics.time_step,
            "indices": result.indices,
        }
        print(f"  {label:24s} {runs[label]['wall_time_s']:6.2f} s", file=sys.stderr)
    base = runs["baseline"]["indices"]
    for run in runs.values():
        run["relative_change"] = {
            k: (v - base[k]) / abs(base[k]) if base[k] else 0.0 for k, v in run["indices"].items()
        }
    return {"scenario": config_name, "numerics": base_cfg.numerics.name, "runs": runs}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="cosine_l20m_a10mm")
    parser.add_argument("--numerics", default=None)
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args()
    out = study(args.config, args.numerics)
    keys = list(out["runs"]["baseline"]["indices"])
    labels = list(out["runs"])
    print(f"{'index':34s}" + "".join(f"{lab[:14]:>15s}" for lab in labels))
    for k in keys:
        row = f"{k:34s}{out['runs']['baseline']['indices'][k]:15.4g}"
        for lab in labels[1:]:
            row += f"{100 * out['runs'][lab]['relative_change'][k]:+14.2f}%"
        print(row)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
