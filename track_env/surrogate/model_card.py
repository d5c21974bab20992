"""What a surrogate's weights were made from and where they may be used (plain types only).

The metadata saved inside the weights file (:func:`surrogate_meta`) holds the physics it
imitates — vehicle, track and the dynamic numerics, fingerprinted — the data it saw and the
ranges of its inputs over the training set. :func:`physics_mismatch` compares a model to it:
a different vehicle, track or numerics refuses the weights, and a state outside the ranges
(:func:`out_of_range`) is handed to the physics instead. :func:`write_model_card` writes the
human-readable card beside the weights.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from track_env.io.results import git_commit
from track_env.physics import TrackSystem

__all__ = [
    "DYNAMIC_NUMERICS",
    "physics_fingerprint",
    "physics_mismatch",
    "input_ranges",
    "exceeding",
    "out_of_range",
    "range_values",
    "surrogate_meta",
    "write_model_card",
]

DYNAMIC_NUMERICS = (
    "time_step",
    "rail_modes_per_fastener",
    "slab_modes_per_metre",
    "subgrade_springs_per_bay",
    "boundary_margin",
    "run_in",
    "record_every",
)
"""Numerics fields that change a pass's dynamics (the model length and window do not: the
surrogate is convolutional along the track)."""

RANGE_SLACK = 1.05
"""A state may exceed the training set's largest value of a range check by 5 %."""


def _digest(data: Any) -> str:
    blob = json.dumps(data, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def physics_fingerprint(system: TrackSystem) -> dict[str, str]:
    """Short digests of what the pass depends on: vehicle, track, dynamic numerics, measure."""
    cfg = system.config
    vehicle = dataclasses.asdict(cfg.vehicle)
    track = dataclasses.asdict(cfg.track)
    for d in (vehicle, track):
        d.pop("name", None)
    subgrade = track.get("subgrade", {})
    if subgrade.get("contact_model", "winkler") == "winkler":
        # the soil-layer options do nothing under the bare Winkler contact: leaving them out
        # keeps the fingerprint of weights made before they existed
        for key in [k for k in subgrade if k == "contact_model" or k.startswith("layer_")]:
            subgrade.pop(key)
    numerics = {k: getattr(cfg.numerics, k) for k in DYNAMIC_NUMERICS}
    return {"vehicle": _digest(vehicle), "track": _digest(track), "numerics": _digest(numerics)}


def physics_mismatch(system: TrackSystem, meta: dict[str, Any]) -> list[str]:
    """The parts (vehicle, track, numerics) in which ``system`` differs from the weights'."""
    mine = physics_fingerprint(system)
    theirs = meta.get("physics", {})
    return [k for k in mine if theirs.get(k) != mine[k]]


def range_values(settlement, shims, gap, pressure, in_window) -> dict[str, np.ndarray]:
    """Per state: the quantities whose training range bounds the surrogate's use."""
    s = np.atleast_2d(settlement)[:, in_window]
    rel = s - s.mean(axis=1, keepdims=True)
    return {
        "settlement_deviation_mm": np.abs(rel).max(axis=1) * 1e3,
        "settlement_curvature_mm": np.abs(np.diff(s, 2, axis=1)).max(axis=1) * 1e3,
        "shims_mm": np.atleast_2d(shims).max(axis=1) * 1e3,
        "gap_mm": np.atleast_2d(gap).max(axis=1) * 1e3,
        "static_pressure_kPa": np.atleast_2d(pressure).max(axis=1) / 1e3,
    }


def input_ranges(settlement, shims, gap, pressure, in_window) -> dict[str, float]:
    """Largest value of each range quantity over a training set ``(N, n)`` arrays [SI]."""
    values = range_values(settlement, shims, gap, pressure, in_window)
    return {k: float(v.max()) for k, v in values.items()}


def out_of_range(
    ranges: dict[str, float], settlement, shims, gap, pressure, in_window
) -> list[str]:
    """Which range quantities of one state exceed the training range (× ``RANGE_SLACK``)."""
    return exceeding(ranges, range_values(settlement, shims, gap, pressure, in_window))


def exceeding(ranges: dict[str, float], values: dict[str, np.ndarray], row: int = 0) -> list[str]:
    """Which of :func:`range_values`' quantities of state ``row`` exceed ``ranges`` × slack."""
    return [k for k, v in values.items() if float(v[row]) > ranges[k] * RANGE_SLACK]


def surrogate_meta(
    system: TrackSystem,
    manifests: list[dict[str, Any]],
    data_folders: list[str],
    ranges: dict[str, float],
) -> dict[str, Any]:
    """The weights' metadata: physics fingerprint, grid, data folders, input ranges (plain types).

    The speed range is the first folder's (the training script checks they agree).
    """
    cfg = system.config
    manifest = manifests[0]
    return {
        "physics": physics_fingerprint(system),
        "support_spacing_m": float(system.layout.spring_spacing),
        "speed_kmh": [
            float(manifest["settings"]["sampling"]["speed_kmh_min"]),
            float(manifest["settings"]["sampling"]["speed_kmh_max"]),
        ],
        "vehicle": cfg.vehicle.name,
        "track": cfg.track.name,
        "numerics": cfg.numerics.name,
        "data": [
            {
                "folder": str(folder),
                "samples": dict(m.get("counts", {})),
                "seed": m["settings"]["seed"],
                "config_fingerprint": m["config_fingerprint"],
                "commits": list(m.get("commits", [])),
                "env_config": m["settings"]["sampling"]["env_config"],
                "operation_weights": {
                    k: v for k, v in m["settings"]["sampling"].items() if k.startswith("weight_")
                },
                # episodes started on surrogate-env states (DAgger-style; absent: none)
                "surrogate_share": m["settings"]["sampling"].get("surrogate_share", 0.0),
            }
            for folder, m in zip(data_folders, manifests, strict=True)
        ],
        "input_ranges": ranges,
        "trained_at_commit": git_commit(),
    }


def _row(name: str, s: dict[str, float]) -> str:
    return (
        f"| {name} | {100 * s['median']:.2f} % | {100 * s['p95']:.2f} % | {100 * s['max']:.1f} % |"
    )


def write_model_card(weights: str | Path, report: dict[str, Any], meta: dict[str, Any]) -> Path:
    """Write ``<weights stem>.md`` beside the weights; returns its path."""
    weights = Path(weights)
    fid = report["test_fidelity"]
    s = report["settings"]
    lines = [
        f"# Pass surrogate `{weights.name}`",
        "",
        "Replaces the coupled dynamic pass (Zhai vehicle, modal rail and concrete layer, "
        "non-tension Winkler subgrade) by a learned map from the exact static state to the "
        "pass's envelopes and indices. Loaded with `torch.load(weights_only=True)`.",
        "",
        "## Physics imitated",
        f"- vehicle `{meta['vehicle']}`, track `{meta['track']}`, numerics `{meta['numerics']}` "
        f"(fingerprints {meta['physics']}); support spacing {meta['support_spacing_m']} m; "
        f"speed {meta['speed_kmh'][0]:g}–{meta['speed_kmh'][1]:g} km/h",
        *(
            f"- data: `{d['folder']}` (env config `{d['env_config']}`, seed {d['seed']}, "
            f"samples {d['samples']}, operation weights {d['operation_weights']}"
            + (
                f", episodes started on surrogate-env states {d['surrogate_share']:g}"
                if d.get("surrogate_share")
                else ""
            )
            + f", made at commits {', '.join(c[:8] for c in d['commits'] if c)})"
            for d in meta["data"]
        ),
        f"- trained at commit {str(meta.get('trained_at_commit'))[:8]}",
        "",
        "## Architecture and training",
        f"- dilated residual 1-D CNN, width {s['width']}, kernel {s['kernel']}, dilations "
        f"{s['dilations']}; {report['parameters']} parameters",
        f"- AdamW lr {s['lr']} (cosine), batch {s['batch']}, {len(report['history'])} epochs, "
        f"split by episode: train {report['samples']['train']}, validation "
        f"{report['samples']['validation']}, test {report['samples']['test']} (never fitted)",
        "",
        "## Held-out fidelity (test split)",
        "| quantity | median | 95th pct | max |",
        "|---|---|---|---|",
        _row("driving-stress profile, relative L2", fid["stress_rel_l2"]),
    ]
    lines += [_row(k, v) for k, v in fid["indices"].items()]
    lines += [
        "",
        "Gates: "
        + ", ".join(
            f"{k} {100 * g['value']:.2f} % ≤ {100 * g['limit']:.0f} %: "
            + ("met" if g["met"] else "NOT met")
            for k, g in fid["gates"].items()
        ),
    ]
    for name, group in report.get("test_fidelity_by_group", {}).items():
        lines += [
            "",
            f"Test split of `{name}` alone ({group['samples']} passes): driving-stress L2 "
            f"median {100 * group['stress_rel_l2']['median']:.2f} %, p95 "
            f"{100 * group['stress_rel_l2']['p95']:.2f} %; unloading rate median "
            f"{100 * group['indices']['wheel_unloading_rate']['median']:.2f} %, car-body "
            f"acceleration median "
            f"{100 * group['indices']['carbody_acceleration_max_ms2']['median']:.2f} %",
        ]
    lines += ["", "## Input ranges (training maxima; beyond × 1.05 the physics runs instead)", ""]
    lines += [f"- {k}: {v:.4g}" for k, v in meta["input_ranges"].items()]
    path = weights.with_suffix(".md")
    path.write_text("\n".join(lines) + "\n")
    return path
