"""The maintenance environment (Gymnasium) over the long-term settlement loop.

Modules, one job each:

* :mod:`~track_env.env.config`: :class:`~track_env.env.config.EnvConfig` (draws, traffic,
  events, measurement, decision clock, grout lifting, costs, safety, reward scale) and
  :func:`~track_env.env.config.load_env_config`;
* :mod:`~track_env.env.scenario`: the env's physics model, reset draws and options;
* :mod:`~track_env.env.events`: Poisson settlement events growing over months;
* :mod:`~track_env.env.segments`: maintenance segments and the static track profile;
* :mod:`~track_env.env.observation`: action codes (:class:`Campaign`, :class:`SegmentWork`),
  observation keys, bounds, spaces, measured geometry and inspection results (what rules need,
  without the environment class);
* :mod:`~track_env.env.interventions`: re-shimming, grouting, grout lifting, ``WorkDone``;
* :mod:`~track_env.env.step`: a step's physics (possession work, settlement iterations);
* :mod:`~track_env.env.site`: :class:`~track_env.env.site.Site`, one monitored zone (its
  physics, work, inspection, measurement and settlement iterations): the single-zone env
  holds one, the line env K;
* :mod:`~track_env.env.costs`: the reward and its named terms;
* :mod:`~track_env.env.pass_requests`: reset and step as generators of vehicle passes;
* :mod:`~track_env.env.batched`: many envs' passes in one batched call;
* :mod:`~track_env.env.environment`: :class:`TrackMaintenanceEnv`, the single-zone class;
* :mod:`~track_env.env.line` (with :mod:`~track_env.env.line_config`,
  :mod:`~track_env.env.line_observation`, :mod:`~track_env.env.resources`,
  :mod:`~track_env.env.limits`): :class:`~track_env.env.line.TrackMaintenanceLineEnv`, a line
  of K sites sharing possessions, crews and a budget.

The registered ids are frozen configurations of these two classes (``track_env.registration``):
``TrackMaintenance-v1``, ``TrackMaintenanceFast-v1`` and ``TrackMaintenanceSurrogate-v1`` build
``TrackMaintenanceEnv``; ``TrackMaintenanceLine-v2`` and ``TrackMaintenanceLineFast-v2`` build
``TrackMaintenanceLineEnv``. Both classes are exported lazily (PEP 562), so importing the action
codes does not import gymnasium; the registered entry points
``track_env.env:TrackMaintenanceEnv`` and ``track_env.env:TrackMaintenanceLineEnv`` resolve
through it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from track_env.env.observation import Campaign, SegmentWork

if TYPE_CHECKING:
    from track_env.env.environment import TrackMaintenanceEnv
    from track_env.env.line import TrackMaintenanceLineEnv

__all__ = ["Campaign", "SegmentWork", "TrackMaintenanceEnv", "TrackMaintenanceLineEnv"]


def __getattr__(name: str) -> Any:
    """Lazy export of the environment classes (imports gymnasium on first use)."""
    if name == "TrackMaintenanceEnv":
        from track_env.env.environment import TrackMaintenanceEnv  # noqa: PLC0415

        return TrackMaintenanceEnv
    if name == "TrackMaintenanceLineEnv":
        from track_env.env.line import TrackMaintenanceLineEnv  # noqa: PLC0415

        return TrackMaintenanceLineEnv
    raise AttributeError(f"module 'track_env.env' has no attribute {name!r}")
