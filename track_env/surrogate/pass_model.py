"""The learned pass model: exact static state, network for the dynamics, physics as a fallback.

``numerics.pass_model: surrogate`` (``configs/numerics/surrogate.yaml``) makes
:class:`~track_env.physics.longterm.LongTermSimulation` build a :class:`SurrogatePassModel`
through the entry point ``track_env.pass_models: surrogate = build``. Each pass:

1. the static state of the condition is solved exactly (the physics' own solver);
2. a state outside the training ranges (gap depth, settlement deviation and curvature, shims,
   static pressure — the weights' ``input_ranges``) or at another speed runs the physics pass
   instead, counted as a ``fallback``;
3. otherwise the network predicts the dynamic envelopes and vehicle extremes, assembled into a
   :class:`~track_env.physics.system.PassResult` by the same code as the kernel's pass
   (:meth:`TrackSystem.assemble_result`), so indices and stress measures are defined once;
4. a pass whose predicted wheel-unloading rate is at least ``numerics.verify_unloading_above``
   runs the physics instead, counted as ``verified``: the env's safety criterion is a
   threshold on that rate, and the network's error grows with it (test splits of the committed
   weights: |error| median 0.005 below a rate of 0.2, 0.08 at 0.4–0.6, 0.18 above 0.8, where
   it under-predicts), so near the limit the physics decides, not the network;
5. with ``numerics.audit_every`` = k > 0 every k-th surrogate pass also runs the physics and
   records the errors (:attr:`SurrogatePassModel.audits`).

Many models (one per environment) share one loaded network (:class:`SurrogateBatch`), which
evaluates the passes of many environments in one call (:meth:`SurrogateBatch.run_batch`, the
``batch_group`` protocol of :mod:`track_env.env.batched`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from track_env.physics.longterm import driving_pressure
from track_env.physics.system import PassResult, TrackCondition, TrackSystem
from track_env.physics.validation import ConfigError
from track_env.surrogate.features import Grid, decode_batch, encode_inputs, envelopes_at
from track_env.surrogate.fidelity import index_errors, stress_errors, unloading_rate
from track_env.surrogate.model_card import exceeding, physics_mismatch, range_values

__all__ = ["DEFAULT_WEIGHTS", "SurrogateBatch", "SurrogatePassModel", "build", "shared_batch"]

DEFAULT_WEIGHTS = Path(__file__).parent / "weights" / "v1.pt"
"""The committed weights (model card beside them: ``v1.md``)."""

AUDITED_INDICES = (
    "wheel_rail_force_max_kN",
    "wheel_unloading_rate",
    "carbody_acceleration_max_ms2",
    "subgrade_stress_max_kPa",
)
SPEED_TOLERANCE_KMH = 0.5

_SHARED: dict[Path, SurrogateBatch] = {}


class SurrogateBatch:
    """One loaded network and the batched evaluation of passes on it.

    Args:
        weights: path of a weights file (:func:`~track_env.surrogate.network.save_weights`).
        threads: torch threads for inference (1: environments are parallel already).
    """

    def __init__(self, weights: str | Path, threads: int = 1) -> None:
        import torch  # noqa: PLC0415 (optional dependency: only the surrogate needs it)

        from track_env.surrogate.network import InferenceNet, load_weights  # noqa: PLC0415

        self._torch = torch
        if threads:
            torch.set_num_threads(threads)
        self.weights = Path(weights)
        self.net, self.meta = load_weights(self.weights)
        # the batch-invariant matrix-product path of the same weights, faster on the small
        # batches a round holds (network.py); training keeps PassNet's own layers
        self.inference = InferenceNet(self.net)
        self._masks: dict[tuple, Any] = {}

    def run_batch(
        self, models: list[SurrogatePassModel], conditions: list[TrackCondition]
    ) -> list[PassResult]:
        """The passes of ``models[i]`` on ``conditions[i]``, the network run once per grid.

        The static states are solved one by one (exactly); the range checks, the encoding
        and the network then run on the stacked states of each grid at once.
        """
        results: list[PassResult | None] = [None] * len(models)
        statics = [m.system.static_state(c) for m, c in zip(models, conditions, strict=True)]
        groups: dict[tuple, list[int]] = {}
        for i, model in enumerate(models):
            groups.setdefault(model.grid.key, []).append(i)
        for members in groups.values():
            grid = models[members[0]].grid
            states = _Stacked.of(
                grid, [conditions[i] for i in members], [statics[i] for i in members]
            )
            values = range_values(
                states.settlement, states.shims, states.gap, states.pressure, grid.in_window
            )
            keep = []
            for k, i in enumerate(members):
                if models[i].count_fallback(models[i].reasons_of(values, k)):
                    results[i] = models[i].physics_pass(conditions[i])
                else:
                    keep.append(k)
            if not keep:
                continue
            decoded = self._predict(grid, states.take(keep))
            unloading = unloading_rate(grid, decoded)
            for j, k in enumerate(keep):
                i = members[k]
                if models[i].needs_verification(float(unloading[j])):
                    results[i] = models[i].physics_pass(conditions[i], "verified")
                else:
                    results[i] = models[i].assemble(
                        conditions[i], statics[i], envelopes_at(grid, decoded, j)
                    )
        return results  # type: ignore[return-value]

    def _predict(self, grid: Grid, states: _Stacked) -> dict[str, np.ndarray]:
        """The network's decoded envelopes for stacked states of one grid."""
        x = encode_inputs(
            grid,
            states.settlement,
            states.shims,
            states.rail,
            states.slab,
            states.gap,
            states.force,
        )
        torch = self._torch
        mask = self._masks.get(grid.key)
        if mask is None:
            mask = self._masks[grid.key] = torch.from_numpy(np.array(grid.in_window))
        prof, scal = self.inference(torch.from_numpy(x), mask)
        return decode_batch(
            grid, prof.numpy(), scal.numpy(), states.rail, states.slab, states.force
        )


@dataclass(frozen=True)
class _Stacked:
    """The conditions and static states of B passes on one grid, as ``(B, n)`` arrays.

    Attributes:
        settlement: condition settlement [m]; shims [m]; rail, slab: static displacements
            [m]; gap [m]; force: static subgrade spring force [N]; pressure: force / spring
            area [Pa].
    """

    settlement: np.ndarray
    shims: np.ndarray
    rail: np.ndarray
    slab: np.ndarray
    gap: np.ndarray
    force: np.ndarray
    pressure: np.ndarray

    @classmethod
    def of(cls, grid: Grid, conds: list[TrackCondition], statics: list) -> _Stacked:
        """Stack one grid's conditions and their static states."""
        force = np.stack([s.subgrade_force for s in statics])
        return cls(
            settlement=np.stack([c.settlement for c in conds]),
            shims=np.stack([c.shims for c in conds]),
            rail=np.stack([s.rail_displacement for s in statics]),
            slab=np.stack([s.slab_displacement for s in statics]),
            gap=np.stack([s.gap for s in statics]),
            force=force,
            pressure=force / grid.spring_area,
        )

    def take(self, rows: list[int]) -> _Stacked:
        """The states ``rows`` only (all of them: the arrays themselves, no copy)."""
        if len(rows) == self.rail.shape[0]:
            return self
        return _Stacked(**{f.name: getattr(self, f.name)[rows] for f in fields(self)})


def shared_batch(weights: str | Path | None = None) -> SurrogateBatch:
    """The process-wide :class:`SurrogateBatch` of ``weights`` (loaded once)."""
    path = Path(weights or DEFAULT_WEIGHTS).resolve()
    if path not in _SHARED:
        _SHARED[path] = SurrogateBatch(path)
    return _SHARED[path]


class SurrogatePassModel:
    """The surrogate pass on one system (grid, vehicle, track), with fallback and audit.

    Args:
        system: the physics model the passes are for.
        weights: weights file (default: :data:`DEFAULT_WEIGHTS`).

    Raises:
        ConfigError: the weights were made for another vehicle, track or dynamic numerics, or
            the system has more than one subgrade spring per fastener bay.
    """

    def __init__(self, system: TrackSystem, weights: str | Path | None = None) -> None:
        self.system = system
        self.batch_group = shared_batch(weights)
        meta = self.batch_group.meta
        wrong = physics_mismatch(system, meta)
        if wrong:
            raise ConfigError(
                "numerics.pass_model",
                "surrogate",
                f"a model of the physics its weights imitate ({self.batch_group.weights.name}: "
                f"{', '.join(wrong)} differ; vehicle {meta['vehicle']}, track {meta['track']}, "
                f"numerics {meta['numerics']}); use numerics 'fast' or retrain "
                "(scripts/train_surrogate.py)",
            )
        try:
            self.grid = Grid.of(system)
        except ValueError as exc:
            raise ConfigError(
                "numerics.subgrade_springs_per_bay",
                system.layout.subgrade_springs_per_bay,
                "1 for the surrogate",
            ) from exc
        self.ranges = dict(meta["input_ranges"])
        self.speed_range = tuple(meta["speed_kmh"])
        self.audit_every = int(system.config.numerics.audit_every)
        verify = system.config.numerics.verify_unloading_above
        self.verify_unloading_above = None if verify is None else float(verify)
        self.counts = {"surrogate": 0, "fallback": 0, "verified": 0, "audited": 0}
        self.fallback_reasons: dict[str, int] = {}
        self.audits: list[dict[str, Any]] = []

    # ------------------------------------------------------------------------------------
    def run_pass(
        self, speed_kmh: float | None = None, condition: TrackCondition | None = None
    ) -> PassResult:
        """One pass on ``condition`` (default: the system's) at the scenario's speed.

        Raises:
            ConfigError: a speed other than the scenario's (the surrogate has no speed input;
                the physics runs only for states, not for speeds, outside its range).
        """
        cfg_speed = self.system.config.speed_kmh
        if speed_kmh is not None and abs(float(speed_kmh) - cfg_speed) > 1e-9:
            raise ConfigError("speed_kmh", speed_kmh, f"the scenario's {cfg_speed:g} km/h")
        cond = self.system.condition if condition is None else condition
        return self.batch_group.run_batch([self], [cond])[0]

    def fallback_reason(self, condition: TrackCondition, static) -> list[str]:
        """Why this state goes to the physics (empty: the surrogate may run it); counted."""
        values = range_values(
            condition.settlement,
            condition.shims,
            static.gap,
            static.subgrade_force / self.grid.spring_area,
            self.grid.in_window,
        )
        return self.count_fallback(self.reasons_of(values, 0))

    def reasons_of(self, values: dict[str, np.ndarray], row: int) -> list[str]:
        """Why state ``row`` of range values (``model_card``'s, stacked) goes to the physics.

        The same checks, in the same order, as :func:`~.model_card.out_of_range` after the
        speed check; not counted.
        """
        lo, hi = self.speed_range
        speed = self.system.config.speed_kmh
        reasons = []
        if not lo - SPEED_TOLERANCE_KMH <= speed <= hi + SPEED_TOLERANCE_KMH:
            reasons.append("speed_kmh")
        return reasons + exceeding(self.ranges, values, row)

    def count_fallback(self, reasons: list[str]) -> list[str]:
        """Count ``reasons`` in :attr:`fallback_reasons`; returns them."""
        for r in reasons:
            self.fallback_reasons[r] = self.fallback_reasons.get(r, 0) + 1
        return reasons

    def physics_pass(self, condition: TrackCondition, why: str = "fallback") -> PassResult:
        """The kernel's pass, counted under ``why`` (``fallback`` or ``verified``)."""
        self.counts[why] += 1
        return self.system.run_pass(condition=condition)

    def needs_verification(self, predicted_unloading: float) -> bool:
        """Whether a predicted unloading rate is near the limit (``verify_unloading_above``)."""
        guard = self.verify_unloading_above
        return guard is not None and predicted_unloading >= guard

    def assemble(self, condition: TrackCondition, static, dynamic) -> PassResult:
        """The surrogate's pass result; every ``audit_every``-th one is checked by the physics."""
        cfg = self.system.config
        result = self.system.assemble_result(
            cfg.speed_kmh, cfg.numerics.time_step, 0, {}, dynamic, static, condition
        )
        self.counts["surrogate"] += 1
        if self.audit_every and self.counts["surrogate"] % self.audit_every == 0:
            self._audit(condition, result)
        return result

    def _audit(self, condition: TrackCondition, result: PassResult) -> None:
        physics = self.system.run_pass(condition=condition)
        self.counts["audited"] += 1
        area, mask = self.system.model.spring_area, self.grid.in_window
        measure = (
            self.system.config.longterm.settlement.stress_measure
            if self.system.config.longterm
            else "amplitude"
        )
        s_hat = driving_pressure(result, measure, area)[None, :]
        s = driving_pressure(physics, measure, area)[None, :]
        entry = {
            "pass": self.counts["surrogate"],
            "stress_rel_l2": float(stress_errors(s_hat, s, mask)[0]),
        }
        for key in AUDITED_INDICES:
            entry[key] = float(
                index_errors(np.array(result.indices[key]), np.array(physics.indices[key]), key)
            )
        self.audits.append(entry)

    def stats(self) -> dict[str, Any]:
        """Counts of surrogate, fallback, verified and audited passes; reasons; last audit."""
        return {
            **self.counts,
            "fallback_reasons": dict(self.fallback_reasons),
            "last_audit": self.audits[-1] if self.audits else None,
        }


def build(system: TrackSystem) -> SurrogatePassModel:
    """Entry point of ``track_env.pass_models``: the surrogate on ``system``.

    Its weights: ``numerics.pass_model_file`` (relative paths from the working directory),
    else :data:`DEFAULT_WEIGHTS`.
    """
    return SurrogatePassModel(system, weights=system.config.numerics.pass_model_file)
