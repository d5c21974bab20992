"""Train the pass surrogate on a data folder and write its weights, report and model card.

Issue 10 item 2. CPU only; stops after ``--minutes`` (the best validation epoch is kept),
checkpoints every epoch and resumes from ``OUT.ckpt`` when run again.

    python scripts/train_surrogate.py --data results/surrogate_data \
        --out track_env/surrogate/weights/v1.pt
"""

from __future__ import annotations

import argparse
import json
import sys

from track_env.env.environment_v1 import TrackMaintenanceEnvV1
from track_env.physics import TrackSystem
from track_env.surrogate.dataset import read_manifest
from track_env.surrogate.features import Grid
from track_env.surrogate.model_card import input_ranges, surrogate_meta, write_model_card
from track_env.surrogate.training import TrainParams, load_arrays, train

PROG = "train_surrogate.py"


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, metavar="DIR")
    parser.add_argument("--out", required=True, metavar="FILE.pt")
    parser.add_argument("--epochs", type=int, default=TrainParams.epochs)
    parser.add_argument("--minutes", type=float, default=TrainParams.minutes)
    parser.add_argument("--width", type=int, default=TrainParams.width)
    parser.add_argument(
        "--dilations",
        default=",".join(str(d) for d in TrainParams.dilations),
        help="one residual block per comma-separated dilation",
    )
    parser.add_argument("--batch", type=int, default=TrainParams.batch)
    parser.add_argument("--lr", type=float, default=TrainParams.lr)
    parser.add_argument("--seed", type=int, default=TrainParams.seed)
    parser.add_argument("--threads", type=int, default=TrainParams.threads)
    args = parser.parse_args(argv)
    try:
        manifest = read_manifest(args.data)
    except FileNotFoundError:
        print(
            f"{PROG}: error: {args.data} holds no manifest.json (make it with "
            "scripts/surrogate_data.py)",
            file=sys.stderr,
        )
        return 2
    env_name = manifest["settings"]["sampling"]["env_config"]
    system = TrackSystem(TrackMaintenanceEnvV1(env_name, numerics="fast").base_config)
    data = load_arrays(args.data, Grid.of(system))
    params = TrainParams(
        epochs=args.epochs,
        minutes=args.minutes,
        batch=args.batch,
        lr=args.lr,
        width=args.width,
        dilations=tuple(int(d) for d in args.dilations.split(",")),
        seed=args.seed,
        threads=args.threads,
    )

    def progress(epoch: int, train_loss: float, val_loss: float) -> None:
        print(f"epoch {epoch:3d}  train {train_loss:.4g}  validation {val_loss:.4g}", flush=True)

    fit = data.split != 0  # the test split is not looked at
    ranges = input_ranges(
        data.raw["settlement"][fit],
        data.raw["shims"][fit],
        data.raw["gap"][fit],
        data.raw["subgrade_force"][fit] / data.grid.spring_area,
        data.grid.in_window,
    )
    meta = surrogate_meta(system, manifest, args.data, ranges)
    report = train(data, args.out, params, meta=meta, progress=progress)
    write_model_card(args.out, report, meta)
    print(json.dumps(report["test_fidelity"]["gates"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
