"""The Gymnasium environment: maintenance decisions on the long-term settlement loop.

A thin adapter: the initial condition comes from :mod:`~track_env.env.scenario`, the
observation from :mod:`~track_env.env.observation`, masks and work from
:mod:`~track_env.env.interventions`, the reward from :mod:`~track_env.env.costs`, the physics
from :class:`~track_env.physics.longterm.LongTermSimulation`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from track_env.env.config import EnvConfig, load_env_config
from track_env.env.costs import CostModel
from track_env.env.interventions import (
    WorkDone,
    apply_work,
    can_adjust,
    can_grout,
    design_rail_level,
    remaining_adjustment,
)
from track_env.env.interventions import action_masks as flat_masks
from track_env.env.observation import (
    ADJUST,
    BOTH,
    GROUT,
    build_observation,
    observation_space,
    segment_features,
)
from track_env.env.render import render_rgb, render_text
from track_env.env.scenario import (
    base_config,
    check_options,
    draw_initial_condition,
    scenario_config,
)
from track_env.env.segments import Segments, TrackProfile
from track_env.physics.layout import make_layout
from track_env.physics.longterm import LongTermSimulation, LongTermState
from track_env.physics.params import ScenarioConfig

__all__ = ["TrackMaintenanceEnv"]


class TrackMaintenanceEnv(gym.Env):
    """Maintenance of a ballastless track over a settling subgrade.

    ## Description
    A high-speed vehicle runs over a CRTS I double-block ballastless track whose subgrade has a
    cosine differential settlement. Every step applies the chosen maintenance, then runs one
    iteration of the paper's long-term loop on the same physics core as ``track-env
    baseline``: a vehicle pass on the maintained track, the Li & Selig settlement over ΔN
    passes (self-adaptive so that the largest increment equals the threshold, capped by the
    decision interval), and the next pass on the new track, whose static state (solved once)
    gives the observation.

    ## Action Space
    ``MultiDiscrete([4] * n_segments)``: per maintenance segment 0 nothing, 1 adjust fasteners
    (re-shim to the design rail level within −4…+26 mm, 1 mm steps), 2 grout the gap, 3 both.
    ``action_masks()`` (sb3-contrib) masks grouting where the segment has no gap ≥ 0.1 mm and
    adjustment where re-shimming the segment alone would move no fastener (the same shim
    targets as the work: rounded, within range, ramped at ≤ 1 mm per fastener out of the
    fasteners left alone, :func:`~track_env.env.interventions.shim_targets`). A masked
    choice is not an
    error: that part of the action is skipped (no work, no cost) and counted in
    ``info["invalid_actions"]``. Values outside the space, and non-integer values (0.5),
    raise ``ValueError``.

    ## Observation Space
    ``observation_mode="dict"`` (default): a ``Dict``; ``"flat"``: the same, concatenated into
    one float32 ``Box`` (segments row-major, then dynamics, then time). Values are clipped to
    the bounds (:mod:`track_env.env.observation`).

    | key | shape | per | quantity [unit] | bounds |
    |---|---|---|---|---|
    | segments | 5 n | segment | max rail profile deviation from design [mm] | [0, 100] |
    | | | | max gap concrete–subgrade [mm] | [0, 100] |
    | | | | unsupported fraction of the springs | [0, 1] |
    | | | | least upward adjustment left [mm] | [0, 50] |
    | | | | peak subgrade stress of the last pass [kPa] | [0, 2000] |
    | dynamics | 4 | last pass | peak wheel–rail force [kN] | [0, 1000] |
    | | | | wheel-unloading rate | [−1, 1] |
    | | | | peak car-body acceleration [m/s²] | [0, 50] |
    | | | | ride index = acceleration / comfort limit | [0, 50] |
    | time | 2 | | elapsed, remaining fraction of the horizon | [0, 1] |

    ## Rewards
    reward = −(maintenance + ride quality + safety) × ``reward_scale``, where maintenance =
    fasteners re-shimmed × 2 rails × cost + grout m³ × cost + possession (once per step with any
    work); ride quality = ΔN × cost per pass × ride index² (the pass on the maintained track);
    safety = the penalty once, on termination (:class:`~track_env.env.costs.CostModel`). Each
    term is in ``info`` in currency (``cost_*``) and as its reward share (``reward_*``, summing
    exactly to the reward).

    ## Starting State
    ``reset`` draws amplitude, wavelength, position of the cosine settlement, a soil-strength
    scale, the strength ratio of a weak zone under the trough (so the settlement keeps growing
    there after repairs) and (optionally) an irregularity seed from ``EnvConfig.draws`` with
    ``self.np_random``. ``options`` pin any of: ``amplitude_mm`` [0, 100] mm, ``wavelength``
    [1, 400] m, ``centre`` (m on the model beam) or ``centre_offset`` (m from the zone centre,
    within ± half the zone), ``strength_scale`` [0.01, 100], ``weak_zone_ratio`` [0.01, 1],
    ``irregularity_seed`` (None or an integer ≥ 0), or ``scenario`` (a scenario name whose
    settlement is used, on uniform unscaled soil unless those are pinned too). A bad key or
    value raises ``ConfigError`` (a ``ValueError``) naming it; the env then holds no episode
    and ``step`` asks for a ``reset``.

    ## Episode End
    *Terminated* when the wheel-unloading rate of a pass exceeds the safety limit (penalty).
    *Truncated* when the horizon (years of traffic) is reached: a time limit in Gymnasium's
    sense; the remaining time is in the observation, so values stay well defined.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | config | "default" | ``configs/env`` name, path or an ``EnvConfig`` |
    | numerics | "fast" | fidelity preset of the physics |
    | observation_mode | "dict" | "dict" or "flat" |
    | render_mode | None | "rgb_array" or "ansi" |

    ## Version History
    * v0: first version. Issue 8 (h): the run-off ramp now bounds the fitted shim profile,
      not only each round's change (repeated re-shimming had built 6 mm steps at segment
      edges), and the adjustment mask uses the same targets as the work.
    """

    metadata = {"render_modes": ["rgb_array", "ansi"], "render_fps": 4}

    def __init__(
        self,
        config: str | EnvConfig = "default",
        numerics: str = "fast",
        observation_mode: str = "dict",
        render_mode: str | None = None,
    ) -> None:
        """Build the spaces and the physics model (no episode yet: call ``reset``)."""
        self.env_config = config if isinstance(config, EnvConfig) else load_env_config(config)
        if observation_mode not in ("dict", "flat"):
            raise ValueError(f"observation_mode = {observation_mode!r}; allowed: 'dict', 'flat'")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}; allowed: rgb_array, ansi, None")
        self.observation_mode = observation_mode
        self.render_mode = render_mode
        self.numerics = numerics
        self.base_config = base_config(self.env_config, numerics)
        layout = make_layout(self.base_config)
        self._window = layout.window
        self._beam_length = layout.length
        n = self.env_config.n_segments
        self.action_space = spaces.MultiDiscrete([4] * n)
        self.observation_space = observation_space(n, observation_mode)
        cfg = self.env_config
        self.cost_model = CostModel(cfg.costs, cfg.safety, cfg.reward_scale)
        self._reference_stress: float | None = None
        self.sim: LongTermSimulation | None = None
        self.state: LongTermState | None = None

    # ------------------------------------------------------------------------------------
    def scenario_config(self, draws: dict[str, Any]) -> ScenarioConfig:
        """The physics scenario of one episode from drawn/pinned values (see ``reset``)."""
        return scenario_config(self.base_config, draws)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray] | np.ndarray, dict[str, Any]]:
        """Start an episode: draw (or pin) the initial condition, run the first pass.

        Raises:
            ConfigError: a bad option key or value; the env then holds no episode.
        """
        super().reset(seed=seed)
        # no half-built episode survives a failed reset: step() then asks for a reset
        self.sim, self.state = None, None
        pinned = check_options(
            {} if options is None else options, self.env_config, self._beam_length
        )
        draws = draw_initial_condition(
            self.env_config, self.np_random, pinned, 0.5 * sum(self._window)
        )
        config = self.scenario_config(draws)
        sim = LongTermSimulation(config, reference_stress=self._reference_stress)
        self._reference_stress = sim.reference_stress
        self.draws, self.current_config = draws, config
        self.segments = Segments.over_window(sim, self.env_config.n_segments)
        self.design = design_rail_level(sim)
        state = sim.initial_state()
        self.last_pass = sim.run_pass(state)
        self.profile = TrackProfile.from_pass(self.last_pass)
        self.steps = 0
        self.sim, self.state = sim, state
        return self._observation(), self._info_base()

    # ------------------------------------------------------------------------------------
    def _check_ready(self, what: str) -> None:
        if self.sim is None:
            raise RuntimeError(
                f"call reset() before {what}: no episode is running "
                "(never reset, or the last reset failed)"
            )

    def _segment_features(self) -> np.ndarray:
        seg = self.segments
        return segment_features(
            np.abs(self.profile.rail_displacement - self.design) * 1e3,
            self.profile.gap * 1e3,
            remaining_adjustment(self.sim, self.state) * 1e3,
            self.last_pass.envelopes["subgrade_pressure_max_Pa"] / 1e3,
            seg.fastener_segment,
            seg.spring_segment,
            seg.count,
        )

    def _observation(self) -> dict[str, np.ndarray] | np.ndarray:
        years = self.sim.years(self.state.passes)
        return build_observation(
            self._segment_features(),
            self.last_pass.indices,
            self.env_config.safety.comfort_acceleration,
            years / self.env_config.horizon_years,
            self.observation_mode,
        )

    def _masks(self) -> tuple[np.ndarray, np.ndarray]:
        """(can adjust, can grout) per segment on the current state."""
        adjust = can_adjust(self.sim, self.state, self.profile, self.design, self.segments)
        return adjust, can_grout(self.profile, self.segments)

    def action_masks(self) -> np.ndarray:
        """Valid choices per segment, flattened (n_segments × 4) for MaskablePPO."""
        self._check_ready("action_masks()")
        return flat_masks(*self._masks())

    def _parse_action(self, action: Any) -> np.ndarray:
        n = self.segments.count
        raw = np.asarray(action)
        space = f"MultiDiscrete([4] * {n}): one integer in 0..3 per segment"
        if raw.dtype.kind not in "iubf":
            raise ValueError(f"action {raw.tolist()!r} is outside {space}")
        flat = raw.reshape(-1)
        if raw.dtype.kind == "f":
            bad = ~np.isfinite(flat) | (flat != np.round(flat))
            if np.any(bad):
                raise ValueError(
                    f"action {raw.tolist()} has non-integer value(s) {flat[bad].tolist()}; "
                    f"allowed: {space}"
                )
        act = flat.astype(np.int64)
        if act.shape != (n,) or np.any((act < 0) | (act > 3)):
            raise ValueError(f"action {raw.tolist()} is outside {space}")
        return act

    # ------------------------------------------------------------------------------------
    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Maintain, then run one settlement-update iteration and the pass after it."""
        self._check_ready("step()")
        act = self._parse_action(action)
        env, sim = self.env_config, self.sim
        want_grout = (act == GROUT) | (act == BOTH)
        want_adjust = (act == ADJUST) | (act == BOTH)
        adjustable, groutable = self._masks()
        invalid = int(
            np.count_nonzero(want_grout & ~groutable) + np.count_nonzero(want_adjust & ~adjustable)
        )
        grout, adjust = want_grout & groutable, want_adjust & adjustable
        state, done = apply_work(
            sim, self.state, self.profile, self.design, self.segments, grout, adjust
        )
        done = dataclasses.replace(done, invalid_choices=invalid)
        # the pass on the maintained track drives the update; without work it is the last one
        driving = sim.run_pass(state) if done.any else self.last_pass
        remaining = sim.horizon_passes(env.horizon_years) - state.passes
        update = sim.advance(state, driving, max_passes=remaining)
        reward, reward_info = self.cost_model(done, update.delta_passes, driving.indices)
        terminated = self.cost_model.unsafe(driving.indices)
        # the next pass solves the new static state once; the observation reads it from there
        self.state = update.state
        self.last_pass = sim.run_pass(self.state)
        self.profile = TrackProfile.from_pass(self.last_pass)
        self.steps += 1
        years = sim.years(self.state.passes)
        truncated = (not terminated) and (
            years >= env.horizon_years * (1 - 1e-9) or self.steps >= sim.params.loop.max_iterations
        )
        info = self._info_base()
        info.update(reward_info)
        info.update(self._work_info(done))
        info["delta_passes"] = update.delta_passes
        info["pass_indices"] = dict(driving.indices)
        return self._observation(), reward, bool(terminated), bool(truncated), info

    @staticmethod
    def _work_info(done: WorkDone) -> dict[str, Any]:
        return {
            "fasteners_adjusted": done.fasteners_adjusted,
            "fasteners_clipped": done.clipped_fasteners,
            "largest_shim_change_mm": done.shim_change_mm,
            "grout_volume_m3": done.grout_volume_m3,
            "segments_adjusted": len(done.segments_adjusted),
            "segments_grouted": len(done.segments_grouted),
            "invalid_actions": done.invalid_choices,
        }

    def _info_base(self) -> dict[str, Any]:
        return {
            "years": self.sim.years(self.state.passes),
            "passes": self.state.passes,
            "iteration": self.state.iteration,
            "indices": dict(self.last_pass.indices),
            "draws": dict(self.draws),
        }

    # ------------------------------------------------------------------------------------
    def render(self) -> np.ndarray | str | None:
        """``rgb_array``: rail profile, gaps and stress along x; ``ansi``: a text summary."""
        if self.render_mode is None or self.sim is None:
            return None
        if self.render_mode == "ansi":
            return render_text(self, self._segment_features())
        return render_rgb(self)
