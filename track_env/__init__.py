"""track-env: vehicle–ballastless track–subgrade dynamics, settlement and maintenance.

Importing the package registers the Gymnasium ids ``TrackMaintenance-v1``,
``TrackMaintenanceFast-v1`` and ``TrackMaintenanceSurrogate-v1`` when gymnasium is installed
(string entry points; no environment is built at import); without gymnasium the physics core
still imports.
``load_config`` is exported lazily (PEP 562) so that ``import track_env.physics`` does not
pull in the YAML layer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from track_env.registration import register_envs

if TYPE_CHECKING:
    from track_env.io.config_loader import load_config

__version__ = "0.3.0"

__all__ = ["__version__", "load_config", "register_envs"]

register_envs()


def __getattr__(name: str) -> Any:
    """Lazy exports: ``load_config`` (imports :mod:`track_env.io.config_loader` on first use)."""
    if name == "load_config":
        from track_env.io.config_loader import load_config  # noqa: PLC0415 (lazy by design)

        return load_config
    raise AttributeError(f"module 'track_env' has no attribute {name!r}")
