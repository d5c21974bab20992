"""Cost model of the maintenance environment: the reward of one step and its named terms.

reward = −(maintenance + ride quality + safety) × ``reward_scale``, with (currency [A] of
``configs/env``):

* maintenance = fasteners re-shimmed × 2 rails × cost per fastener + grout m³ × cost per m³
  + possession (once per step with any work);
* ride quality = ΔN × cost per pass × ride index², ride index = peak car-body acceleration
  of the pass on the maintained track / comfort limit;
* safety = the penalty once, when the wheel-unloading rate of that pass exceeds its limit
  (the episode then terminates).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from track_env.env.config import CostParams, SafetyParams
from track_env.env.interventions import WorkDone

__all__ = ["RAILS", "CostModel"]

RAILS = 2
"""Rails per track: the model carries one, the work is done on both."""


@dataclass(frozen=True)
class CostModel:
    """Costs and reward of a step from the work done and the pass on the maintained track.

    Attributes:
        costs: the cost figures.
        safety: the safety and comfort limits.
        reward_scale: reward per unit of cost (reward = −cost × scale).
    """

    costs: CostParams
    safety: SafetyParams
    reward_scale: float

    def ride_index(self, indices: Mapping[str, float]) -> float:
        """Peak car-body acceleration of a pass / the comfort limit (dimensionless)."""
        return indices["carbody_acceleration_max_ms2"] / self.safety.comfort_acceleration

    def unsafe(self, indices: Mapping[str, float]) -> bool:
        """Whether a pass's wheel-unloading rate exceeds the safety limit."""
        return bool(indices["wheel_unloading_rate"] > self.safety.unloading_rate_limit)

    def __call__(
        self, work: WorkDone, delta_passes: float, indices: Mapping[str, float]
    ) -> tuple[float, dict[str, float]]:
        """The reward of a step and its terms.

        Args:
            work: the maintenance done before the pass.
            delta_passes: vehicle passes the step covered (ΔN).
            indices: safety and comfort indices of the pass on the maintained track.

        Returns:
            ``(reward, reward_info)``: ``reward_info`` holds the costs in currency
            (``cost_maintenance``, ``cost_fasteners``, ``cost_grout``, ``cost_possession``,
            ``cost_ride_quality``, ``cost_safety``) and the reward terms
            (``reward_maintenance``, ``reward_ride_quality``, ``reward_safety``), which sum
            exactly to the reward.
        """
        c = self.costs
        fasteners = work.fasteners_adjusted * RAILS * c.fastener_adjustment
        grout = work.grout_volume_m3 * c.grout_per_m3
        possession = c.possession if work.any else 0.0
        maintenance = fasteners + grout + possession
        ride = delta_passes * c.ride_quality_per_pass * self.ride_index(indices) ** 2
        safety = c.safety_penalty if self.unsafe(indices) else 0.0
        scale = self.reward_scale
        terms = {
            "maintenance": -maintenance * scale,
            "ride_quality": -ride * scale,
            "safety": -safety * scale,
        }
        # summed in this order, so the terms add up to the reward bit for bit
        reward = float(terms["maintenance"] + terms["ride_quality"] + terms["safety"])
        info = {
            "cost_maintenance": maintenance,
            "cost_fasteners": fasteners,
            "cost_grout": grout,
            "cost_possession": possession,
            "cost_ride_quality": ride,
            "cost_safety": safety,
            **{f"reward_{k}": v for k, v in terms.items()},
        }
        return reward, info
