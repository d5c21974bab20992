"""One monitored zone: its physics, its draws, its works and its bookkeeping.

A :class:`Site` is a monitored zone with its own coupled vehicle–track model and long-term
loop (:class:`~track_env.physics.longterm.LongTermSimulation`), its own settlement events,
maintenance segments, design rail level, fitted shims, last inspection and recording-car
measurement. The single-zone environment
(:class:`~track_env.env.environment.TrackMaintenanceEnv`) holds one site, the line
environment (:class:`~track_env.env.line.TrackMaintenanceLineEnv`) holds K: both start, work,
inspect, measure and advance a zone through the same methods. A site's passes are requested
as :data:`~track_env.env.pass_requests.PassRequest` s by its generator methods
(``*_gen``, the protocol of :func:`~track_env.env.pass_requests.drive`), so a batched driver
can run them; the plain methods run them at once, at the site's speed.

Line-only parts: the site catalogue (:func:`draw_site`; the transition's settlement step
:func:`step_profile` and support-stiffness step :func:`stiffness_step_profile`), the recipes
a line's action gives per site (:class:`Recipe`) and the pass speed: a site under a
temporary speed restriction runs its passes at the restricted speed (the physics sees it).

Sign convention: displacements, settlement and gaps are downward positive.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Generator
from enum import IntEnum
from typing import Any

import numpy as np

from track_env.env.events import EventParams, SettlementEvents, draw_events
from track_env.env.interventions import (
    GroutLiftParams,
    WorkDone,
    can_adjust,
    design_rail_level,
    remaining_adjustment,
)
from track_env.env.line_config import SITE_TYPES, LineConfig
from track_env.env.observation import (
    SegmentWork,
    inspection_result,
    measured_geometry,
    segment_reduce,
)
from track_env.env.pass_requests import PassRequest, StepGen
from track_env.env.scenario import scenario_config
from track_env.env.segments import Segments, TrackProfile
from track_env.env.step import EpochEnd, epoch_iterations, possession_work
from track_env.physics.longterm import LongTermSimulation, LongTermState
from track_env.physics.params import ScenarioConfig
from track_env.physics.system import PassResult

__all__ = [
    "RECIPES",
    "Recipe",
    "Site",
    "apply_step",
    "apply_stiffness_step",
    "draw_site",
    "recipe_choices",
    "site_config",
    "site_events",
    "step_profile",
    "stiffness_step_profile",
]


class Recipe(IntEnum):
    """What a line's action asks for one site (applied only under a possession)."""

    NOTHING = 0
    """No work."""
    RESHIM = 1
    """Re-shim the site's segments whose measured deviation exceeds ``reshim_threshold_mm``."""
    GROUT = 2
    """Grout the gaps under every segment of the site."""
    LIFT_RESHIM = 3
    """Grout-lift every segment (fill the gap, lift the slab toward design), then re-shim."""


RECIPES = len(Recipe)
"""Choices per site in the action."""


def draw_site(
    cfg: LineConfig, kind: str, rng: np.random.Generator, window_centre: float
) -> dict[str, Any]:
    """The initial condition of one site of type ``kind``, drawn with ``rng``.

    Always drawn in this order, whatever the type (so one type's ranges shift no other
    draw): cosine amplitude, wavelength, centre offset, soil-strength scale, weak-zone ratio,
    (an irregularity seed if the type's draws ask for one), step depth, ramp length, the
    side of the step that settled (+1: the side of larger x), and (only if the type has a
    support-stiffness step, a ``stiffness_ratio`` range above 1) the structure side's support
    stiffness over the embankment side's (else 1.0, no draw).

    Args:
        cfg: the line's configuration (the catalogue).
        kind: a name of :data:`~track_env.env.line_config.SITE_TYPES`.
        rng: the env's ``np_random``.
        window_centre: centre of the site's monitored zone [m].

    Returns:
        The site's draws (``info["draws"]["sites"][k]``).
    """
    st = cfg.site_types.get(kind)
    d = st.draws
    out: dict[str, Any] = {
        "site_type": kind,
        "amplitude_mm": float(rng.uniform(d.amplitude_mm.low, d.amplitude_mm.high)),
        "wavelength": float(rng.uniform(d.wavelength.low, d.wavelength.high)),
        "centre_offset": float(rng.uniform(d.centre_offset.low, d.centre_offset.high)),
        "strength_scale": float(rng.uniform(d.strength_scale.low, d.strength_scale.high)),
        "weak_zone_ratio": float(rng.uniform(d.weak_zone_ratio.low, d.weak_zone_ratio.high)),
        "irregularity_seed": int(rng.integers(0, 2**31 - 1)) if d.irregularity else None,
        "step_mm": float(rng.uniform(st.step_mm.low, st.step_mm.high)),
        "ramp_m": float(rng.uniform(st.ramp_m.low, st.ramp_m.high)),
        "step_side": 1 if rng.uniform() < 0.5 else -1,
    }
    ratio = st.stiffness_ratio
    out["stiffness_ratio"] = (
        float(rng.uniform(ratio.low, ratio.high)) if st.has_stiffness_step else 1.0
    )
    out["centre"] = window_centre + out["centre_offset"]
    return out


def site_events(
    cfg: LineConfig, kind: str, rng: np.random.Generator, window: tuple[float, float]
) -> SettlementEvents:
    """The settlement events of one site over the episode (its type's rate, the line's shape)."""
    shape = {f.name: getattr(cfg.events, f.name) for f in dataclasses.fields(cfg.events)}
    rate = cfg.site_types.get(kind).event_rate_per_year
    params = EventParams(rate_per_year=rate, **shape)  # the single zone's event model
    return draw_events(rng, params, *window, cfg.horizon_years)


def step_profile(
    x: np.ndarray,
    window: tuple[float, float],
    centre: float,
    depth_m: float,
    ramp_m: float,
    side: int,
) -> np.ndarray:
    """Settlement of a transition at the subgrade springs ``x`` [m], downward positive.

    The structure side (``x < centre`` for ``side = +1``) does not settle; over ``ramp_m``
    around ``centre`` the settlement rises (half cosine) to ``depth_m`` on the embankment side,
    and from there it fades (half cosine) back to 0 at the monitored zone's end. The fade
    is the model's: its settlement is relative to the undisturbed line, which the beam ends
    and the zone's edges stand on, so a step that never returned would open a gap at the
    zone's edge; the fade spans the rest of the zone (≥ 15 m for the catalogue's positions),
    much longer than the ramp, so the step at the transition is what the vehicle meets.

    Args:
        x: positions along the model beam [m].
        window: start and end of the monitored zone [m].
        centre: middle of the ramp [m].
        depth_m: settlement of the embankment side at the ramp's end [m].
        ramp_m: length of the ramp [m].
        side: +1 if the embankment (settled) side is toward larger x, −1 toward smaller x.
    """
    x = np.asarray(x, dtype=float)
    u = side * (x - centre)  # distance into the embankment side
    end = (window[1] - centre) if side > 0 else (centre - window[0])
    half = 0.5 * ramp_m
    rise = _ramp(u, ramp_m)
    span = max(end - half, 1e-9)
    fade = 0.5 * (1.0 + np.cos(np.pi * np.clip((u - half) / span, 0.0, 1.0)))
    return depth_m * rise * fade


def _ramp(u: np.ndarray, ramp_m: float) -> np.ndarray:
    """0 on the structure side, a half cosine over ``ramp_m`` around u = 0, 1 beyond it."""
    return 0.5 * (1.0 - np.cos(np.pi * np.clip((u + 0.5 * ramp_m) / ramp_m, 0.0, 1.0)))


def stiffness_step_profile(
    x: np.ndarray, centre: float, ramp_m: float, side: int, ratio: float
) -> np.ndarray:
    """Support stiffness factor of a transition at the subgrade springs ``x`` (dimensionless).

    The structure side (``x < centre`` for ``side = +1``, the side that does not settle) is
    ``ratio`` times as stiff as the embankment side (factor 1, the configured subgrade);
    between them the same half-cosine ramp over ``ramp_m`` as the settlement step of
    :func:`step_profile`. It stays stiff to the beam's end: the structure goes on.

    Args:
        x: positions along the model beam [m].
        centre: middle of the ramp [m].
        ramp_m: length of the ramp [m].
        side: +1 if the embankment side is toward larger x, −1 toward smaller x.
        ratio: structure-side stiffness / embankment-side stiffness (≥ 1).
    """
    u = side * (np.asarray(x, dtype=float) - centre)  # distance into the embankment side
    return ratio - (ratio - 1.0) * _ramp(u, ramp_m)


def apply_step(sim: LongTermSimulation, profile: np.ndarray, weak_zone_ratio: float) -> None:
    """Give ``sim`` a transition's opening settlement and its weak soil, in place.

    The profile becomes the settlement at opening (``initial_settlement``, what the cosine
    trough is for the other types) and the soil under it weakens with its shape,
    1 − (1 − ratio)·s₀(x)/max s₀ (``strength_factor``, the rule the simulation applies to a
    trough): the settled embankment side keeps settling faster than the structure's side.
    """
    peak = float(np.max(profile))
    shape = profile / peak if peak > 0 else np.zeros_like(profile)
    sim.initial_settlement = np.asarray(profile, dtype=float)
    sim.strength_factor = 1.0 - (1.0 - weak_zone_ratio) * np.clip(shape, 0.0, 1.0)


def apply_stiffness_step(sim: LongTermSimulation, factor: np.ndarray) -> None:
    """Give ``sim`` a transition's support stiffness step (per-spring factor), in place.

    The physics gets the factor as its support stiffness profile
    (:meth:`~track_env.physics.system.TrackSystem.set_support_stiffness`), and the soil's
    strength is scaled by the same factor (``strength_factor``): the structure's support is
    stiffer because it is stronger (modulus and strength of a support rise together), and
    stiffer springs draw more of the load onto themselves, which on unchanged soil would make
    the structure side settle faster than the embankment it is meant to outlast.
    """
    sim.system.set_support_stiffness(factor)
    sim.strength_factor = sim.strength_factor * np.asarray(factor, dtype=float)


def recipe_choices(recipe: int, reshim: np.ndarray) -> np.ndarray:
    """Per-segment works (:class:`~track_env.env.observation.SegmentWork`) of a recipe.

    Args:
        recipe: a :class:`Recipe`.
        reshim: per segment, whether the re-shim recipe treats it (measured beyond the
            threshold).
    """
    n = len(reshim)
    if recipe == Recipe.RESHIM:
        return np.where(reshim, SegmentWork.RESHIM, SegmentWork.NOTHING).astype(np.int64)
    if recipe == Recipe.GROUT:
        return np.full(n, SegmentWork.GROUT, dtype=np.int64)
    if recipe == Recipe.LIFT_RESHIM:
        return np.full(n, SegmentWork.LIFT_RESHIM, dtype=np.int64)
    return np.zeros(n, dtype=np.int64)


class Site:
    """One monitored zone during an episode (the single-zone env's, or one of a line's).

    Args:
        index: the site's position in the line (0 … K − 1; 0 for the single zone).
        config: the site's physics scenario (its drawn condition and traffic).
        draws: its draws (:func:`draw_site` for a line's site, with ``site_type``; the
            single-zone env's :func:`~track_env.env.scenario.draw_episode`, without).
        events: its settlement events.
        n_segments: maintenance segments over its zone.
        reference_stress: the flat-track driving pressure [Pa], shared by all sites (it
            depends only on vehicle, track, numerics and law), ``None``: computed here.
        first_pass: run the first pass now; ``False``: the caller runs :meth:`start_gen`
            (the site has no ``last_pass`` until then).
    """

    def __init__(
        self,
        index: int,
        config: ScenarioConfig,
        draws: dict[str, Any],
        events: SettlementEvents,
        n_segments: int,
        reference_stress: float | None = None,
        first_pass: bool = True,
    ) -> None:
        self.index, self.draws, self.events = index, draws, events
        self.kind: str | None = draws.get("site_type")
        self.kind_index = None if self.kind is None else SITE_TYPES.index(self.kind)
        self.config = config
        sim = LongTermSimulation(config, reference_stress=reference_stress)
        if draws.get("step_mm", 0.0) > 0.0:
            lay = sim.system.layout
            profile = step_profile(
                lay.spring_x,
                lay.window,
                float(draws["centre"]),
                float(draws["step_mm"]) * 1e-3,
                float(draws["ramp_m"]),
                int(draws["step_side"]),
            )
            apply_step(sim, profile, float(draws["weak_zone_ratio"]))
        if draws.get("stiffness_ratio", 1.0) > 1.0:  # the structure side's stiffer support
            lay = sim.system.layout
            stiffness = stiffness_step_profile(
                lay.spring_x,
                float(draws["centre"]),
                float(draws["ramp_m"]),
                int(draws["step_side"]),
                float(draws["stiffness_ratio"]),
            )
            apply_stiffness_step(sim, stiffness)
        self.sim = sim
        self.n_segments = n_segments
        self.segments = Segments.over_window(sim, n_segments)
        self.design = design_rail_level(sim)
        self.state: LongTermState = sim.initial_state()
        self.restricted = False
        self.restricted_speed_kmh: float | None = None
        self.inspection = np.zeros((n_segments, 2))
        self.inspected_at: float | None = None
        self.worked_at = np.full(n_segments, np.nan)
        self.measured = np.zeros((n_segments, 2))
        self.limit_class = 0
        if first_pass:
            self._drive(self.start_gen())

    def start_gen(self) -> StepGen:
        """The episode's first pass, as a generator of its request (sets ``last_pass``)."""
        self.last_pass: PassResult = yield self._request(self.state)
        self.profile = TrackProfile.from_pass(self.last_pass)

    def start(self) -> None:
        """Run the episode's first pass now (a site built with ``first_pass=False``)."""
        self._drive(self.start_gen())

    # ------------------------------------------------------------------------------------
    @property
    def speed_kmh(self) -> float | None:
        """Speed of the site's passes [km/h]; ``None``: the line speed (the scenario's)."""
        return self.restricted_speed_kmh if self.restricted else None

    @property
    def years(self) -> float:
        """Service years reached."""
        return self.sim.years(self.state.passes)

    @property
    def capped(self) -> bool:
        """Whether the loop reached its ``max_iterations`` cap (a numerical cap)."""
        return bool(self.state.iteration >= self.sim.params.loop.max_iterations)

    def run_pass(self, state: LongTermState) -> PassResult:
        """A pass on ``state`` at the site's current speed."""
        return self._run(self.sim.condition(state))

    def _request(self, state: LongTermState) -> PassRequest:
        return self.sim.pass_model, self.sim.condition(state)

    def _drive(self, gen: Generator[PassRequest, PassResult, Any]) -> Any:
        """Run one of the ``*_gen`` methods here, each pass at the site's current speed."""
        try:
            _, condition = next(gen)
            while True:
                _, condition = gen.send(self._run(condition))
        except StopIteration as stop:
            return stop.value

    def _run(self, condition: Any) -> PassResult:
        if self.speed_kmh is None:  # exactly the standalone run's call at line speed
            return self.sim.pass_model.run_pass(condition=condition)
        return self.sim.pass_model.run_pass(speed_kmh=self.speed_kmh, condition=condition)

    def restrict(self, speed_kmh: float) -> None:
        """Put the site under a speed restriction now; its last pass is re-run at that speed."""
        if self.restricted:
            return
        self.restricted, self.restricted_speed_kmh = True, float(speed_kmh)
        self.last_pass = self.run_pass(self.state)
        self.profile = TrackProfile.from_pass(self.last_pass)

    # ------------------------------------------------------------------------------------
    def measure(self, rng: np.random.Generator, noise_mm: float | None) -> np.ndarray:
        """Recording-car geometry per segment ``(n_segments, 2)`` [mm]; stored as ``measured``.

        Args:
            rng: the env's ``np_random`` (the noise).
            noise_mm: σ of the N(0, σ) noise [mm]; ``None`` or 0: the true values.
        """
        true = self.true_geometry()
        if noise_mm:
            true = np.maximum(true + rng.normal(0.0, noise_mm, true.shape), 0.0)
        self.measured = true
        return true

    def true_geometry(self) -> np.ndarray:
        """Noise-free geometry per segment ``(n_segments, 2)`` [mm] (deviation, 10 m chord).

        Per segment: the max rail deviation from design and the max 10 m mid-chord offset.
        """
        lay = self.sim.system.layout
        return measured_geometry(
            self.profile.rail_displacement,
            self.design,
            lay.fastener_x,
            self.segments.fastener_segment,
            self.n_segments,
        )

    @property
    def severity(self) -> float:
        """Largest measured deviation from design [mm] (the fill order reads it)."""
        return float(np.max(self.measured[:, 0]))

    @property
    def level_mm(self) -> float:
        """Longitudinal level: the largest measured 10 m mid-chord offset [mm]."""
        return float(np.max(self.measured[:, 1]))

    def can_reshim(self) -> np.ndarray:
        """Per segment, whether re-shimming would move a fastener (the only work masked).

        Known to the operator: the fitted shims are on record, the geometry is measured.
        """
        return can_adjust(self.sim, self.state, self.profile, self.design, self.segments)

    def reshim_segments(self, threshold_mm: float) -> np.ndarray:
        """Segments the re-shim recipe treats: measured beyond the threshold and adjustable."""
        return (self.measured[:, 0] > threshold_mm) & self.can_reshim()

    def recipe_mask(self, threshold_mm: float) -> np.ndarray:
        """Which recipes are possible, ``(RECIPES,)`` booleans.

        Only the re-shim is ever masked: when no segment beyond the threshold has a fastener
        that would move (the fitted shims are on record, the geometry is measured). Gaps are
        hidden, so grouting and lifting are never masked.
        """
        mask = np.ones(RECIPES, dtype=bool)
        mask[Recipe.RESHIM] = bool(np.any(self.reshim_segments(threshold_mm)))
        return mask

    def plan(
        self, recipe: int, threshold_mm: float, params: GroutLiftParams
    ) -> tuple[LongTermState, WorkDone]:
        """The state and work a recipe would give now (the site is not changed)."""
        return self.work(recipe_choices(recipe, self.reshim_segments(threshold_mm)), params)

    def work(self, choices: np.ndarray, params: GroutLiftParams) -> tuple[LongTermState, WorkDone]:
        """The state and work per-segment choices would give now (the site is not changed).

        Args:
            choices: a :class:`~track_env.env.observation.SegmentWork` per segment.
            params: the grout-lift limits.
        """
        return possession_work(
            self.sim, self.state, self.profile, self.design, self.segments, choices, params
        )

    def commit(self, state: LongTermState) -> None:
        """Take the planned work (:meth:`plan`'s state); :meth:`commit_gen`, run at once."""
        self._drive(self.commit_gen(state))

    def commit_gen(self, state: LongTermState, rerun: bool = True) -> StepGen:
        """Take the planned work (:meth:`work`'s state), as a generator of its pass request.

        The treated site is released from any restriction, segments whose lift or shims
        changed count as worked now, its pass on the maintained track runs at line speed,
        and the crews inspect what they leave.

        Args:
            state: the worked state.
            rerun: run the pass on the maintained track; ``False`` (nothing was changed and
                the last pass ran at line speed): keep the last pass.
        """
        before, self.state = self.state, state
        seg = self.segments
        lifted = seg.any_per_segment(state.lift != before.lift, on="spring")
        shimmed = seg.any_per_segment(state.shims != before.shims, on="fastener")
        self.restricted, self.restricted_speed_kmh = False, None
        if rerun:
            self.last_pass = yield self._request(state)
            self.profile = TrackProfile.from_pass(self.last_pass)
        self.worked_at[lifted | shimmed] = self.years
        self.inspect()

    def inspect(self) -> None:
        """Record the true gap depth and unsupported fraction per segment, now."""
        self.inspection = inspection_result(
            self.profile.gap, self.segments.spring_segment, self.n_segments
        )
        self.inspected_at = self.years

    # ------------------------------------------------------------------------------------
    def advance(
        self,
        end_passes: float,
        unsafe: Any,
        restricted_speed_kmh: float | None,
    ) -> tuple[EpochEnd, list[float]]:
        """Settlement iterations up to ``end_passes`` (the single-zone ``epoch_iterations``).

        Every pass runs at the site's speed. With ``restricted_speed_kmh`` given (the
        restriction is enabled), a pass at line speed whose wheel-unloading rate exceeds the
        limit restricts the site at once and is run again at the restricted speed; only a
        pass still unsafe there ends the loop (the episode's safety end).

        Args:
            end_passes: cumulative vehicle passes of the epoch's end.
            unsafe: whether a pass's indices exceed the unloading-rate limit.
            restricted_speed_kmh: the restriction's speed, ``None``: restriction disabled.

        Returns:
            The epoch's end and, per iteration record, the speed of its driving pass [km/h].
        """
        gen = self.advance_gen(end_passes, unsafe)
        speeds = [float(self.last_pass.speed_kmh)]
        try:
            _, condition = next(gen)
            while True:
                result = self._run(condition)
                if restricted_speed_kmh is not None and not self.restricted:
                    if unsafe(result.indices):
                        self.restricted = True
                        self.restricted_speed_kmh = float(restricted_speed_kmh)
                        result = self._run(condition)
                speeds.append(float(result.speed_kmh))
                _, condition = gen.send(result)
        except StopIteration as stop:
            epoch: EpochEnd = stop.value
        return epoch, speeds[: len(epoch.records)]

    def advance_gen(
        self, end_passes: float, unsafe: Any, one_iteration: bool = False
    ) -> Generator[PassRequest, PassResult, EpochEnd]:
        """Settlement iterations up to ``end_passes``, as a generator of their pass requests.

        The last pass drives the first iteration; the site takes the epoch's end state and
        last pass (:func:`~track_env.env.step.epoch_iterations`).

        Args:
            end_passes: cumulative vehicle passes of the epoch's end.
            unsafe: whether a pass's indices exceed the unloading-rate limit (ends the loop).
            one_iteration: stop after one iteration.
        """
        epoch = yield from epoch_iterations(
            self.sim,
            self.state,
            self.last_pass,
            end_passes,
            self.events,
            unsafe,
            one_iteration=one_iteration,
        )
        self.state, self.last_pass = epoch.state, epoch.last_pass
        self.profile = TrackProfile.from_pass(epoch.last_pass)
        return epoch

    # ------------------------------------------------------------------------------------
    def adjustment_left_per_segment(self) -> np.ndarray:
        """Least upward fastener adjustment left per segment ``(n_segments,)`` [mm]."""
        left = remaining_adjustment(self.sim, self.state) * 1e3
        return segment_reduce(left, self.segments.fastener_segment, self.n_segments, "min")

    def adjustment_left_mm(self) -> float:
        """Least upward fastener adjustment left over the site's segments [mm]."""
        return float(np.min(self.adjustment_left_per_segment()))

    def years_since_work_per_segment(self) -> np.ndarray:
        """Years since each segment was last worked (the elapsed time if never) [year]."""
        years = self.years
        return np.where(np.isnan(self.worked_at), years, years - self.worked_at)

    def years_since_work(self) -> float:
        """Years since the site was last worked (the elapsed time if never) [year]."""
        if np.all(np.isnan(self.worked_at)):
            return self.years
        return float(self.years - np.nanmax(self.worked_at))

    def years_since_inspection(self) -> float:
        """Years since the last inspection (the elapsed time if never) [year]."""
        return self.years - (self.inspected_at or 0.0)


def site_config(base: ScenarioConfig, draws: dict[str, Any]) -> ScenarioConfig:
    """The physics scenario of one site (its drawn condition, the line's traffic)."""
    keys = ("amplitude_mm", "wavelength", "centre", "strength_scale", "weak_zone_ratio")
    d = {k: draws[k] for k in keys}
    d["irregularity_seed"] = draws.get("irregularity_seed")
    d["traffic_volume_scale"] = draws["traffic_volume_scale"]
    d["traffic_growth_per_year"] = draws["traffic_growth_per_year"]
    return scenario_config(base, d)
