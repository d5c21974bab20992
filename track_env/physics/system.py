"""Public entry point of the physics core: :class:`TrackSystem`, one pass, the static state.

>>> from track_env.io.config_loader import load_config
>>> from track_env.physics import TrackSystem
>>> system = TrackSystem(load_config("cosine_l20m_a10mm", numerics="fast"))
>>> result = system.run_pass(speed_kmh=350)          # doctest: +SKIP
>>> result.indices["wheel_rail_force_max_kN"]        # doctest: +SKIP

What a pass reports (:class:`PassResult`, :class:`DynamicEnvelopes`) and how its envelopes
and indices are built live in :mod:`track_env.physics.pass_result`; both classes are
re-exported here, so ``from track_env.physics.system import PassResult`` keeps working.
"""

from __future__ import annotations

import math

import numpy as np

from track_env.physics import kernel, soil_layer
from track_env.physics.condition import (
    SETTLEMENT_LIMIT,
    SETTLEMENT_MEANING,
    SHIM_MEANING,
    TrackCondition,
    check_profile,
)
from track_env.physics.layout import (
    STABILITY_LIMIT,
    Layout,
    max_angular_frequency,
    settlement_profile,
)
from track_env.physics.model import Model, build_model
from track_env.physics.params import ConfigError, ScenarioConfig
from track_env.physics.pass_result import (
    DynamicEnvelopes,
    PassResult,
    assemble_result,
    from_records,
)
from track_env.physics.static import StaticSolver, StaticState
from track_env.physics.stiffness import check_stiffness_factor

__all__ = [
    "IRREGULARITY_DX",
    "DynamicEnvelopes",
    "PassResult",
    "TrackCondition",
    "TrackSystem",
]

IRREGULARITY_DX = 0.05
"""Sampling step of the rail irregularity [m]."""


class TrackSystem:
    """One vehicle on one ballastless track over a (settled) non-tension subgrade.

    Args:
        config: a validated scenario (see :func:`track_env.io.config_loader.load_config`).
        irregularity: rail-top irregularity η sampled every ``IRREGULARITY_DX`` m from x = 0
            [m]; by default generated from ``config.irregularity`` with its seed (or zero).
        support_stiffness: support stiffness factor at each subgrade spring (dimensionless,
            spring j has factor[j] times the configured k_s; :mod:`track_env.physics.stiffness`,
            whose ``stiffness_profile`` builds one from positions), None: uniform.
    """

    def __init__(
        self,
        config: ScenarioConfig,
        irregularity: np.ndarray | None = None,
        *,
        support_stiffness: np.ndarray | None = None,
    ) -> None:
        self.config = config
        self.model: Model = build_model(config)
        self.layout: Layout = self.model.layout
        self._solver = StaticSolver(self.model)
        if support_stiffness is not None:
            self.set_support_stiffness(support_stiffness)
        if irregularity is None:
            irregularity = self._default_irregularity()
        self.irregularity = np.ascontiguousarray(irregularity, dtype=float)
        self.condition = TrackCondition(
            settlement=settlement_profile(config, self.layout),
            shims=np.zeros(self.layout.n_fasteners),
        )

    def _default_irregularity(self) -> np.ndarray:
        spec = self.config.irregularity
        n = math.ceil(self.layout.length / IRREGULARITY_DX) + 2
        if not spec.enabled:
            return np.zeros(n)
        from track_env.physics.irregularity import irregularity_profile  # noqa: PLC0415

        eta = irregularity_profile(spec, self.layout.length + IRREGULARITY_DX, IRREGULARITY_DX)
        return eta[:n] if len(eta) >= n else np.pad(eta, (0, n - len(eta)), mode="edge")

    @property
    def support_stiffness(self) -> np.ndarray | None:
        """Support stiffness factor at each subgrade spring (read-only), None: uniform."""
        return self.model.spring_factor

    def set_support_stiffness(self, factor: np.ndarray | None) -> None:
        """Give the subgrade a stiffness that varies along the track (None: uniform again).

        Args:
            factor: one dimensionless factor per subgrade spring (``layout.spring_x``) within
                ``stiffness.STIFFNESS_FACTOR_BOUNDS``; spring j gets factor[j]·k_s (damping
                unchanged, see :mod:`track_env.physics.stiffness`). All ones is stored as
                None (the uniform model, bit for bit).

        Raises:
            ValueError: wrong length, not finite or out of bounds.
            ConfigError: the stiffest spring makes the configured time step unstable.
        """
        if factor is not None:
            factor = check_stiffness_factor(factor, self.layout.n_springs)
        if factor is not None and np.all(factor == 1.0):
            factor = None  # all ones is the uniform model: keep its scalar path, bit for bit
        if factor is not None:
            peak = float(np.max(factor))
            if peak > 1.0:
                omega = max_angular_frequency(self.config, self.layout, stiffness_factor_max=peak)
                if self.config.numerics.time_step * omega > STABILITY_LIMIT:
                    raise ConfigError(
                        "support_stiffness",
                        f"max factor {peak:g}",
                        f"a factor with ω·Δt ≤ {STABILITY_LIMIT} (now ω ≈ {omega:.0f} rad/s at "
                        f"Δt = {self.config.numerics.time_step:g} s): lower it or the time step",
                    )
        self.model = build_model(self.config, spring_factor=factor)
        self._solver = StaticSolver(self.model)

    def irregularity_at(self, x: np.ndarray) -> np.ndarray:
        """Rail-top irregularity η at positions ``x`` [m] (linear interpolation)."""
        grid = IRREGULARITY_DX * np.arange(len(self.irregularity))
        return np.interp(x, grid, self.irregularity)

    def with_condition(
        self, settlement: np.ndarray | None = None, shims: np.ndarray | None = None
    ) -> TrackCondition:
        """A new condition from this system's, with settlement and/or shims replaced."""
        cond = TrackCondition(
            settlement=self.condition.settlement if settlement is None else settlement,
            shims=self.condition.shims if shims is None else shims,
        )
        self.check_condition(cond)
        return cond

    def check_condition(self, cond: TrackCondition) -> None:
        """Raise ``ValueError`` unless ``cond`` fits this system's grids and fastener range.

        Settlement: one value per subgrade spring, |s| ≤ ``SETTLEMENT_LIMIT``; shims: one
        value per fastener within the configured adjustment range (both in metres).
        """
        lay, fas = self.layout, self.config.track.fastener
        limit = (-SETTLEMENT_LIMIT, SETTLEMENT_LIMIT)
        check_profile(
            "settlement",
            cond.settlement,
            bounds=limit,
            meaning=SETTLEMENT_MEANING,
            size=lay.n_springs,
            per="subgrade spring",
        )
        check_profile(
            "shims",
            cond.shims,
            bounds=(fas.adjustment_min_mm * 1e-3, fas.adjustment_max_mm * 1e-3),
            meaning=SHIM_MEANING,
            size=lay.n_fasteners,
            per="fastener",
            source="the fastener adjustment range (track.fastener.adjustment_min_mm/max_mm)",
        )

    # ------------------------------------------------------------------------------------
    def static_state(
        self,
        condition: TrackCondition | None = None,
        *,
        vehicle_front_x: float | None = None,
        point_loads: tuple[tuple[float, float], ...] = (),
    ) -> StaticState:
        """Static equilibrium under self-weight with contact loss (gaps).

        Args:
            condition: settlement and shims (default: the configured initial condition).
            vehicle_front_x: if given, the vehicle stands with its front wheelset here [m].
            point_loads: extra vertical loads (x [m], P [N]) on the rail, downward positive.
        """
        cond = self.condition if condition is None else condition
        self.check_condition(cond)
        return self._solver.state(
            cond.settlement,
            cond.shims,
            vehicle_front_x=vehicle_front_x,
            irregularity_at=self.irregularity_at,
            point_loads=point_loads,
        )

    def run_pass(
        self,
        speed_kmh: float | None = None,
        condition: TrackCondition | None = None,
        *,
        moving_loads: tuple[float, float, float, float] | None = None,
        front_start: float | None = None,
        front_end: float | None = None,
        time_step: float | None = None,
        n_steps: int | None = None,
    ) -> PassResult:
        """One pass of the vehicle at constant speed, from static equilibrium.

        Args:
            speed_kmh: vehicle speed [km/h] (default: the scenario's).
            condition: settlement and shims (default: the configured initial condition).
            moving_loads: replace the vehicle by four constant forces [N] on the rail at the
                wheelset positions (validation against moving-load solutions).
            front_start: front wheelset position at t = 0 [m] (default: from the layout).
            front_end: front wheelset position at the end [m] (default: from the layout).
            time_step: override the configured time step [s] (no stability check).
            n_steps: run this many steps instead of stopping at ``front_end``.
        """
        speed_kmh = self.config.speed_kmh if speed_kmh is None else float(speed_kmh)
        if not 0.0 < speed_kmh <= 500.0:
            raise ConfigError("speed_kmh", speed_kmh, "(0, 500] km/h")
        cond = self.condition if condition is None else condition
        self.check_condition(cond)
        m, lay = self.model, self.layout
        dt = self.config.numerics.time_step if time_step is None else float(time_step)
        x0 = lay.front_wheel_start if front_start is None else float(front_start)
        x1 = lay.front_wheel_end if front_end is None else float(front_end)
        wheel_rel = m.wheel_offsets - m.wheel_offsets[0]
        if moving_loads is None and (x0 + wheel_rel[-1] <= 0.0 or x1 >= lay.length):
            raise ConfigError(
                "front_start/front_end",
                (x0, x1),
                f"all wheelsets on the {lay.length:.1f} m beam during the pass",
            )
        speed = speed_kmh / 3.6
        if n_steps is None:
            n_steps = max(1, math.ceil((x1 - x0) / (speed * dt)))
        if moving_loads is None:
            start = self.static_state(cond, vehicle_front_x=x0)
            loads = np.zeros(4)
        else:
            loads = np.asarray(moving_loads, dtype=float)
            xw = x0 + wheel_rel
            inside = (xw > 0) & (xw < lay.length)
            start = self.static_state(
                cond,
                point_loads=tuple(
                    (float(x), float(p)) for x, p in zip(xw[inside], loads[inside], strict=True)
                ),
            )
        track_only = self.static_state(cond) if (moving_loads is None or np.any(loads)) else start
        every = self.config.numerics.record_every
        inputs = self.kernel_inputs(
            cond,
            front_start=x0,
            speed=speed,
            moving_loads=None if moving_loads is None else loads,
            time_step=dt,
            n_steps=n_steps,
        )
        state = self.kernel_state(start)
        rec = kernel.new_records(n_steps // every + 1, lay.n_fasteners, lay.n_springs)
        n_rec = kernel.simulate(state, inputs, rec)
        result = self._result(speed_kmh, dt, n_steps, rec, n_rec, track_only, cond)
        object.__setattr__(result, "final_state", np.concatenate([state.xv, state.qr, state.qb]))
        return result

    def kernel_inputs(
        self,
        condition: TrackCondition,
        *,
        front_start: float,
        speed: float,
        moving_loads: np.ndarray | None = None,
        time_step: float | None = None,
        n_steps: int = 0,
    ) -> kernel.Inputs:
        """The constant inputs of the pass kernel, bundled by meaning (:class:`kernel.Inputs`).

        Args:
            condition: settlement and shims (checked against this system).
            front_start: front wheelset position at t = 0 [m].
            speed: vehicle speed [m/s].
            moving_loads: four wheel forces [N] replacing the vehicle, or None.
            time_step: time step [s] (default: the configured one).
            n_steps: number of steps :func:`kernel.simulate` runs.
        """
        self.check_condition(condition)
        m, lay = self.model, self.layout
        w0, w1 = lay.window
        dt = float(self.config.numerics.time_step if time_step is None else time_step)
        layer = self.layer_constants()
        factor = m.spring_factor
        if layer is not None:
            soil_layer.check_time_step(
                layer,
                self.config.track.concrete.mass_per_length / 2,
                lay.spring_spacing,
                dt,
                1.0 if factor is None else float(np.max(factor)),
            )
        return kernel.Inputs(
            vehicle=kernel.Vehicle(
                mass=m.vehicle_mass,
                primary_k=float(m.primary_k),
                primary_c=float(m.primary_c),
                secondary_k=float(m.secondary_k),
                secondary_c=float(m.secondary_c),
                half_bogie_spacing=float(m.half_bogie_spacing),
                half_wheelbase=float(m.half_wheelbase),
                offsets=m.wheel_offsets,
            ),
            rail=_beam(lay.length, m.rail_amp, m.rail_omega2, m.rail_weight, m.rail_fold),
            slab=_beam(lay.length, m.slab_amp, m.slab_omega2, m.slab_weight, m.slab_fold),
            supports=kernel.Supports(
                fastener_k=float(m.fastener_k),
                fastener_c=float(m.fastener_c),
                spring_k=float(m.spring_k),
                spring_c=float(m.spring_c),
                springs_per_bay=int(lay.subgrade_springs_per_bay),
                shims=np.ascontiguousarray(condition.shims),
                settlement=np.ascontiguousarray(condition.settlement),
                layer=layer is not None,
                layer_constants=kernel.NO_LAYER if layer is None else tuple(layer),
                linear_gap=self.config.numerics.subgrade_contact == "linear_gap",
                # a writable copy: numba types a read-only array apart, and a second
                # signature of the kernel would compile (seconds) for profiled systems
                spring_factor=np.zeros(0) if factor is None else np.array(factor, dtype=np.float64),
            ),
            contact=kernel.Contact(
                hertz_g15=float(m.hertz_g) ** 1.5,
                eta=self.irregularity,
                eta_dx=IRREGULARITY_DX,
                moving_loads=np.zeros(4) if moving_loads is None else moving_loads,
                use_moving_loads=moving_loads is not None,
            ),
            motion=kernel.Motion(
                x_front0=float(front_start),
                speed=float(speed),
                dt=dt,
                n_steps=int(n_steps),
                record_every=int(self.config.numerics.record_every),
                window_start=float(w0),
                window_end=float(w1),
            ),
        )

    def layer_constants(self) -> soil_layer.LayerConstants | None:
        """Per-spring soil-layer constants, or None for the bare Winkler subgrade."""
        sub = self.config.track.subgrade
        if sub.contact_model != "soil_layer":
            return None
        m = self.model
        return soil_layer.layer_constants(
            m.spring_k,
            m.spring_c,
            m.spring_area,
            sub.layer_mass_per_area,
            sub.layer_contact_stiffness_ratio,
        )

    def soil_state(self, start: StaticState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Soil-layer DOFs (u, u̇, ü per spring) in equilibrium with ``start``; empty without."""
        layer = self.layer_constants()
        if layer is None:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        return soil_layer.initial_soil_state(start.subgrade_force, layer, self.model.spring_factor)

    def kernel_state(self, start: StaticState) -> kernel.State:
        """The kernel's state at rest in ``start``: static displacements, zero velocities."""
        lay = self.layout
        return kernel.State(
            start.vehicle.copy(),
            np.zeros(10),
            start.rail_modal.copy(),
            np.zeros(lay.rail_modes),
            start.slab_modal.copy(),
            np.zeros(lay.slab_modes),
            *self.soil_state(start),
        )

    # ------------------------------------------------------------------------------------
    def _result(self, speed_kmh, dt, n_steps, rec, n_rec, static, cond) -> PassResult:
        history, dynamic = from_records(rec, n_rec)
        return self.assemble_result(speed_kmh, dt, n_steps, history, dynamic, static, cond)

    def assemble_result(
        self,
        speed_kmh: float,
        time_step: float,
        n_steps: int,
        history: dict[str, np.ndarray],
        dynamic: DynamicEnvelopes,
        static: StaticState,
        cond: TrackCondition,
    ) -> PassResult:
        """A :class:`PassResult` from a pass's dynamic envelopes and the track's static state.

        The kernel's pass and any other pass model (the learned surrogate) report the same
        quantities the same way: see :func:`track_env.physics.pass_result.assemble_result`.
        """
        return assemble_result(
            self.model, self.layout, speed_kmh, time_step, n_steps, history, dynamic, static, cond
        )


def _beam(length, amp, omega2, weight, fold) -> kernel.Beam:
    return kernel.Beam(
        length=float(length),
        amp=float(amp),
        omega2=omega2,
        weight=weight,
        fold_index=fold[0],
        fold_sign=fold[1],
    )
