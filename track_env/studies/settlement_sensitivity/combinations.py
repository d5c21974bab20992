"""The settlement-law choices the sensitivity study varies, and how one is applied to a config.

A :class:`Combination` names a stress measure, a soil (the configured layering or one Li &
Selig class for every layer), a static-strength model and a traffic volume. :func:`configure`
turns a scenario's config into that combination with a given ``strength_scale`` (the free
constant the calibration fixes). Everything else (layer thicknesses, attenuation, loop
control but the iteration stop, MAX_ITERATIONS) stays as configured.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from track_env.physics import ScenarioConfig
from track_env.physics.longterm import with_traffic
from track_env.physics.validation import ConfigError

__all__ = [
    "DEFAULT_GRID",
    "MAX_ITERATIONS",
    "MOHR_COULOMB_LAYERS",
    "SOIL_CLASSES",
    "Combination",
    "configure",
    "grid",
]

SOIL_CLASSES: dict[str, tuple[float, float, float]] = {
    "ML": (0.64, 0.10, 1.7),
    "MH": (0.84, 0.13, 2.0),
    "CL": (1.1, 0.16, 2.0),
    "CH": (1.2, 0.18, 2.4),
}
"""Li & Selig (1996) [S], Table 3 (fine-grained soils): class → (a [%], b, m).

Li, D. and Selig, E. T. (1996), "Cumulative plastic deformation for fine-grained subgrade
soils", J. Geotech. Eng. 122(12), 1006–1013; the same values as ``track_env/physics/README.md``
§4 and ``configs/longterm/default.yaml``.
"""

MOHR_COULOMB_LAYERS: tuple[tuple[float, float, float], ...] = (
    (3.0e4, 40.0, 2.2e4),  # surface layer, graded crushed stone
    (2.0e4, 35.0, 2.1e4),  # bottom layer, A/B-group fill
    (2.5e4, 25.0, 1.95e4),  # embankment fill
)
"""(cohesion c [Pa], friction angle φ [deg], unit weight γ [N/m³]) per default layer, top down.

[A] typical of compacted subgrade fills; the calibration's strength scale absorbs their
overall level, so what matters is the growth of σ_s with depth.
"""


MAX_ITERATIONS = 1500
"""Iteration stop of the study's runs [A]: a non-runaway 30-year run needs ≤ ~350 iterations
of 0.1 mm; one that needs 1500 (≥ 150 mm of differential change) is reported as a runaway."""


@dataclass(frozen=True)
class Combination:
    """One choice of settlement law.

    Attributes:
        stress_measure: ``SettlementModelParams.stress_measure``.
        soil: ``default`` (the configured layers) or a key of :data:`SOIL_CLASSES` (that
            class's a, b, m in every layer).
        strength_model: ``constant`` or ``mohr_coulomb`` (``static_strength_model``).
        traffic_scale: factor on the configured traffic volume (``volume_scale``).
    """

    stress_measure: str = "amplitude"
    soil: str = "default"
    strength_model: str = "constant"
    traffic_scale: float = 1.0

    def __post_init__(self) -> None:
        """Reject an unknown soil early (the rest is checked by the config classes)."""
        if self.soil != "default" and self.soil not in SOIL_CLASSES:
            raise ConfigError("soil", self.soil, f"default or one of {sorted(SOIL_CLASSES)}")

    @property
    def name(self) -> str:
        """Folder-safe label, e.g. ``amplitude-default-constant-t1``."""
        return f"{self.stress_measure}-{self.soil}-{self.strength_model}-t{self.traffic_scale:g}"

    @classmethod
    def parse(cls, label: str) -> Combination:
        """The combination of a :attr:`name` label."""
        parts = label.split("-")
        if len(parts) != 4 or not parts[3].startswith("t"):
            raise ConfigError("combination", label, "MEASURE-SOIL-STRENGTH-tSCALE")
        return cls(parts[0], parts[1], parts[2], float(parts[3][1:]))


def grid() -> tuple[Combination, ...]:
    """The justified subset the study runs (the full grid, 4 × 5 × 2 × 2 = 80, does not fit).

    Every stress measure × the default soil × both strength models, every soil class with
    the default measure and strength, and the default with half the traffic.
    """
    out = [
        Combination(measure, "default", strength)
        for strength in ("constant", "mohr_coulomb")
        for measure in ("amplitude", "peak", "above_self_weight", "deviator")
    ]
    out += [Combination("amplitude", soil) for soil in SOIL_CLASSES]
    out.append(Combination(traffic_scale=0.5))
    return tuple(out)


DEFAULT_GRID = grid()
"""The combinations ``scripts/settlement_sensitivity.py`` runs by default, in table order."""


def configure(cfg: ScenarioConfig, combo: Combination, strength_scale: float) -> ScenarioConfig:
    """``cfg`` with its long-term settlement law set to ``combo`` and σ_s scaled.

    Args:
        cfg: a scenario with a ``longterm`` section.
        combo: the choices.
        strength_scale: factor on every static strength σ_s [–].

    Raises:
        ConfigError: no long-term section, a mohr_coulomb combination on a layering other than
            the default three layers, or a value outside its range.
    """
    lt = cfg.longterm
    if lt is None:
        raise ConfigError("longterm", None, "a long-term section (name or mapping)")
    layers = lt.settlement.layers
    if combo.soil != "default":
        a, b, m = SOIL_CLASSES[combo.soil]
        layers = tuple(dataclasses.replace(layer, a=a, b=b, m=m) for layer in layers)
    if combo.strength_model == "mohr_coulomb":
        if len(layers) != len(MOHR_COULOMB_LAYERS):
            raise ConfigError(
                "longterm.settlement.layers",
                len(layers),
                f"{len(MOHR_COULOMB_LAYERS)} layers (the default layering) for mohr_coulomb",
            )
        layers = tuple(
            dataclasses.replace(layer, cohesion=c, friction_angle=phi, unit_weight=gamma)
            for layer, (c, phi, gamma) in zip(layers, MOHR_COULOMB_LAYERS, strict=True)
        )
    try:
        settlement = dataclasses.replace(
            lt.settlement,
            layers=layers,
            stress_measure=combo.stress_measure,
            static_strength_model=combo.strength_model,
            strength_scale=float(strength_scale),
        )
    except ConfigError as exc:
        raise exc.within("longterm.settlement") from None
    loop = dataclasses.replace(lt.loop, max_iterations=min(lt.loop.max_iterations, MAX_ITERATIONS))
    out = cfg.replace(longterm=dataclasses.replace(lt, settlement=settlement, loop=loop))
    if combo.traffic_scale != 1.0:
        out = with_traffic(out, volume_scale=combo.traffic_scale)
    return out
