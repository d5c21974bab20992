"""The single-zone env and the line env run a zone through one class, :class:`Site`."""

from __future__ import annotations

import numpy as np
import pytest

from track_env.env.environment import TrackMaintenanceEnv
from track_env.env.line import TrackMaintenanceLineEnv
from track_env.env.observation import (
    OBS_INSPECTION,
    OBS_MAINTENANCE,
    Campaign,
    SegmentWork,
    make_action,
    per_segment,
)
from track_env.env.site import Site
from track_env.env.step import epoch_end_years

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def test_both_envs_hold_sites_and_expose_the_zone_through_them() -> None:
    env = TrackMaintenanceEnv(numerics="fast", config={"horizon_years": 1.0})
    assert env.site is None and env.sim is None  # no episode yet
    env.reset(seed=1)
    assert isinstance(env.site, Site)
    assert env.sim is env.site.sim and env.state is env.site.state
    assert env.last_pass is env.site.last_pass and env.draws is env.site.draws
    line = TrackMaintenanceLineEnv(config={"n_sites": 2, "horizon_years": 1.0})
    line.reset(seed=1)
    assert all(type(s) is Site for s in line.sites)


def test_a_site_run_as_the_line_runs_it_gives_the_zone_env_s_numbers() -> None:
    """A site built from the zone env's draws and driven pass by pass (the line's way) gives
    the zone env's first pass, possession, inspection and epoch bit for bit."""
    # a coarse threshold: a few iterations in the epoch are as good a check as many
    env = TrackMaintenanceEnv(
        numerics="fast", config={"horizon_years": 2.0, "settlement_threshold_mm": 3.0}
    )
    env.reset(seed=4)
    cfg, n = env.env_config, env.n_segments
    site = Site(0, env.current_config, dict(env.draws), env.events, n)
    assert site.last_pass.indices == env.last_pass.indices
    np.testing.assert_array_equal(site.true_geometry(), env.site.true_geometry())

    end = env.sim.horizon_passes(epoch_end_years(0, cfg.decision_interval_years, 2.0))
    choices = np.full(n, SegmentWork.LIFT_RESHIM)
    obs, _, _, _, info = env.step(make_action(Campaign.POSSESSION, choices))
    state, done = site.work(choices, cfg.grout_lift)
    assert done.any and done.fasteners_adjusted == info["fasteners_adjusted"]
    site.commit(state)  # runs the pass on the maintained track, the crews inspect
    epoch, _ = site.advance(end, env.cost_model.unsafe, None)

    assert len(epoch.records) == len(info["iterations"])
    np.testing.assert_array_equal(site.state.strain, env.state.strain)
    assert site.state.passes == env.state.passes
    np.testing.assert_array_equal(site.state.shims, env.state.shims)
    np.testing.assert_array_equal(site.state.lift, env.state.lift)
    assert site.last_pass.indices == env.last_pass.indices
    np.testing.assert_array_equal(
        per_segment(obs[OBS_INSPECTION]), site.inspection.astype(np.float32)
    )
    maintenance = np.stack(
        [site.adjustment_left_per_segment(), site.years_since_work_per_segment()], axis=1
    )
    np.testing.assert_array_equal(
        per_segment(obs[OBS_MAINTENANCE]), np.clip(maintenance, 0, [50, 100]).astype(np.float32)
    )
