"""Speed of the maintenance environment: seconds per step, steps per second with workers.

Times do-nothing and random-action steps of ``TrackMaintenanceFast-v1`` and
``TrackMaintenance-v1`` (one process; a step is one half-year epoch of several settlement
iterations), the fast id's throughput under ``SubprocVecEnv`` with 1 and 2 workers, and
``BatchedVecEnv`` against ``DummyVecEnv`` (fast, 2 envs in one process), and the line
environment's steps per second (``TrackMaintenanceLineFast-v2``, K sites per step; do-nothing
and seeded random actions from a reset, one process: ``line_steps_per_s``).
Medians over steps; compilation happens before timing.
Also counts the static solves of a do-nothing step: of the track alone, and with the vehicle
standing on it (the start of a pass).

    python scripts/benchmark_env.py --json
    python scripts/benchmark_env.py --only-line --json --line-steps 20
    python scripts/benchmark_env.py --only-line --json --line-steps 3 \
        --line-id TrackMaintenanceLine-v2
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np

import track_env  # noqa: F401  (registers the ids)

TARGET_FAST_S = 0.2
LINE_ID = "TrackMaintenanceLineFast-v2"
"""The line id timed by :func:`line_steps_per_s` (physics, fast numerics)."""
TARGET_SPEEDUP = 25.0
"""The surrogate env's steps/s over the physics-fast env's, on the same 2 cores."""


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


def line_steps_per_s(steps: int, seed: int = 0, env_id: str = LINE_ID) -> dict[str, Any]:
    """Steps per second of a line id in one process (resets excluded), per policy.

    ``steps`` steps from ``reset(seed=seed)`` (60 = one 30-year episode, whose first epochs
    hold most of the settlement iterations; an episode that ends is reset and run on): the
    do-nothing policy and uniformly random actions drawn from ``default_rng(seed)``. Each
    policy reports its steps per second (``do_nothing``, ``random``) and its median seconds
    per step (``do_nothing_median_s``, ``random_median_s``).
    """
    out: dict[str, Any] = {"env_id": env_id}
    for name, random_actions in (("do_nothing", False), ("random", True)):
        env = gym.make(env_id)
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        nvec = env.action_space.nvec
        times = []
        for _ in range(steps):
            action = rng.integers(0, nvec) if random_actions else np.zeros_like(nvec)
            t0 = time.perf_counter()
            _, _, term, trunc, _ = env.step(action)
            times.append(time.perf_counter() - t0)
            if term or trunc:
                env.reset()
        out[name] = steps / sum(times)
        out[f"{name}_median_s"] = statistics.median(times)
        out["n_sites"] = env.unwrapped.n_sites
        out["numerics"] = env.unwrapped.numerics
        env.close()
    out["steps"] = steps
    out["seed"] = seed
    return out


def static_solves_per_step(steps: int) -> dict[str, float]:
    """Static solves per do-nothing step of the fast variant: track alone, vehicle at rest."""
    from track_env.physics.static import StaticSolver  # noqa: PLC0415

    calls = {"track": 0, "with_vehicle": 0}
    solve = StaticSolver.state

    def counting(self, *args, **kwargs):
        calls["with_vehicle" if kwargs.get("vehicle_front_x") is not None else "track"] += 1
        return solve(self, *args, **kwargs)

    env = gym.make("TrackMaintenanceFast-v1")
    env.reset(seed=0)
    StaticSolver.state = counting
    try:
        for _ in range(steps):
            env.step(np.zeros(env.action_space.shape, dtype=np.int64))
    finally:
        StaticSolver.state = solve
        env.close()
    return {k: v / steps for k, v in calls.items()}


def vec_throughput(
    workers: int,
    steps: int,
    env_id: str = "TrackMaintenanceFast-v1",
    random_actions: bool = False,
) -> float:
    """Environment steps per second of ``env_id`` with ``workers`` subprocesses (SB3)."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    def make():
        return gym.make(env_id, observation_mode="flat")

    vec = SubprocVecEnv([make for _ in range(workers)])
    try:
        vec.seed(0)
        vec.reset()
        zeros = np.zeros((workers, *vec.action_space.shape), dtype=np.int64)
        vec.step(zeros)
        rng = np.random.default_rng(0)
        nvec = vec.action_space.nvec
        t0 = time.perf_counter()
        for _ in range(steps):
            action = rng.integers(0, nvec, size=(workers, *nvec.shape)) if random_actions else zeros
            vec.step(action)
        return steps * workers / (time.perf_counter() - t0)
    finally:
        vec.close()


def batched_throughput(n_envs: int, steps: int, random_actions: bool) -> dict[str, float]:
    """Steps per second of ``BatchedVecEnv`` and ``DummyVecEnv`` over the same v1 fast envs.

    Physics has no batch group, so both run the same passes one by one: equal figures say the
    lock-step generator loop costs nothing; a batched pass model (the surrogate) is where the
    batched env gains. Same seeds and actions for both, auto-resets included.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: PLC0415

    from agents.learners.batched_vec_env import BatchedVecEnv  # noqa: PLC0415
    from track_env.env.environment import TrackMaintenanceEnv  # noqa: PLC0415

    out = {}
    for name, cls in (("dummy", DummyVecEnv), ("batched", BatchedVecEnv)):
        vec = cls([lambda: TrackMaintenanceEnv(numerics="fast", observation_mode="flat")] * n_envs)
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


def _surrogate_worker(args: tuple[int, int, bool, int]) -> tuple[float, float, dict]:
    """One process: a ``BatchedVecEnv`` of n surrogate envs; (steps, seconds, pass counts)."""
    n_envs, steps, random_actions, seed = args
    from agents.learners.batched_vec_env import BatchedVecEnv  # noqa: PLC0415
    from track_env.env.environment import TrackMaintenanceEnv  # noqa: PLC0415

    vec = BatchedVecEnv(
        [
            lambda: TrackMaintenanceEnv(numerics="surrogate", observation_mode="flat")
            for _ in range(n_envs)
        ]
    )
    vec.seed(seed)
    vec.reset()
    rng = np.random.default_rng(seed)
    nvec = vec.action_space.nvec
    zeros = np.zeros((n_envs, *nvec.shape), dtype=np.int64)
    vec.step(zeros)  # the network's first call outside the timing
    counts = {"surrogate": 0, "fallback": 0, "verified": 0}
    t0 = time.perf_counter()
    for _ in range(steps):
        action = rng.integers(0, nvec, size=(n_envs, *nvec.shape)) if random_actions else zeros
        _, _, dones, infos = vec.step(action)
        for done, info in zip(dones, infos, strict=True):
            if done:  # the finished episode's pass model is gone after the auto-reset
                for k in counts:
                    counts[k] += info["pass_model"][k]
    seconds = time.perf_counter() - t0
    for env in vec.envs:
        for k in counts:
            counts[k] += env.sim.pass_model.counts[k]
    vec.close()
    return steps * n_envs, seconds, counts


def surrogate_speedup(steps: int, n_envs: int, random_actions: bool) -> dict[str, float]:
    """Steps/s of the surrogate env (batched, 2 processes) over physics fast (2 workers).

    Both run whole 30-year episodes (auto-reset), so the first epochs, which hold most of
    the settlement iterations, weigh as they do in training. Physics: ``SubprocVecEnv`` with
    2 workers of ``TrackMaintenanceFast-v1``; surrogate: 2 processes, each a
    ``BatchedVecEnv`` of ``n_envs`` ``TrackMaintenanceSurrogate-v1`` envs (one network
    call per round of passes), throughputs added.
    """
    from concurrent.futures import ProcessPoolExecutor  # noqa: PLC0415

    physics = vec_throughput(2, steps, "TrackMaintenanceFast-v1", random_actions)
    with ProcessPoolExecutor(max_workers=2) as pool:
        parts = list(
            pool.map(_surrogate_worker, [(n_envs, steps, random_actions, s) for s in (0, 1)])
        )
    surrogate = sum(p[0] / p[1] for p in parts)
    fallback = sum(p[2]["fallback"] for p in parts)
    verified = sum(p[2].get("verified", 0) for p in parts)
    passes = sum(p[2]["surrogate"] for p in parts) + fallback + verified
    return {
        "physics_fast_steps_per_s_2_workers": physics,
        "surrogate_steps_per_s_2_processes": surrogate,
        "surrogate_speedup": surrogate / physics,
        "envs_per_process": n_envs,
        "steps_per_env": steps,
        "fallback_share": fallback / passes if passes else 0.0,
        "verified_share": verified / passes if passes else 0.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full-steps", type=int, default=10)
    parser.add_argument(
        "--v1-steps", type=int, default=60, help="v1 steps per run (60 = one 30-year episode)"
    )
    parser.add_argument(
        "--speedup-steps", type=int, default=120, help="steps per env for surrogate_speedup"
    )
    parser.add_argument("--speedup-envs", type=int, default=16, help="envs per process")
    parser.add_argument(
        "--only-speedup", action="store_true", help="time only the surrogate against physics"
    )
    parser.add_argument(
        "--line-steps", type=int, default=60, help="line steps per run (60 = one episode)"
    )
    parser.add_argument("--only-line", action="store_true", help="time only the line env")
    parser.add_argument("--line-id", default=LINE_ID, help="the line id to time")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.only_line:
        line = line_steps_per_s(args.line_steps, env_id=args.line_id)
        json.dump({"line_steps_per_s": line}, sys.stdout, indent=2)
        print()
        return
    speedup = {
        "surrogate_do_nothing": surrogate_speedup(args.speedup_steps, args.speedup_envs, False),
        "surrogate_random": surrogate_speedup(args.speedup_steps, args.speedup_envs, True),
        "surrogate_target_speedup": TARGET_SPEEDUP,
    }
    if args.only_speedup:
        json.dump(speedup, sys.stdout, indent=2)
        print()
        return
    gym.make("TrackMaintenanceFast-v1").reset(seed=0)  # compile
    out = {
        "v1_fast_steps_per_s_1_worker": vec_throughput(1, args.v1_steps),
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
        "line_steps_per_s": line_steps_per_s(args.line_steps, env_id=args.line_id),
    }
    out.update(speedup)
    out["v1_fast_meets_target"] = out["v1_fast_do_nothing"]["median_s"] <= TARGET_FAST_S
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return
    for key, val in out.items():
        print(f"{key:30s} {val}")


if __name__ == "__main__":
    main()
