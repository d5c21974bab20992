"""Gymnasium ids of the maintenance environment (string entry points: nothing is built here).

Gymnasium is optional for the physics core: :func:`register_envs` does nothing when it is
not installed, so ``import track_env.physics`` works with numpy, scipy and numba alone.
"""

from __future__ import annotations

import importlib

ENTRY_POINT = "track_env.env:TrackMaintenanceEnv"
ENTRY_POINT_V1 = "track_env.env.environment_v1:TrackMaintenanceEnvV1"

ENV_IDS: dict[str, str] = {"TrackMaintenance-v0": "full", "TrackMaintenanceFast-v0": "fast"}
"""Registered v0 id → numerics preset it builds."""

ENV_IDS_V1: dict[str, str] = {
    "TrackMaintenance-v1": "full",
    "TrackMaintenanceFast-v1": "fast",
    "TrackMaintenanceSurrogate-v1": "surrogate",
}
"""Registered v1 id → numerics preset it builds (``configs/env/v1.yaml``)."""


def register_envs() -> bool:
    """Register the v0 and v1 ids, full fidelity (``TrackMaintenance-v*``) and fast.

    Returns:
        True if gymnasium is installed and the ids are registered, False if it is absent.
    """
    try:
        gymnasium = importlib.import_module("gymnasium")
    except ImportError:  # the physics core works without gymnasium
        return False
    entry = {**dict.fromkeys(ENV_IDS, ENTRY_POINT), **dict.fromkeys(ENV_IDS_V1, ENTRY_POINT_V1)}
    for env_id, numerics in {**ENV_IDS, **ENV_IDS_V1}.items():
        if env_id not in gymnasium.registry:
            # Gymnasium 1.4's PassiveEnvChecker breaks the env for good when the *first* reset
            # raises (a bad option): it keeps no reset data and every later step unpacks None.
            # The tests run both env checkers on every id instead (tests/test_env.py,
            # tests/test_env_v1.py).
            gymnasium.register(
                id=env_id,
                entry_point=entry[env_id],
                kwargs={"numerics": numerics},
                disable_env_checker=True,
            )
    return True
