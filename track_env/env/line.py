"""The line environment: K monitored sites sharing possessions, crews and a yearly budget.

Built on the single-zone environment's version-neutral modules: each site
(:class:`~track_env.env.site.Site`) is a monitored zone with its own physics and long-term
loop; :mod:`~track_env.env.resources` fills a possession within its capacity and the budget;
:mod:`~track_env.env.limits` grades the sites and imposes the speed restriction;
:mod:`~track_env.env.line_observation` is the observation and action layout. Registered as
``TrackMaintenanceLine-v2`` (full numerics) and ``TrackMaintenanceLineFast-v2`` (fast numerics)
(:data:`track_env.registration.LINE_ENV_VERSIONS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from track_env.env.config import resolve_validated
from track_env.env.costs import work_costs
from track_env.env.interventions import WorkDone
from track_env.env.limits import limit_class, next_restriction
from track_env.env.line_config import SITE_TYPES, LineConfig, load_line_config
from track_env.env.line_observation import (
    OBS_LINE,
    OBS_SITE_DYNAMICS,
    OBS_SITE_INSPECTION,
    OBS_SITE_MAINTENANCE,
    OBS_SITE_MEASURED,
    OBS_SITE_STATUS,
    OBS_SITE_TYPE,
    build_line_observation,
    line_action_nvec,
    line_observation_space,
    parse_line_action,
)
from track_env.env.observation import CAMPAIGNS, Campaign
from track_env.env.resources import Budget, fill_possession
from track_env.env.scenario import (
    TRAFFIC_OPTIONS,
    check_env_arguments,
    check_traffic_options,
    draw_traffic,
    zone_model,
)
from track_env.env.site import Recipe, Site, draw_site, site_config, site_events
from track_env.env.step import epoch_end_years, horizon_reached
from track_env.physics.pass_cache import CachedPassModel, PassCache
from track_env.physics.track_params import NumericsParams
from track_env.physics.validation import ConfigError

__all__ = ["LINE_OPTION_KEYS", "TrackMaintenanceLineEnv", "resolve_line_config"]

LINE_OPTION_KEYS = ("site_types", *TRAFFIC_OPTIONS)
"""Every key ``reset(options=...)`` accepts."""

COST_TERMS = (
    "possession",
    "mobilisation",
    "work",
    "inspection",
    "ride_quality",
    "delay",
    "safety",
)
"""The reward's named terms, in the order they are summed."""


class TrackMaintenanceLineEnv(gym.Env):
    """Maintenance planning of a line: K problem sites, shared possessions, crews and budget.

    ## Description
    A high-speed line (CRTS I ballastless track under Zhai's passenger car at 350 km/h) with
    K monitored sites (``n_sites``, default 6), each a 50 m zone with its own coupled
    vehicle–track model and long-term settlement loop on the calibrated default law
    (``configs/longterm/default.yaml``: peak pressure, k = 1.412). One traffic runs over the
    whole line: its volume s and yearly growth g are drawn once per episode and hidden
    (passes per year n₀·s·(1 + g)^t at every site). Sites are coupled only through that
    traffic and the shared resources: one possession decision per step for the whole line,
    a capacity per possession and a yearly works budget. Each step runs every site's
    settlement iterations up to the next decision epoch. Displacements, settlement and gaps
    are downward positive.

    Site catalogue (drawn per site with ``self.np_random`` from ``site_mix``; every figure
    [A], ``configs/env/line_v2.yaml``):

    | type | initial condition | soil | events per year |
    |---|---|---|---|
    | embankment | v1's cosine trough 5–20 mm, λ 10–30 m | weak zone 0.5–0.85 under it | 0.15 |
    | soft_spot | cosine trough 1–5 mm | weak zone 0.5–0.85, scale 0.8–1.25 | 0.6 |
    | stable | cosine trough 0–3 mm | strong: scale 1.0–1.5, ratio 0.85–1 | 0.03 |
    | transition | step 3–10 mm, 2–6 m ramp; structure 2–5× stiffer | weak, settled side | 0.1 |

    The transition is the settlement step at a subgrade–structure junction (the structure side
    does not settle, the embankment side starts lower and, on weaker soil, keeps settling);
    its step fades back over the rest of the zone, because the model's settlement is relative
    to the undisturbed line (:func:`~track_env.env.site.step_profile`). Its structure side also
    stands on a support ``stiffness_ratio`` times as stiff as the embankment's, over the same
    ramp (:func:`~track_env.env.site.stiffness_step_profile`, the physics' support stiffness
    profile), so the vehicle meets the stiffness step as well as the settlement step.

    Decision epochs: ``decision_interval_years`` (0.5: 60 evenly spaced decisions in 30
    years), so a per-step discount is a fixed discount per year.

    ## Action Space
    ``MultiDiscrete([3] + [4] * K)``:

    | component | code | meaning |
    |---|---|---|
    | 0 | ``Campaign.NONE`` = 0 | nothing |
    | 0 | ``Campaign.INSPECT`` = 1 | a gap survey of the whole line (no possession) |
    | 0 | ``Campaign.POSSESSION`` = 2 | a possession: the recipes; crews inspect what they treat |
    | 1 … K | ``Recipe.NOTHING`` = 0 | no work at the site |
    | 1 … K | ``Recipe.RESHIM`` = 1 | re-shim segments measured beyond ``reshim_threshold_mm`` |
    | 1 … K | ``Recipe.GROUT`` = 2 | grout the gaps under every segment |
    | 1 … K | ``Recipe.LIFT_RESHIM`` = 3 | grout-lift every segment, then re-shim |

    Why this design: capacity and budget are joint limits over the sites, which
    per-component masks cannot express. The learner decides which sites enter a possession
    and when (its recipes); the env fills the possession the way practice does, **worst
    first** (the largest measured deviation from design, ties by site index) up to
    ``resources.capacity_sites``, and a site whose works (mobilisation + work) would exceed
    the budget left this year is deferred (no work, no cost) and the next one tried. The fill
    order is known and observed (the measurements), so the outcome of an action is
    predictable; sites deferred are reported in ``info["deferred_capacity"]`` and
    ``info["deferred_budget"]``. Site recipes without a possession are ignored and cost
    nothing. A possession is charged even if no site is treated.

    ``action_masks()`` (flat, 3 + 4 K booleans, for MaskablePPO) masks per component what is
    known to be impossible: the re-shim recipe at a site where no segment beyond the
    threshold has a fastener that would move (fitted shims are on record, the geometry is
    measured). It never masks on hidden gaps; every campaign is always allowed (sb3-contrib's
    masks are per component and independent, so site recipes are not masked when the
    campaign is not a possession: they are ignored then). A masked choice is skipped and
    counted in ``info["invalid_actions"]``. Values outside the space raise ``ValueError``.

    ## Observation Space
    ``Dict`` (``observation_mode="dict"``) or the same concatenated into a float32 ``Box``
    (``"flat"``, keys in the order below). Per-site keys are flat ``(F·K,)``, row-major by site
    (:func:`~track_env.env.line_observation.per_site` gives the ``(K, F)`` table). Values are
    clipped to the bounds.

    | key | per site | quantity [unit] | bounds |
    |---|---|---|---|
    | measured | 2 | max deviation from design over the site [mm], + noise | [0, 100] |
    | | | max 10 m mid-chord offset (the level the limits read) [mm], + noise | [0, 100] |
    | dynamics | 3 | last pass: peak wheel–rail force [kN] | [0, 1000] |
    | | | wheel-unloading rate [-] | [−1, 1] |
    | | | peak car-body acceleration [m/s²] | [0, 50] |
    | inspection | 3 | last inspection: max gap [mm] | [0, 100] |
    | | | unsupported fraction of the springs [-] | [0, 1] |
    | | | years since it (elapsed if never) [year] | [0, 100] |
    | maintenance | 2 | least upward fastener adjustment left [mm] | [0, 50] |
    | | | years since work (elapsed if never) [year] | [0, 100] |
    | status | 2 | under speed restriction (0/1) | [0, 1] |
    | | | limit class (0 below alert … 3 past immediate action) | [0, 3] |
    | site_type | 4 | one-hot: embankment, soft_spot, stable, transition | [0, 1] |
    | line | 6 (line) | elapsed, remaining fraction of the horizon [-] | [0, 1] |
    | | | works budget left / yearly budget [-] | [0, 1] |
    | | | years to the budget's renewal [year] | [0, 1] |
    | | | capacity: sites one possession can treat [-] | [0, 32] |
    | | | length of the step just taken [year] | [0, 10] |

    ## Graded consequences
    Management limits (``limits``: alert < intervention < immediate action, for the
    longitudinal level, read as the measured 10 m mid-chord offset [mm], and the car-body
    acceleration of the last pass [m/s²]) grade each site (observed). A site past an
    immediate-action limit at an epoch's end runs under a **temporary speed restriction**
    (``restriction.restricted_speed_kmh``) until a possession treats it: its passes run at
    the reduced speed (the physics sees it: the pass's speed, hence its forces and the
    settlement they drive), and the line pays a delay per train and restricted site. A pass at
    line speed whose wheel-unloading rate exceeds the limit restricts the site at once. The
    episode ends for safety only where the unloading rate exceeds the limit even at the
    restricted speed. The settlement law's undisturbed reference stays the line speed's, so
    a restricted site's slower trains drive its differential settlement less.

    ## Rewards
    reward = −(possession + mobilisation + work + inspection + ride quality + delay + safety)
    × ``reward_scale``: possession = its closure cost when chosen; mobilisation = per site
    treated; work = fasteners re-shimmed × 2 rails × cost + grout m³ × cost + lift m³ × cost
    + lifted metres × cost; inspection = the line survey's cost (campaign 1); ride quality =
    Σ over sites and iterations ΔN × cost per pass × (car-body acceleration / comfort limit)²;
    delay = Σ over restricted sites and iterations ΔN / vehicles per train × cost per train;
    safety = the penalty once. ``info`` holds each term as ``reward_<term>`` (summing exactly
    to the reward) and in currency as ``cost_<term>``.

    ## Starting State
    ``reset`` draws with ``self.np_random``, in this order: the line's traffic (s, g), then per
    site its type, its initial condition (:func:`~track_env.env.site.draw_site`) and its
    settlement events. No inspection has been done; the works budget of year 0 is full.
    ``options``: ``site_types`` (a list of K names of the catalogue), ``traffic_volume_scale``
    [0.1, 10], ``traffic_growth_per_year`` [0, 0.2] 1/year; every value is drawn anyway, so
    a pin shifts no other draw. A bad key or value raises ``ConfigError``.

    ## Episode End
    *Terminated* at the horizon (the remaining time is observed and the service life is part
    of the problem) and at the safety end; *truncated* only when a site's loop reaches its
    ``max_iterations`` cap (numerical, outside the problem).

    ## Arguments
    ``gym.make("TrackMaintenanceLineFast-v2", config={"n_sites": 4})``:

    | argument | default | meaning |
    |---|---|---|
    | config | None | the version's frozen config; overrides, a file or a ``LineConfig`` |
    | numerics | "fast" | physics: ``full``, ``fast`` or a ``NumericsParams`` |
    | observation_mode | "dict" | ``"dict"`` or ``"flat"`` |
    | render_mode | None | no rendering (None only) |
    | version | "line_v2" | the env config name whose config ``config`` overrides |
    | pass_cache | None | a shared memo of passes (same results, for many plans per seed) |

    ``config`` is ``None`` (the version's frozen config), a mapping of overrides deep-merged
    into it and validated like a YAML file (a ``ConfigError`` names the key path, the value
    and the allowed range), a ``configs/env`` name or path of a complete file, or a
    :class:`~track_env.env.line_config.LineConfig`.

    Each id names its numerics (:data:`track_env.registration.LINE_ENV_VERSIONS`):
    ``TrackMaintenanceLine-v2`` is ``full``, ``TrackMaintenanceLineFast-v2`` is ``fast``, as
    for the zone ids. The class default stays ``fast``, the preset the line's tuning and
    studies build the class on: a line step runs K sites' passes, so full numerics cost about
    K zone steps, and an id never reads the class default (the registration passes
    ``numerics``), so the default can favour direct use without changing any id.
    ``TrackMaintenanceLineEnv()`` therefore builds ``TrackMaintenanceLineFast-v2``.

    ## Version History
    * v2: the first line version (``configs/env/line_v2.yaml``, law ``default``); ids
      ``TrackMaintenanceLine-v2`` (``full``) and ``TrackMaintenanceLineFast-v2`` (``fast``).
      No surrogate id (``TrackMaintenanceLineSurrogate-v2``) yet: no pass surrogate is gated
      on the line's passes.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        config: Mapping[str, Any] | str | Path | LineConfig | None = None,
        numerics: str | NumericsParams = "fast",
        observation_mode: str = "dict",
        render_mode: str | None = None,
        version: str = "line_v2",
        pass_cache: PassCache | None = None,
    ) -> None:
        """Build the spaces and the base physics model (no episode yet: call ``reset``).

        ``pass_cache``: a memo of vehicle passes shared by the sites (and by any env given
        the same one), for studies that run many plans on one seed; results are bit for bit
        those without it (:mod:`track_env.physics.pass_cache`).

        Raises:
            ConfigError: a bad config, override, numerics preset or version.
            ValueError: a bad ``observation_mode`` or ``render_mode``.
        """
        cfg = resolve_line_config(config, version)
        check_env_arguments(numerics, observation_mode, render_mode)
        self.line_config, self.numerics = cfg, numerics
        self.observation_mode, self.render_mode = observation_mode, render_mode
        # one site's zone model: zone_model reads the fields a single-zone env config has
        self.base_config, self._window, self._beam_length = zone_model(cfg, numerics)
        self.n_sites, self.n_segments = cfg.n_sites, cfg.n_segments
        self.line_speed_kmh = float(self.base_config.speed_kmh)
        if cfg.restriction.restricted_speed_kmh >= self.line_speed_kmh:
            raise ConfigError(
                "restriction.restricted_speed_kmh",
                cfg.restriction.restricted_speed_kmh,
                f"(0, {self.line_speed_kmh:g}) km/h: below the line speed",
            )
        self.action_space = gym.spaces.MultiDiscrete(line_action_nvec(cfg.n_sites))
        self.observation_space = line_observation_space(cfg.n_sites, observation_mode)
        self._reference_stress: float | None = None
        self.pass_cache = pass_cache
        self.sites: list[Site] | None = None

    # ------------------------------------------------------------------------------------
    def _check_options(self, options: Any) -> dict[str, Any]:
        if options is None:
            return {}
        if not isinstance(options, Mapping):
            raise ConfigError("options", options, "a mapping of " + ", ".join(LINE_OPTION_KEYS))
        unknown = sorted(set(options) - set(LINE_OPTION_KEYS))
        if unknown:
            raise ConfigError("options", unknown, "keys among " + ", ".join(LINE_OPTION_KEYS))
        out: dict[str, Any] = dict(check_traffic_options(options))
        if "site_types" in options:
            types = options["site_types"]
            ok = (
                isinstance(types, list | tuple)
                and len(types) == self.n_sites
                and all(t in SITE_TYPES for t in types)
            )
            if not ok:
                raise ConfigError(
                    "options.site_types",
                    types,
                    f"a list of {self.n_sites} names among " + ", ".join(SITE_TYPES),
                )
            out["site_types"] = list(types)
        return out

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray] | np.ndarray, dict[str, Any]]:
        """Start an episode: draw traffic, sites and events; run every site's first pass.

        Raises:
            ConfigError: a bad option key or value (:data:`LINE_OPTION_KEYS`); the env then
                holds no episode.
        """
        super().reset(seed=seed)
        self.sites = None  # no half-built episode survives a failed reset
        pins = self._check_options(options)
        cfg, rng = self.line_config, self.np_random
        scale, growth = draw_traffic(cfg, rng)
        traffic = {
            "traffic_volume_scale": pins.get("traffic_volume_scale", scale),
            "traffic_growth_per_year": pins.get("traffic_growth_per_year", growth),
        }
        probabilities = cfg.site_mix.probabilities()
        centre = 0.5 * sum(self._window)
        sites: list[Site] = []
        for k in range(cfg.n_sites):
            kind = SITE_TYPES[int(rng.choice(len(SITE_TYPES), p=probabilities))]
            if "site_types" in pins:
                kind = pins["site_types"][k]
            draws = {**draw_site(cfg, kind, rng, centre), **traffic}
            events = site_events(cfg, kind, rng, self._window)
            site = Site(
                k,
                site_config(self.base_config, draws),
                draws,
                events,
                cfg.n_segments,
                reference_stress=self._reference_stress,
                first_pass=self.pass_cache is None,
            )
            if self.pass_cache is not None:
                site.sim.pass_model = CachedPassModel(site.sim.pass_model, self.pass_cache)
                site.start()
            self._reference_stress = site.sim.reference_stress
            sites.append(site)
        self.sites = sites
        self.traffic = traffic
        self.budget = Budget(cfg.resources.budget_per_year)
        self.budget.renew(0.0)
        self.steps, self._step_years = 0, 0.0
        self._grade(treated=set())
        return self._observation(), self._info_base()

    # ------------------------------------------------------------------------------------
    def _check_ready(self, what: str) -> None:
        if self.sites is None:
            raise RuntimeError(
                f"call reset() before {what}: no episode is running "
                "(never reset, or the last reset failed)"
            )

    @property
    def years(self) -> float:
        """Service years reached (the same at every site: one traffic)."""
        return self.sites[0].years

    def _grade(self, treated: set[int]) -> None:
        """Measure every site, grade it, update its restriction (epoch end or reset)."""
        cfg = self.line_config
        noise = cfg.measurement.noise_mm if cfg.measurement.enabled else None
        r = cfg.restriction
        for site in self.sites:
            site.measure(self.np_random, noise)
            acc = site.last_pass.indices["carbody_acceleration_max_ms2"]
            site.limit_class = limit_class(site.level_mm, acc, cfg.limits)
            unsafe_here = self._unsafe(site.last_pass.indices)
            restrict = next_restriction(
                site.restricted, site.index in treated, site.limit_class, r.enabled
            ) or (r.enabled and unsafe_here)
            if restrict and not site.restricted:
                site.restrict(r.restricted_speed_kmh)

    def _unsafe(self, indices: Mapping[str, float]) -> bool:
        return bool(indices["wheel_unloading_rate"] > self.line_config.safety.unloading_rate_limit)

    def _observation(self) -> dict[str, np.ndarray] | np.ndarray:
        cfg = self.line_config
        years = self.years
        frac = min(years / cfg.horizon_years, 1.0)
        onehot = np.zeros((self.n_sites, len(SITE_TYPES)))
        dyn, insp, maint, status = [], [], [], []
        for s in self.sites:
            onehot[s.index, s.kind_index] = 1.0
            ind = s.last_pass.indices
            dyn.append(
                [
                    ind["wheel_rail_force_max_kN"],
                    ind["wheel_unloading_rate"],
                    ind["carbody_acceleration_max_ms2"],
                ]
            )
            insp.append(
                [
                    float(np.max(s.inspection[:, 0])),
                    float(np.max(s.inspection[:, 1])),
                    s.years_since_inspection(),
                ]
            )
            maint.append([s.adjustment_left_mm(), s.years_since_work()])
            status.append([float(s.restricted), float(s.limit_class)])
        parts = {
            OBS_SITE_MEASURED: np.stack([np.max(s.measured, axis=0) for s in self.sites]),
            OBS_SITE_DYNAMICS: dyn,
            OBS_SITE_INSPECTION: insp,
            OBS_SITE_MAINTENANCE: maint,
            OBS_SITE_STATUS: status,
            OBS_SITE_TYPE: onehot,
            OBS_LINE: [
                frac,
                1.0 - frac,
                self.budget.fraction_left(),
                self.budget.years_to_renewal(years),
                float(cfg.resources.capacity_sites),
                self._step_years,
            ],
        }
        return build_line_observation(parts, self.n_sites, self.observation_mode)

    def action_masks(self) -> np.ndarray:
        """Valid choices, flattened: 3 campaign flags, then 4 per site (for MaskablePPO)."""
        self._check_ready("action_masks()")
        thr = self.line_config.reshim_threshold_mm
        per = [s.recipe_mask(thr) for s in self.sites]
        return np.concatenate([np.ones(CAMPAIGNS, dtype=bool), *per])

    # ------------------------------------------------------------------------------------
    def _work_cost(self, done: WorkDone) -> float:
        fasteners, grout, lift_volume, lift_length = work_costs(done, self.line_config.costs)
        return fasteners + grout + lift_volume + lift_length  # summed in this order

    def _epoch_end_passes(self) -> float:
        cfg = self.line_config
        end = epoch_end_years(self.steps, cfg.decision_interval_years, cfg.horizon_years)
        return self.sites[0].sim.horizon_passes(end)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Campaign (survey or possession filled worst first), then every site's epoch."""
        self._check_ready("step()")
        act = parse_line_action(action, self.n_sites)
        campaign, recipes = int(act[0]), act[1:]
        cfg = self.line_config
        c = cfg.costs
        years0 = self.years
        self.budget.renew(years0)
        thr = cfg.reshim_threshold_mm
        invalid = 0
        treated: list[int] = []
        plan = None
        works: dict[int, WorkDone] = {}
        if campaign == Campaign.POSSESSION:
            requested = []
            for s in self.sites:
                r = int(recipes[s.index])
                if r == Recipe.NOTHING:
                    continue
                if not s.recipe_mask(thr)[r]:
                    invalid += 1
                    continue
                requested.append(s.index)

            def planned(k: int) -> tuple[Any, float]:
                state, done = self.sites[k].plan(int(recipes[k]), thr, cfg.grout_lift)
                return (state, done), c.mobilisation + self._work_cost(done)

            plan = fill_possession(
                requested,
                [s.severity for s in self.sites],
                cfg.resources.capacity_sites,
                self.budget,
                planned,
            )
            for k in plan.treated:
                state, done = plan.plans[k]
                self.sites[k].commit(state)
                works[k] = done
                treated.append(k)
        elif campaign == Campaign.INSPECT:
            for s in self.sites:
                s.inspect()
        end = self._epoch_end_passes()
        r = cfg.restriction
        speed = r.restricted_speed_kmh if r.enabled else None
        ride = delay = 0.0
        unsafe_sites, capped, iterations = [], False, []
        vehicles_per_train = self.base_config.longterm.traffic.vehicles_per_train
        for s in self.sites:
            epoch, speeds = s.advance(end, self._unsafe, speed)
            for rec, v in zip(epoch.records, speeds, strict=True):
                acc = rec["indices"]["carbody_acceleration_max_ms2"]
                ride_index = acc / cfg.safety.comfort_acceleration
                ride += rec["delta_passes"] * c.ride_quality_per_pass * ride_index**2
                if v < self.line_speed_kmh:
                    delay += rec["delta_passes"] / vehicles_per_train * c.delay_per_train
            iterations.append(len(epoch.records))
            if epoch.unsafe:
                unsafe_sites.append(s.index)
            capped = capped or s.capped
        self.steps += 1
        self._step_years = self.years - years0
        self.budget.renew(self.years)  # a new calendar year's budget is observed at once
        self._grade(treated=set(treated))
        costs = {
            "possession": c.possession if campaign == Campaign.POSSESSION else 0.0,
            "mobilisation": c.mobilisation * len(treated),
            "work": math.fsum(self._work_cost(d) for d in works.values()),
            "inspection": c.inspection if campaign == Campaign.INSPECT else 0.0,
            "ride_quality": ride,
            "delay": delay,
            "safety": c.safety_penalty if unsafe_sites else 0.0,
        }
        scale = cfg.reward_scale
        terms = {k: -v * scale for k, v in costs.items()}
        reward = 0.0
        for k in COST_TERMS:  # summed in this order, so the terms add up to the reward exactly
            reward += terms[k]
        horizon = horizon_reached(self.years, cfg.horizon_years)
        terminated = bool(unsafe_sites or horizon)
        truncated = bool(capped and not terminated)
        info = self._info_base()
        info.update({f"cost_{k}": v for k, v in costs.items()})
        info.update({f"reward_{k}": v for k, v in terms.items()})
        info.update(
            {
                "campaign": campaign,
                "treated": treated,
                "deferred_capacity": [] if plan is None else plan.deferred_capacity,
                "deferred_budget": [] if plan is None else plan.deferred_budget,
                "invalid_actions": invalid,
                "iterations": iterations,
                "fasteners_adjusted": sum(d.fasteners_adjusted for d in works.values()),
                "grout_volume_m3": sum(d.grout_volume_m3 for d in works.values()),
                "lift_volume_m3": sum(d.lift_volume_m3 for d in works.values()),
                "lifted_length_m": sum(d.lifted_length_m for d in works.values()),
                "unsafe": bool(unsafe_sites),
                "unsafe_sites": unsafe_sites,
            }
        )
        return self._observation(), float(reward), terminated, truncated, info

    def _info_base(self) -> dict[str, Any]:
        return {
            "years": self.years,
            "passes": self.sites[0].state.passes,
            "site_types": [s.kind for s in self.sites],
            "restricted": [bool(s.restricted) for s in self.sites],
            "limit_class": [int(s.limit_class) for s in self.sites],
            "severity_mm": [s.severity for s in self.sites],
            "budget_left": self.budget.left,
            "draws": {
                **self.traffic,
                "sites": [dict(s.draws) for s in self.sites],
            },
            "events": [s.events.summary() for s in self.sites],
        }


def resolve_line_config(
    config: Mapping[str, Any] | str | Path | LineConfig | None, version: str = "line_v2"
) -> LineConfig:
    """The line config an env is built with (``None``, overrides, a name/path or a LineConfig).

    Raises:
        ConfigError: a bad name, file, key or value, naming the key path and what is allowed.
    """
    return resolve_validated(LineConfig, config, version, load_line_config, "line config")
