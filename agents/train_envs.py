"""The training and validation vector envs of :mod:`agents.train` (``vec_env`` of a config).

``subproc``: one process per worker (in-process for one); ``batched`` (v1 ids): bare
``TrackMaintenanceEnvV1`` (numerics from the id) in this process under
:class:`~track_env.env.batched.BatchedVecEnvV1`; both under a ``VecMonitor``, and under the
residual actions of :mod:`agents.residual_v1` when the config has a ``residual`` block.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import gymnasium as gym

import track_env  # noqa: F401  (registers the environment ids)
from agents.config import AgentConfig, env_numerics
from agents.residual_config import ResidualSpec, residual_from_config
from agents.residual_v1 import ResidualVecEnvV1
from track_env.env.config import EnvConfig
from track_env.env.config_v1 import EnvConfigV1
from track_env.env.environment_v1 import TrackMaintenanceEnvV1

__all__ = ["FORKSERVER_PRELOAD", "residual_spec", "vec_env"]

AnyEnvConfig = EnvConfig | EnvConfigV1  # of a v0 or a v1 id (agents.config.build_env_config)

FORKSERVER_PRELOAD = ("__main__", "stable_baselines3.common.vec_env.subproc_vec_env", __name__)
"""Modules the forkserver imports once, so that each worker starts in ~0.1 s instead of ~2 s."""


# --------------------------------------------------------------------------------------------
# Environments and model
# --------------------------------------------------------------------------------------------


def _make_env(env_id: str, env_config: AnyEnvConfig, env_kwargs: dict[str, Any]) -> gym.Env:
    # a worker process unpickles this function, importing this module and so track_env
    return gym.make(env_id, config=env_config, **env_kwargs)


def _make_bare_v1(env_id: str, env_config: EnvConfigV1, env_kwargs: dict) -> TrackMaintenanceEnvV1:
    """A v1 env without gym's wrappers (``BatchedVecEnvV1`` drives its step as a generator)."""
    return TrackMaintenanceEnvV1(config=env_config, numerics=env_numerics(env_id), **env_kwargs)


def vec_env(cfg: AgentConfig, env_config: AnyEnvConfig, n: int) -> Any:
    """``n`` workers under a ``VecMonitor``, as ``cfg.vec_env`` says (module docstring).

    ``subproc`` starts SB3's default (``forkserver`` where available, else ``spawn``); the
    forkserver preload only takes effect if it has not been started yet in this process.
    """
    import multiprocessing as mp  # noqa: PLC0415

    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor  # noqa: PLC0415

    if cfg.vec_env == "batched":
        from track_env.env.batched import BatchedVecEnvV1  # noqa: PLC0415

        bare = functools.partial(_make_bare_v1, cfg.env_id, env_config, dict(cfg.env_kwargs))
        return _residual(cfg, env_config, VecMonitor(BatchedVecEnvV1([bare] * n)))
    fns: list[Callable[[], Any]] = [
        functools.partial(_make_env, cfg.env_id, env_config, dict(cfg.env_kwargs))
    ] * n
    if n == 1:
        return _residual(cfg, env_config, VecMonitor(DummyVecEnv(fns)))
    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    if method == "forkserver":
        mp.set_forkserver_preload(list(FORKSERVER_PRELOAD))
    return _residual(cfg, env_config, VecMonitor(SubprocVecEnv(fns, start_method=method)))


def residual_spec(cfg: AgentConfig, env_config: AnyEnvConfig) -> ResidualSpec | None:
    """The residual learner's spec (:mod:`agents.residual_v1`), or ``None``."""
    return residual_from_config(
        cfg.residual, env_config.horizon_years, cfg.algo, cfg.env_id, cfg.env_kwargs
    )


def _residual(cfg: AgentConfig, env_config: AnyEnvConfig, venv: Any) -> Any:
    """``venv`` under the residual actions of ``cfg.residual``, if any."""
    spec = residual_spec(cfg, env_config)
    return venv if spec is None else ResidualVecEnvV1(venv, spec)
