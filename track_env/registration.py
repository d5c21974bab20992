"""Gymnasium ids of the maintenance environments (string entry points: nothing is built here).

Two environment classes: the single zone,
:class:`~track_env.env.environment.TrackMaintenanceEnv` (:data:`ENV_VERSIONS`, ``-v1``), and the
line of K sites sharing possessions, crews and a budget,
:class:`~track_env.env.line.TrackMaintenanceLineEnv` (:data:`LINE_ENV_VERSIONS`, ``-v2``). A
registered id is a frozen, named configuration of its class: the env config of its version
(``configs/env/VERSION.yaml``, which names the long-term law it is frozen on) and the numerics
preset of its fidelity. ``gym.make(id, config={...})`` deep-merges overrides into that config;
``numerics=`` replaces the preset.

The zone ids and the line ids sit in separate mappings because their spaces differ: code that
iterates over :data:`ENV_IDS` (the agents' command line, the zone env's tests) gets zone envs
only. :data:`ALL_ENV_VERSIONS` holds both.

Gymnasium is optional for the physics core: :func:`register_envs` does nothing when it is
not installed, so ``import track_env.physics`` works with numpy, scipy and numba alone.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

ENTRY_POINT = "track_env.env:TrackMaintenanceEnv"
"""Entry point of the single-zone ids."""

LINE_ENTRY_POINT = "track_env.env:TrackMaintenanceLineEnv"
"""Entry point of the line ids."""


@dataclass(frozen=True)
class EnvVersion:
    """What an id pins: its class, the env config name (``configs/env``), the numerics preset.

    Attributes:
        config: the version's env config name (it names the frozen long-term law).
        numerics: the numerics preset (``configs/numerics``): ``full``, ``fast``, ``surrogate``.
        entry_point: the class the id builds, ``module:name``.
    """

    config: str
    numerics: str
    entry_point: str = ENTRY_POINT


ENV_VERSIONS: dict[str, EnvVersion] = {
    "TrackMaintenance-v1": EnvVersion("v1", "full"),
    "TrackMaintenanceFast-v1": EnvVersion("v1", "fast"),
    "TrackMaintenanceSurrogate-v1": EnvVersion("v1", "surrogate"),
}
"""Registered single-zone id → its frozen configuration."""

ENV_IDS: dict[str, str] = {env_id: v.numerics for env_id, v in ENV_VERSIONS.items()}
"""Registered single-zone id → the numerics preset it builds."""

LINE_ENV_VERSIONS: dict[str, EnvVersion] = {
    "TrackMaintenanceLine-v2": EnvVersion("line_v2", "full", LINE_ENTRY_POINT),
    "TrackMaintenanceLineFast-v2": EnvVersion("line_v2", "fast", LINE_ENTRY_POINT),
}
"""Registered line id → its frozen configuration (no surrogate id yet: :func:`register_envs`)."""

LINE_ENV_IDS: dict[str, str] = {env_id: v.numerics for env_id, v in LINE_ENV_VERSIONS.items()}
"""Registered line id → the numerics preset it builds."""

ALL_ENV_VERSIONS: dict[str, EnvVersion] = {**ENV_VERSIONS, **LINE_ENV_VERSIONS}
"""Every registered id, zone and line → its frozen configuration."""


def register_envs() -> bool:
    """Register every id of :data:`ENV_VERSIONS` and :data:`LINE_ENV_VERSIONS`.

    The line has a full-fidelity id (``TrackMaintenanceLine-v2``) and a fast one
    (``TrackMaintenanceLineFast-v2``), both on ``configs/env/line_v2.yaml``.
    ``TrackMaintenanceLineSurrogate-v2`` is not registered: the learned pass surrogate is
    gated on the single zone's passes, and no surrogate is gated yet on the line's (its site
    types, the transition's stiffness step, the restricted speed); the id comes with one.

    Every id passes ``numerics`` explicitly, so no id depends on a class default.

    Returns:
        True if gymnasium is installed and the ids are registered, False if it is absent.
    """
    try:
        gymnasium = importlib.import_module("gymnasium")
    except ImportError:  # the physics core works without gymnasium
        return False
    for env_id, version in ALL_ENV_VERSIONS.items():
        if env_id not in gymnasium.registry:
            # Gymnasium 1.4's PassiveEnvChecker breaks the env for good when the *first* reset
            # raises (a bad option): it keeps no reset data and every later step unpacks None.
            # The tests run both env checkers on every id instead (tests/env/test_env.py,
            # tests/env/test_line_ids.py).
            gymnasium.register(
                id=env_id,
                entry_point=version.entry_point,
                kwargs={"version": version.config, "numerics": version.numerics},
                disable_env_checker=True,
            )
    return True
