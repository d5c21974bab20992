"""Fit the pass surrogate on a data folder (:mod:`~track_env.surrogate.dataset`), on the CPU.

Split by episode (samples of one episode are correlated): ``episode % 10 == 0`` is the
held-out test set, never used for fitting or selection; ``== 1`` the validation set that picks
the best epoch; the rest trains. Loss: mean squared error of the scaled targets over the
evaluation window (the long-term loop only settles the window), the driving-stress channel
weighted up. Training checkpoints after every epoch and resumes from the checkpoint.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from track_env.io.results import atomic_write_json, git_commit
from track_env.surrogate.dataset import load_shards, read_manifest
from track_env.surrogate.features import WHEEL, Grid, encode_inputs, encode_targets
from track_env.surrogate.fidelity import fidelity_report
from track_env.surrogate.network import PassNet, save_weights

__all__ = ["TrainParams", "Arrays", "concat_arrays", "load_arrays", "split_of", "train"]

TEST, VALIDATION = 0, 1
PROFILE_WEIGHTS = (1.0, 3.0, 0.5, 0.5, 1.0, 0.5)
"""Loss weight per target profile: the driving stress (amplitude) counts 3×."""
SCALAR_WEIGHT = 1.0
RELATIVE_STRESS_WEIGHT = 30.0
"""Weight of the driving stress's squared relative L2 error per pass (the gate's measure)."""
RELATIVE_SCALAR_WEIGHT = 10.0
"""Weight of the vehicle extremes' squared relative errors (the gates' measures)."""
STRESS_FLOOR_SCALED = 0.1
"""Scaled pressure (1 kPa) under which the RMS stress of a pass counts as this (as fidelity)."""
UNLOADING_FLOOR_SCALED = 0.11
"""Scaled force (1.1 kN, unloading rate 0.02) under which the unloading counts as this."""
ACCELERATION_FLOOR = 0.05
"""m/s² under which the car-body acceleration counts as this in the relative loss."""


@dataclass(frozen=True)
class TrainParams:
    """Training settings (CPU)."""

    epochs: int = 40
    minutes: float = 28.0
    batch: int = 64
    lr: float = 2e-3
    weight_decay: float = 1e-5
    width: int = 64
    kernel: int = 5
    dilations: tuple[int, ...] = (1, 2, 4, 8, 16, 32)
    seed: int = 0
    threads: int = 2


@dataclass
class Arrays:
    """One preset's data, encoded: inputs, targets and what is needed to judge them."""

    grid: Grid
    x: np.ndarray  # (N, C_in, n)
    profiles: np.ndarray  # (N, 6, n)
    scalars: np.ndarray  # (N, 3)
    raw: dict[str, np.ndarray]
    split: np.ndarray  # (N,) 0 test, 1 validation, 2 train


def split_of(episode: np.ndarray) -> np.ndarray:
    """0 test, 1 validation, 2 train, by episode."""
    r = np.asarray(episode) % 10
    return np.where(r == TEST, 0, np.where(r == VALIDATION, 1, 2))


def load_arrays(folder: str | Path, grid: Grid, preset: str = "fast") -> Arrays:
    """The encoded samples of ``preset`` in a data folder on ``grid`` (its model's grid)."""
    manifest = read_manifest(folder)
    d = load_shards(folder, preset)
    si = {k: i for i, k in enumerate(manifest["inputs_per_spring"])}
    fi = {k: i for i, k in enumerate(manifest["inputs_per_fastener"])}
    spring, fastener = d["spring"], d["fastener"]
    if spring.shape[-1] != grid.x.size:
        raise ValueError(
            f"{folder}: {preset} samples have {spring.shape[-1]} supports; the grid has "
            f"{grid.x.size}"
        )
    rail, slab = fastener[:, fi["static_rail"]], spring[:, si["static_slab"]]
    force = spring[:, si["static_subgrade_force"]]
    x = encode_inputs(
        grid,
        spring[:, si["settlement"]],
        fastener[:, fi["shims"]],
        rail,
        slab,
        spring[:, si["static_gap"]],
        force,
    )
    env = {k: d["spring_target"][:, i] for i, k in enumerate(manifest["targets_per_spring"])}
    env.update(
        {k: d["fastener_target"][:, i] for i, k in enumerate(manifest["targets_per_fastener"])}
    )
    keys = manifest["index_keys"]
    ind = {k: d["indices"][:, i] for i, k in enumerate(keys)}
    profiles, scalars = encode_targets(grid, rail, slab, force, env, ind)
    raw = {"rail": rail, "slab": slab, "subgrade_force": force, "stress": d["stress"], **ind}
    raw["settlement"] = spring[:, si["settlement"]]
    raw["shims"] = fastener[:, fi["shims"]]
    raw["gap"] = spring[:, si["static_gap"]]
    raw["op"] = d["op"]
    return Arrays(grid, x, profiles, scalars, raw, split_of(d["episode"]))


def concat_arrays(parts: list[Arrays]) -> Arrays:
    """Several data folders' samples as one set (each keeps its own episode split).

    Raises:
        ValueError: folders made on different grids.
    """
    grid = parts[0].grid
    for part in parts[1:]:
        if part.grid.key != grid.key:
            raise ValueError(f"data on different grids: {grid.key} and {part.grid.key}")
    if len(parts) == 1:
        return parts[0]
    raw = {k: np.concatenate([p.raw[k] for p in parts]) for k in parts[0].raw}
    return Arrays(
        grid,
        np.concatenate([p.x for p in parts]),
        np.concatenate([p.profiles for p in parts]),
        np.concatenate([p.scalars for p in parts]),
        raw,
        np.concatenate([p.split for p in parts]),
    )


def _loss(net, xb, pb, sb, mask, weights, p0_scaled: float) -> torch.Tensor:
    """Squared errors of the scaled targets, plus the gates' relative errors.

    The gates judge the driving-stress profile by its relative L2 error per pass and the
    vehicle extremes relative to their size, so a plain MSE (dominated by the deepest gaps)
    under-weights the ordinary passes; the relative terms weigh them as the gates do.
    """
    prof, scal = net(xb, mask)
    err = (prof - pb)[:, :, mask] ** 2
    loss = (err.mean(dim=(0, 2)) * weights).sum() + SCALAR_WEIGHT * ((scal - sb) ** 2).mean()
    amp_p, amp_t = prof[:, 1][:, mask], pb[:, 1][:, mask]
    norm = (amp_t**2).sum(dim=1) + amp_t.shape[1] * STRESS_FLOOR_SCALED**2
    loss = loss + RELATIVE_STRESS_WEIGHT * (((amp_p - amp_t) ** 2).sum(dim=1) / norm).mean()
    size = torch.stack(
        [
            p0_scaled + sb[:, 0],  # the peak wheel force itself
            sb[:, 1].abs().clamp(min=UNLOADING_FLOOR_SCALED),  # the unloading
            sb[:, 2].abs().clamp(min=ACCELERATION_FLOOR),
        ],
        dim=1,
    )
    return loss + RELATIVE_SCALAR_WEIGHT * (((scal - sb) / size) ** 2).mean()


def train(
    data: Arrays,
    out: str | Path,
    params: TrainParams = TrainParams(),
    meta: dict[str, Any] | None = None,
    progress: Callable[[int, float, float], None] | None = None,
    groups: dict[str, np.ndarray] | None = None,
) -> dict[str, Any]:
    """Fit, keep the best validation epoch, write ``out`` (weights) and ``out``.json (report).

    A checkpoint ``out``.ckpt is written after every epoch; a run finds it and goes on.
    ``groups`` (name → mask of samples, e.g. per data folder) adds the held-out figures of
    each group's test samples (``test_fidelity_by_group``).

    Returns:
        The report: settings, per-epoch losses, held-out fidelity, weights size.
    """
    torch.manual_seed(params.seed)
    torch.set_num_threads(params.threads)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    ckpt = Path(str(out) + ".ckpt")
    net = PassNet(params.width, params.kernel, params.dilations)
    opt = torch.optim.AdamW(net.parameters(), lr=params.lr, weight_decay=params.weight_decay)
    start, history, best = 0, [], (math.inf, None)
    if ckpt.exists():
        state = torch.load(ckpt, map_location="cpu", weights_only=True)
        net.load_state_dict(state["net"])
        opt.load_state_dict(state["opt"])
        start, history = int(state["epoch"]), list(state["history"])
        best = (float(state["best_loss"]), state["best_net"])
    mask = torch.as_tensor(data.grid.in_window)
    weights = torch.tensor(PROFILE_WEIGHTS)
    p0 = data.grid.static_wheel_load / WHEEL
    tr = np.flatnonzero(data.split == 2)
    va = np.flatnonzero(data.split == VALIDATION)
    X, P, S = (torch.as_tensor(a) for a in (data.x, data.profiles, data.scalars))
    rng = np.random.default_rng(params.seed)
    for _ in range(start):
        rng.permutation(tr)  # the same shuffles as an uninterrupted run
    steps_per_epoch = math.ceil(len(tr) / params.batch)
    total = params.epochs * steps_per_epoch
    t_start = time.perf_counter()
    for epoch in range(start, params.epochs):
        net.train()
        order = rng.permutation(tr)
        run = 0.0
        for k in range(steps_per_epoch):
            step = epoch * steps_per_epoch + k
            for group in opt.param_groups:  # cosine decay to 1 % of the rate
                group["lr"] = params.lr * (
                    0.01 + 0.99 * 0.5 * (1 + math.cos(math.pi * step / total))
                )
            idx = order[k * params.batch : (k + 1) * params.batch]
            loss = _loss(net, X[idx], P[idx], S[idx], mask, weights, p0)
            opt.zero_grad()
            loss.backward()
            opt.step()
            run += float(loss.detach()) * len(idx)
        net.eval()
        with torch.no_grad():
            val = 0.0
            for i in range(0, len(va), 512):
                rows = va[i : i + 512]
                val += float(_loss(net, X[rows], P[rows], S[rows], mask, weights, p0)) * len(rows)
            val /= max(len(va), 1)
        history.append({"epoch": epoch + 1, "train_loss": run / len(tr), "val_loss": val})
        if val < best[0]:
            best = (val, {k: v.clone() for k, v in net.state_dict().items()})
        torch.save(
            {
                "net": net.state_dict(),
                "opt": opt.state_dict(),
                "epoch": epoch + 1,
                "history": history,
                "best_loss": best[0],
                "best_net": best[1],
            },
            ckpt,
        )
        if progress:
            progress(epoch + 1, run / len(tr), val)
        if (time.perf_counter() - t_start) / 60.0 > params.minutes:
            break
    net.load_state_dict(best[1])
    net.eval()
    test = np.flatnonzero(data.split == TEST)
    report = {
        "settings": {**asdict(params), "dilations": list(params.dilations)},
        "samples": {"train": int(len(tr)), "validation": int(len(va)), "test": int(len(test))},
        "history": history,
        "best_val_loss": best[0],
        "test_fidelity": fidelity_report(net, data, test),
        "test_fidelity_by_group": {
            name: fidelity_report(net, data, test[mask[test]])
            for name, mask in (groups or {}).items()
            if mask[test].any()
        },
        "commit": git_commit(),
        "parameters": int(sum(p.numel() for p in net.parameters())),
    }
    save_weights(net, out, {**(meta or {}), "report": json.loads(json.dumps(report))})
    report["weights_bytes"] = out.stat().st_size
    atomic_write_json(Path(str(out) + ".json"), report)
    return report
