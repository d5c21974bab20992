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

Version 1 (issue 9) adds, reusing the modules above:

* :mod:`~track_env.env.config_v1`: :class:`EnvConfigV1` (epochs, measurement noise, hidden
  traffic, settlement events, grout lifting, v1 costs) and :func:`load_env_config_v1`;
* :mod:`~track_env.env.scenario_v1`: v1 reset draws (v0's plus hidden traffic);
* :mod:`~track_env.env.events`: Poisson settlement events growing over months;
* :mod:`~track_env.env.observation_v1`: action layout and observation keys as named constants,
  spaces, measured geometry and inspection results;
* :mod:`~track_env.env.environment_v1`: :class:`TrackMaintenanceEnvV1`.

``TrackMaintenanceEnv`` is exported lazily (PEP 562), so importing the observation helpers
does not import gymnasium; the registered entry point ``track_env.env:TrackMaintenanceEnv``
resolves through it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from track_env.env.environment import TrackMaintenanceEnv
    from track_env.env.environment_v1 import TrackMaintenanceEnvV1

__all__ = ["TrackMaintenanceEnv", "TrackMaintenanceEnvV1"]


def __getattr__(name: str) -> Any:
    """Lazy export of the environment classes (imports gymnasium on first use)."""
    if name == "TrackMaintenanceEnv":
        from track_env.env.environment import TrackMaintenanceEnv  # noqa: PLC0415

        return TrackMaintenanceEnv
    if name == "TrackMaintenanceEnvV1":
        from track_env.env.environment_v1 import TrackMaintenanceEnvV1  # noqa: PLC0415

        return TrackMaintenanceEnvV1
    raise AttributeError(f"module 'track_env.env' has no attribute {name!r}")
