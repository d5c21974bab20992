"""The maintenance environment (Gymnasium) over the long-term settlement loop.

Modules, one job each:

* :mod:`~track_env.env.config`: :class:`EnvConfig` (draws, costs, safety, reward scale) and
  :func:`load_env_config`;
* :mod:`~track_env.env.scenario`: the env's physics model, reset draws and options;
* :mod:`~track_env.env.segments`: maintenance segments and the static track profile;
* :mod:`~track_env.env.observation`: features, bounds, spaces, :func:`split_observation`
  and the action codes (what rules need, without the environment class);
* :mod:`~track_env.env.interventions`: masks and work (re-shimming, grouting, ``WorkDone``);
* :mod:`~track_env.env.costs`: the reward and its named terms;
* :mod:`~track_env.env.render`: image and text rendering;
* :mod:`~track_env.env.environment`: :class:`TrackMaintenanceEnv`, the thin Gymnasium class.

``TrackMaintenanceEnv`` is exported lazily (PEP 562), so importing the observation helpers
does not import gymnasium; the registered entry point ``track_env.env:TrackMaintenanceEnv``
resolves through it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from track_env.env.environment import TrackMaintenanceEnv

__all__ = ["TrackMaintenanceEnv"]


def __getattr__(name: str) -> Any:
    """Lazy export of :class:`TrackMaintenanceEnv` (imports gymnasium on first use)."""
    if name == "TrackMaintenanceEnv":
        from track_env.env.environment import TrackMaintenanceEnv  # noqa: PLC0415

        return TrackMaintenanceEnv
    raise AttributeError(f"module 'track_env.env' has no attribute {name!r}")
