"""Gymnasium ids of the maintenance environment (string entry points: nothing is built here).

Gymnasium is optional for the physics core: :func:`register_envs` does nothing when it is
not installed, so ``import track_env.physics`` works with numpy, scipy and numba alone.
"""

from __future__ import annotations

import importlib

ENTRY_POINT = "track_env.env:TrackMaintenanceEnv"

ENV_IDS: dict[str, str] = {"TrackMaintenance-v0": "full", "TrackMaintenanceFast-v0": "fast"}
"""Registered id → numerics preset it builds."""


def register_envs() -> bool:
    """Register ``TrackMaintenance-v0`` (full fidelity) and ``TrackMaintenanceFast-v0``.

    Returns:
        True if gymnasium is installed and the ids are registered, False if it is absent.
    """
    try:
        gymnasium = importlib.import_module("gymnasium")
    except ImportError:  # the physics core works without gymnasium
        return False
    for env_id, numerics in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            # Gymnasium 1.4's PassiveEnvChecker breaks the env for good when the *first* reset
            # raises (a bad option): it keeps no reset data and every later step unpacks None.
            # The tests run both env checkers on every id instead (tests/test_env.py).
            gymnasium.register(
                id=env_id,
                entry_point=ENTRY_POINT,
                kwargs={"numerics": numerics},
                disable_env_checker=True,
            )
    return True
