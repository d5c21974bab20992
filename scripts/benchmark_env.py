"""Speed of the maintenance environment: seconds per step, steps per second with workers.

Times do-nothing and random-action steps of ``TrackMaintenanceFast-v0`` and
``TrackMaintenance-v0`` and of the v1 ids ``TrackMaintenanceFast-v1`` and
``TrackMaintenance-v1`` (one process; a v1 step is one half-year epoch of several settlement
iterations), and the fast variants' throughput under ``SubprocVecEnv`` with 1 and 2 workers,
and of ``BatchedVecEnvV1`` against ``DummyVecEnv`` (v1 fast, 2 envs in one process).
Medians over steps; compilation happens before timing.
Also counts the static solves of a do-nothing step: of the track alone, and with the vehicle
standing on it (the start of a pass).

    python scripts/benchmark_env.py --json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import gymnasium as gym
import numpy as np

import track_env  # noqa: F401  (registers the ids)

TARGET_FAST_S = 0.2


def per_step(env_id: str, steps: int, seed: int, random_actions: bool) -> dict[str, float]:
    """Median and mean seconds per step over ``steps`` steps (resets excluded)."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    times = []
    while len(times) < steps:
        nvec = env.action_space.nvec
        action = np.zeros(nvec.shape, dtype=np.int64)
        if random_actions:
            action = rng.integers(0, nvec)
        t0 = time.perf_counter()
        _, _, term, trunc, _ = env.step(action)
        times.append(time.perf_counter() - t0)
        if term or trunc:
            env.reset()
    env.close()
    return {"median_s": statistics.median(times), "mean_s": statistics.fmean(times), "steps": steps}


def static_solves_per_step(steps: int) -> dict[str, float]:
    """Static solves per do-nothing step of the fast variant: track alone, vehicle at rest."""
    from track_env.physics.static import StaticSolver  # noqa: PLC0415

    calls = {"track": 0, "with_vehicle": 0}
    solve = StaticSolver.state

    def counting(self, *args, **kwargs):
        calls["with_vehicle" if kwargs.get("vehicle_front_x") is not None else "track"] += 1
        return solve(self, *args, **kwargs)

    env = gym.make("TrackMaintenanceFast-v0")
    env.reset(seed=0)
    StaticSolver.state = counting
    try:
        for _ in range(steps):
            env.step(np.zeros(env.action_space.shape, dtype=np.int64))
    finally:
        StaticSolver.state = solve
        env.close()
    return {k: v / steps for k, v in calls.items()}


def vec_throughput(workers: int, steps: int, env_id: str = "TrackMaintenanceFast-v0") -> float:
    """Environment steps per second of ``env_id`` (do nothing) with ``workers`` subprocesses."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    def make():
        return gym.make(env_id, observation_mode="flat")

    vec = SubprocVecEnv([make for _ in range(workers)])
    try:
        vec.seed(0)
        vec.reset()
        zeros = np.zeros((workers, *vec.action_space.shape), dtype=np.int64)
        vec.step(zeros)
        t0 = time.perf_counter()
        for _ in range(steps):
            vec.step(zeros)
        return steps * workers / (time.perf_counter() - t0)
    finally:
        vec.close()


def batched_throughput(n_envs: int, steps: int, random_actions: bool) -> dict[str, float]:
    """Steps per second of ``BatchedVecEnvV1`` and ``DummyVecEnv`` over the same v1 fast envs.

    Physics has no batch group, so both run the same passes one by one: equal figures say the
    lock-step generator loop costs nothing; a batched pass model (the surrogate) is where the
    batched env gains. Same seeds and actions for both, auto-resets included.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: PLC0415

    from track_env.env.batched import BatchedVecEnvV1  # noqa: PLC0415
    from track_env.env.environment_v1 import TrackMaintenanceEnvV1  # noqa: PLC0415

    out = {}
    for name, cls in (("dummy", DummyVecEnv), ("batched", BatchedVecEnvV1)):
        vec = cls([lambda: TrackMaintenanceEnvV1(observation_mode="flat") for _ in range(n_envs)])
        vec.seed(0)
        vec.reset()
        rng = np.random.default_rng(0)
        nvec = vec.action_space.nvec
        t0 = time.perf_counter()
        for _ in range(steps):
            action = np.zeros((n_envs, *nvec.shape), dtype=np.int64)
            if random_actions:
                action = rng.integers(0, nvec, size=(n_envs, *nvec.shape))
            vec.step(action)
        out[f"{name}_steps_per_s"] = steps * n_envs / (time.perf_counter() - t0)
        vec.close()
    out["batched_over_dummy"] = out["batched_steps_per_s"] / out["dummy_steps_per_s"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--full-steps", type=int, default=10)
    parser.add_argument(
        "--v1-steps", type=int, default=60, help="v1 steps per run (60 = one 30-year episode)"
    )
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    gym.make("TrackMaintenanceFast-v0").reset(seed=0)  # compile
    out = {
        "fast_do_nothing": per_step("TrackMaintenanceFast-v0", args.steps, 0, False),
        "fast_random": per_step("TrackMaintenanceFast-v0", args.steps, 0, True),
        "full_do_nothing": per_step("TrackMaintenance-v0", args.full_steps, 0, False),
        "full_random": per_step("TrackMaintenance-v0", args.full_steps, 0, True),
        "fast_steps_per_s_1_worker": vec_throughput(1, args.steps),
        "fast_steps_per_s_2_workers": vec_throughput(2, args.steps),
        "static_solves_per_do_nothing_step": static_solves_per_step(20),
        "v1_fast_do_nothing": per_step("TrackMaintenanceFast-v1", args.v1_steps, 0, False),
        "v1_fast_random": per_step("TrackMaintenanceFast-v1", args.v1_steps, 0, True),
        "v1_full_do_nothing": per_step("TrackMaintenance-v1", args.full_steps, 0, False),
        # over whole episodes: the first epochs hold most of the iterations
        "v1_fast_steps_per_s_2_workers": vec_throughput(
            2, args.v1_steps, "TrackMaintenanceFast-v1"
        ),
        # one process, N = 2; physics: no batch group, so about equal (see the function)
        "v1_fast_batched_do_nothing_2_envs": batched_throughput(2, args.v1_steps, False),
        "v1_fast_batched_random_2_envs": batched_throughput(2, args.v1_steps, True),
        "target_fast_s_per_step": TARGET_FAST_S,
    }
    out["fast_meets_target"] = out["fast_random"]["median_s"] <= TARGET_FAST_S
    out["v1_fast_meets_target"] = out["v1_fast_do_nothing"]["median_s"] <= TARGET_FAST_S
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return
    for key, val in out.items():
        print(f"{key:30s} {val}")


if __name__ == "__main__":
    main()
