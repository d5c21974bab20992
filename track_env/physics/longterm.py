"""The paper's iterative long-term prediction (track_env/physics/README.md §1 and §4).

Each iteration: one vehicle pass over the current track → the dynamic subgrade stress at every
subgrade spring → the power-law settlement after ΔN more passes, ΔN self-adaptive so that the
largest settlement increment equals a threshold → the updated settlement profile → the static
state (gaps open and close) → again.

Frame of reference. The beams are pinned at their ends, so the model carries the subgrade
settlement *relative to the undisturbed line*: every column settles under its own stress, and
the model's profile is s(x) = s₀(x) + w(x)·(S(x) − S_ref + e(x)) − lift(x), where S_ref is the
settlement of a column under the stress of the same vehicle on a flat, smooth track (computed
once), w the zone weight (below), e the external settlement (settlement events, from outside the
traffic law; zero by default) and lift what interventions (grouting) have added back. Uniform
settlement changes no dynamics; it is reported as ``reference_settlement_m`` so the design
limit can be checked. Columns outside the evaluation window are not advanced (their stress
is affected by the beam ends), and the differential settlement fades out over the last
``ZONE_TAPER`` metres at each end of the window, so the zone edge does not become an
artificial step.

Traffic turns passes into years: n(t) = n₀·s·(1 + g)^t passes a year with the configured n₀,
a volume scale s and a yearly growth g (``TrafficParams``; s = 1, g = 0 by default, which gives
exactly the constant-traffic numbers), so P(t) = n₀·s·((1 + g)^t − 1)/ln(1 + g). The settlement
law itself counts passes; only the calendar changes.

The state is an explicit immutable object (:class:`LongTermState`), so interventions can
change it between iterations (fastener shims, grouting lift) and a run can be checkpointed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from track_env.physics.indices import unsupported_length
from track_env.physics.params import ScenarioConfig, SettlementSpec
from track_env.physics.passes import PassModel, make_pass_model
from track_env.physics.settlement import SubgradeColumns, cycles_for_increment
from track_env.physics.system import PassResult, TrackCondition, TrackSystem
from track_env.physics.validation import ConfigError

ZONE_TAPER = 3.0
"""Length [m] over which the differential settlement fades out at each end of the zone."""


@dataclass(frozen=True, eq=False)
class LongTermState:
    """Where the long-term simulation stands (SI; arrays are per subgrade spring unless said).

    Attributes:
        iteration: finished settlement updates.
        passes: cumulative vehicle passes.
        strain: plastic strain per spring and depth slice [%], shape (n_springs, n_slices).
        reference_strain: strain of the undisturbed column per slice [%].
        lift: subgrade surface raised by interventions (grout) [m].
        shims: fastener height adjustments [m], one per fastener.
        external_settlement: settlement from outside the traffic law (settlement events:
            fill consolidation, groundwater change) [m], downward positive; added to the
            settlement the track condition sees inside the monitored zone, faded out over the
            zone's ends like the traffic-law settlement. ``None`` (the default of states
            built by hand, e.g. from an old checkpoint) means zeros.
    """

    iteration: int
    passes: float
    strain: np.ndarray
    reference_strain: np.ndarray
    lift: np.ndarray
    shims: np.ndarray
    external_settlement: np.ndarray | None = None

    def replace(self, **changes) -> LongTermState:
        """A copy with fields changed (for interventions)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class IterationRecord:
    """One finished iteration: the pass on the state before it and the update it made."""

    iteration: int
    passes_before: float
    delta_passes: float
    passes: float
    years: float
    indices: dict[str, float]
    settlement_m: np.ndarray  # model profile after the update (per spring)
    reference_settlement_m: float  # uniform settlement of the undisturbed line after the update
    total_settlement_m: np.ndarray  # column settlement since the start (per spring)
    rail_profile_m: np.ndarray  # static rail after the update (per fastener)
    gap_m: np.ndarray  # static gap after the update (per spring)
    unsupported_length_m: float  # after the update
    driving_stress_Pa: np.ndarray  # stress that drove this update (per spring)
    pass_result: PassResult = field(repr=False)

    def row(self) -> dict[str, float]:
        """Flat table row (units in the keys)."""
        return {
            "iteration": self.iteration,
            "passes": self.passes,
            "delta_passes": self.delta_passes,
            "years": self.years,
            "max_settlement_mm": float(np.max(self.settlement_m)) * 1e3,
            "max_total_settlement_mm": float(np.max(self.total_settlement_m)) * 1e3,
            "reference_settlement_mm": self.reference_settlement_m * 1e3,
            "unsupported_length_after_m": self.unsupported_length_m,
            "gap_max_after_mm": float(np.max(self.gap_m)) * 1e3,
            **{f"pass_{k}": v for k, v in self.indices.items()},
        }


@dataclass(frozen=True, eq=False)
class LongTermUpdate:
    """The settlement update of one iteration (:meth:`LongTermSimulation.advance`).

    Attributes:
        state: the state after the update.
        delta_passes: vehicle passes the update covered (ΔN).
        driving_stress_Pa: surface pressure per spring that drove it [Pa].
    """

    state: LongTermState
    delta_passes: float
    driving_stress_Pa: np.ndarray


def driving_pressure(result: PassResult, measure: str, spring_area: float) -> np.ndarray:
    """Surface pressure per subgrade spring [Pa] (compression positive, ≥ 0) of one pass.

    Args:
        result: the pass.
        measure: ``SettlementModelParams.stress_measure``: ``amplitude`` and ``deviator``
            (spread below as a deviator) max − min of the pass; ``peak`` max;
            ``above_self_weight`` max − the static contact pressure before the pass (the
            self-weight of the track on the settled subgrade).
        spring_area: area one subgrade spring stands for [m²] (force → pressure).
    """
    env = result.envelopes
    return driving_pressure_of(
        env["subgrade_pressure_max_Pa"],
        env["subgrade_pressure_min_Pa"],
        result.static.subgrade_force / spring_area,
        measure,
    )


def driving_pressure_of(
    pressure_max: np.ndarray, pressure_min: np.ndarray, static_pressure: np.ndarray, measure: str
) -> np.ndarray:
    """:func:`driving_pressure` from the envelopes themselves [Pa] (any leading batch shape).

    Args:
        pressure_max: largest contact pressure of the pass per spring [Pa].
        pressure_min: smallest contact pressure of the pass per spring [Pa].
        static_pressure: contact pressure of the track's self-weight before the pass [Pa].
        measure: ``SettlementModelParams.stress_measure``.
    """
    if measure == "peak":
        stress = pressure_max
    elif measure == "above_self_weight":
        stress = pressure_max - static_pressure
    else:
        stress = pressure_max - pressure_min
    return np.maximum(stress, 0.0)


def with_traffic(
    config: ScenarioConfig, volume_scale: float = 1.0, growth_per_year: float = 0.0
) -> ScenarioConfig:
    """``config`` with its long-term traffic scaled by s and growing by g a year.

    Passes per year n(t) = n₀·s·(1 + g)^t (``TrafficParams.volume_scale`` and
    ``growth_per_year``); s = 1, g = 0 is the configured traffic.

    Args:
        config: a scenario with a ``longterm`` section.
        volume_scale: factor s on the traffic volume.
        growth_per_year: yearly growth g (0.03 = 3 %/yr).

    Raises:
        ConfigError: no long-term section, or s or g outside ``TrafficParams``' range.
    """
    lt = config.longterm
    if lt is None:
        raise ConfigError("longterm", None, "a long-term section (name or mapping)")
    try:
        traffic = dataclasses.replace(
            lt.traffic, volume_scale=float(volume_scale), growth_per_year=float(growth_per_year)
        )
    except ConfigError as exc:
        raise exc.within("longterm.traffic") from None
    return config.replace(longterm=dataclasses.replace(lt, traffic=traffic))


class LongTermSimulation:
    """Long-term subgrade settlement and track degradation without (or between) maintenance.

    Args:
        config: a scenario with a ``longterm`` section (the loader adds the default one).
        reference_stress: driving pressure of the undisturbed track [Pa]; computed from a pass
            over a flat smooth track when not given (it depends only on vehicle, track,
            numerics and stress measure, so callers that vary the rest may cache it).
        irregularity: rail irregularity passed to :class:`TrackSystem` (default: config's).
    """

    def __init__(
        self,
        config: ScenarioConfig,
        *,
        reference_stress: float | None = None,
        irregularity: np.ndarray | None = None,
    ) -> None:
        if config.longterm is None:
            raise ConfigError("longterm", None, "a long-term section (name or mapping)")
        self.config = config
        self.params = config.longterm
        self.system = TrackSystem(config, irregularity=irregularity)
        # the kernel, or the plug-in ``numerics.pass_model`` names (the learned surrogate)
        self.pass_model: PassModel = make_pass_model(self.system)
        lay = self.system.layout
        width = self.params.settlement.load_width or config.track.concrete.support_width
        self.column = SubgradeColumns.from_params(
            self.params.settlement, lay.spring_x, lay.spring_spacing, width
        )
        w0, w1 = lay.window
        self.zone = (lay.spring_x >= w0) & (lay.spring_x <= w1)
        self.spring_area = self.system.model.spring_area
        # the differential settlement fades out over the zone's ends instead of stepping to
        # zero at its edges (a step would open artificial gaps there)
        taper = min(ZONE_TAPER, 0.25 * (w1 - w0))
        ramp = np.clip(np.minimum(lay.spring_x - w0, w1 - lay.spring_x) / taper, 0.0, 1.0)
        self.zone_weight = np.where(self.zone, 0.5 * (1.0 - np.cos(np.pi * ramp)), 0.0)
        self.initial_settlement = np.asarray(self.system.condition.settlement)
        # a weaker soil under the initial settlement wave (1 everywhere for uniform soil)
        ratio = self.params.settlement.weak_zone_strength_ratio
        peak = float(np.max(self.initial_settlement))
        shape = (
            self.initial_settlement / peak if peak > 0 else np.zeros_like(self.initial_settlement)
        )
        self.strength_factor = 1.0 - (1.0 - ratio) * np.clip(shape, 0.0, 1.0)
        self.reference_stress = (
            self._reference_stress() if reference_stress is None else float(reference_stress)
        )
        # the undisturbed column: the reference pressure everywhere, read at the beam centre
        uniform = self.column.stress(np.full(lay.n_springs, self.reference_stress))
        self.reference_rate = self.column.rate(uniform[lay.n_springs // 2][None, :])

    # ------------------------------------------------------------------------------------
    @property
    def cycles_per_pass(self) -> float:
        """Subgrade load cycles per vehicle pass."""
        return self.params.traffic.load_cycles_per_vehicle

    def years(self, passes: float) -> float:
        """Service years for a number of cumulative vehicle passes.

        With traffic growth g and volume scale s (``TrafficParams``) the inverse of
        P(t) = n₀·s·((1 + g)^t − 1)/ln(1 + g); with g = 0 simply P/(n₀·s).
        """
        return self.params.traffic.years(passes)

    def horizon_passes(self, years: float | None = None) -> float:
        """Cumulative vehicle passes after ``years`` (default: the configured horizon).

        P(t) = n₀·s·((1 + g)^t − 1)/ln(1 + g), the limit n₀·s·t for g = 0.
        """
        years = self.params.loop.horizon_years if years is None else years
        return self.params.traffic.passes(years)

    def driving_stress(self, result: PassResult) -> np.ndarray:
        """Surface pressure per spring that drives settlement, from a pass [Pa]."""
        return driving_pressure(result, self.params.settlement.stress_measure, self.spring_area)

    def _reference_stress(self) -> float:
        """Driving pressure of the same vehicle on a flat, smooth track (window median) [Pa]."""
        cfg = self.config
        flat = cfg.replace(
            settlement=SettlementSpec(),
            irregularity=dataclasses.replace(cfg.irregularity, enabled=False),
        )
        system = TrackSystem(flat)
        # the same pass model as the run's, so a flat track drives no differential settlement
        result = make_pass_model(system).run_pass(condition=system.condition)
        w0, w1 = system.layout.window
        inside = (system.layout.spring_x >= w0) & (system.layout.spring_x <= w1)
        stress = driving_pressure(result, self.params.settlement.stress_measure, self.spring_area)
        return float(np.median(stress[inside]))

    # ------------------------------------------------------------------------------------
    def initial_state(self) -> LongTermState:
        """The state at opening: the configured settlement, no shims, no lift.

        With ``loop.initial_cycles`` N₀ > 0 every column (and the reference column) starts
        with the strain of N₀ load cycles under the reference pressure: the soil has been
        worked before opening, the configured profile is the one at opening (the differential
        settlement starts at zero) and passes count from opening.
        """
        n_s, n_slices = self.system.layout.n_springs, len(self.column.thickness)
        reference_strain = np.zeros(n_slices)
        n0 = self.params.loop.initial_cycles
        if n0 > 0.0:
            reference_strain = self.column.strain_after(
                reference_strain[None, :], self.reference_rate, n0
            )[0]
        return LongTermState(
            iteration=0,
            passes=0.0,
            strain=np.tile(reference_strain, (n_s, 1)),
            reference_strain=reference_strain,
            lift=np.zeros(n_s),
            shims=np.zeros(self.system.layout.n_fasteners),
            external_settlement=np.zeros(n_s),
        )

    def reference_settlement(self, state: LongTermState) -> float:
        """Settlement of the undisturbed line [m]."""
        return float(self.column.settlement(state.reference_strain[None, :])[0])

    def settlement(self, state: LongTermState) -> np.ndarray:
        """Model settlement profile s(x) of a state (relative to the undisturbed line) [m]."""
        column = self.column.settlement(state.strain)
        differential = self.zone_weight * (column - self.reference_settlement(state))
        external = state.external_settlement
        if external is not None and np.any(external):
            # skipped when zero, so states without events give the same numbers bit for bit
            differential = differential + self.zone_weight * external
        return self.initial_settlement + differential - state.lift

    def condition(self, state: LongTermState) -> TrackCondition:
        """Track condition (settlement and shims) of a state."""
        return self.system.with_condition(settlement=self.settlement(state), shims=state.shims)

    def advance(
        self,
        state: LongTermState,
        pass_result: PassResult,
        max_passes: float | None = None,
    ) -> LongTermUpdate:
        """The settlement update of one iteration, without solving the new static state.

        Callers that need the static state of the new state anyway (the maintenance env runs
        the next pass on it, and a pass solves it) use this instead of :meth:`step`.

        Args:
            state: where to start.
            pass_result: the pass on exactly this state (its stress drives the update).
            max_passes: cap on ΔN (vehicle passes).

        Returns:
            The new state, ΔN and the driving stress.
        """
        loop = self.params.loop
        stress = self.driving_stress(pass_result)
        rate = self.column.rate(self.column.stress(stress) / self.strength_factor[:, None])
        rate_ref = self.reference_rate
        cap = loop.max_passes if max_passes is None else min(loop.max_passes, max_passes)
        lo = min(loop.min_passes, cap)
        cycles = cycles_for_increment(
            self.column,
            np.vstack([state.strain[self.zone], state.reference_strain[None, :]]),
            np.vstack([rate[self.zone], rate_ref]),
            loop.threshold_mm * 1e-3,
            lo * self.cycles_per_pass,
            cap * self.cycles_per_pass,
        )
        strain = state.strain.copy()
        strain[self.zone] = self.column.strain_after(
            state.strain[self.zone], rate[self.zone], cycles
        )
        ref_strain = self.column.strain_after(state.reference_strain[None, :], rate_ref, cycles)[0]
        delta = cycles / self.cycles_per_pass
        new = state.replace(
            iteration=state.iteration + 1,
            passes=state.passes + delta,
            strain=strain,
            reference_strain=ref_strain,
        )
        return LongTermUpdate(state=new, delta_passes=delta, driving_stress_Pa=stress)

    def step(
        self,
        state: LongTermState,
        max_passes: float | None = None,
        pass_result: PassResult | None = None,
    ) -> tuple[IterationRecord, LongTermState]:
        """One iteration from ``state``; ΔN is capped by ``max_passes`` (e.g. the horizon).

        Args:
            state: where to start.
            max_passes: cap on ΔN (vehicle passes).
            pass_result: a pass already run on exactly this state (saves running it again).

        Returns:
            The iteration's record and the new state.
        """
        result = pass_result
        if result is None:
            result = self.run_pass(state)
        update = self.advance(state, result, max_passes)
        new = update.state
        static = self.system.static_state(self.condition(new))
        lay = self.system.layout
        record = IterationRecord(
            iteration=new.iteration,
            passes_before=state.passes,
            delta_passes=update.delta_passes,
            passes=new.passes,
            years=self.years(new.passes),
            indices=result.indices,
            settlement_m=self.settlement(new),
            reference_settlement_m=self.reference_settlement(new),
            total_settlement_m=self.column.settlement(new.strain),
            rail_profile_m=static.rail_displacement,
            gap_m=static.gap,
            unsupported_length_m=unsupported_length(static.gap, lay.spring_spacing),
            driving_stress_Pa=update.driving_stress_Pa,
            pass_result=result,
        )
        return record, new

    def run(
        self, state: LongTermState | None = None, years: float | None = None
    ) -> Iterator[tuple[IterationRecord, LongTermState]]:
        """Iterate from ``state`` (default: initial) until ``years`` of traffic (default: horizon).

        Yields:
            (record, state after the iteration) for each iteration.
        """
        state = self.initial_state() if state is None else state
        end = self.horizon_passes(years)
        max_it = self.params.loop.max_iterations
        while state.passes < end * (1 - 1e-12) and state.iteration < max_it:
            record, state = self.step(state, max_passes=end - state.passes)
            yield record, state

    def run_pass(self, state: LongTermState) -> PassResult:
        """The vehicle pass on ``state`` from the run's pass model (``numerics.pass_model``)."""
        return self.pass_model.run_pass(condition=self.condition(state))

    def final_pass(self, state: LongTermState) -> PassResult:
        """A pass on the state reached (the indices at the end of the horizon)."""
        return self.run_pass(state)
