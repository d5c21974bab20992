"""Parameters of the vehicle: a four-axle car in Zhai's 10-DOF vertical model.

Every field is SI. Each records its unit, its hard range (what the equations accept, checked
on every construction) and its plausible range (real vehicles, checked when a config is read;
see :mod:`track_env.physics.validation`). Where a plausible bound comes from is in the field's
``source``: ``[S]`` a public source, ``[D]`` derived, ``[A]`` our assumption; the bounds are
chosen so that a value off by ×1000 (grams for kilograms, mm for m) falls outside.
The model and the parameter table: ``track_env/physics/README.md`` §2.
"""

from __future__ import annotations

from dataclasses import dataclass

from track_env.physics.validation import ConfigError, Validated, param

GRAVITY = 9.81
"""Gravitational acceleration [m/s²]."""

# --------------------------------------------------------------------------------------------
# Vehicle
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class VehicleParams(Validated):
    """Full-vehicle parameters of a four-axle car (Zhai's 10-DOF vertical model).

    The track model carries one rail, so the simulation uses the half-vehicle on that rail:
    half of each mass and inertia, and the suspension of one side.
    Plausible ranges cover high-speed EMU cars (CRH380A, Zhai's car: 34–41 t car bodies),
    locomotives and loaded heavy-haul wagons (car body up to ~100 t).
    """

    name: str = param("", "")
    source: str = param("", "")
    carbody_mass: float = param(
        "kg",
        "[A] EMU car body ≈ 30–45 t, loaded heavy-haul wagon ≤ 100 t",
        lo=0,
        lo_open=True,
        plausible=(1e4, 1e5),
    )
    carbody_pitch_inertia: float = param(
        "kg·m²",
        "[A] Zhai 2.28e6, CRH380A 1.67e6; ~M_c·(car length)²/12",
        lo=0,
        lo_open=True,
        plausible=(1e5, 1e7),
    )
    bogie_mass: float = param(
        "kg",
        "[A] trailer bogie 2–3 t, motor / locomotive bogie ≤ 25 t",
        lo=0,
        lo_open=True,
        plausible=(300.0, 3e4),
    )
    bogie_pitch_inertia: float = param(
        "kg·m²",
        "[A] Zhai 2710, CRH380A 1249; locomotive bogies ≤ ~3e4",
        lo=0,
        lo_open=True,
        plausible=(100.0, 5e4),
    )
    wheelset_mass: float = param(
        "kg",
        "[A] 1.2–2 t; driven heavy-haul wheelsets with gear ≤ ~4 t",
        lo=0,
        lo_open=True,
        plausible=(500.0, 5e3),
    )
    primary_stiffness: float = param(
        "N/m",
        "per axle box [A] EMU 0.5–1.2 MN/m; freight rubber pads ≤ 5e8",
        lo=0,
        lo_open=True,
        plausible=(1e5, 5e8),
    )
    primary_damping: float = param(
        "N·s/m",
        "per axle box [A] 0 = no damper (allowed); EMU 6–10 kN·s/m",
        lo=0,
        plausible=(0.0, 1e6),
    )
    secondary_stiffness: float = param(
        "N/m",
        "per bogie side [A] air spring 0.2–0.5 MN/m; freight coil nests ≤ ~2e7",
        lo=0,
        lo_open=True,
        plausible=(5e4, 5e7),
    )
    secondary_damping: float = param(
        "N·s/m",
        "per bogie side [A] 0 = no damper (allowed); EMU 40–80 kN·s/m",
        lo=0,
        plausible=(0.0, 1e6),
    )
    half_bogie_spacing: float = param(
        "m",
        "l_c [A] short wagons ≈ 3 m, 26 m cars ≈ 9.5 m",
        lo=0,
        lo_open=True,
        hi=30,
        plausible=(1.0, 15.0),
    )
    half_wheelbase: float = param(
        "m",
        "l_t [A] bogie wheelbase 1.8–3 m; 3-axle bogie spans ≤ 4.5 m",
        lo=0,
        lo_open=True,
        hi=5,
        plausible=(0.5, 3.0),
    )
    wheel_radius: float = param(
        "m",
        "[S] new wheels 840–1250 mm diameter, worn ≥ ~760 mm",
        lo=0.2,
        hi=0.7,
        plausible=(0.3, 0.65),
    )

    def _check(self) -> None:
        if self.half_wheelbase >= self.half_bogie_spacing:
            raise ConfigError(
                "half_wheelbase",
                self.half_wheelbase,
                f"< half_bogie_spacing = {self.half_bogie_spacing} m (bogies must not overlap)",
            )

    @property
    def wheelset_offsets(self) -> tuple[float, float, float, float]:
        """Longitudinal offsets of wheelsets 1–4 from the car-body centre [m], front first."""
        lc, lt = self.half_bogie_spacing, self.half_wheelbase
        return (lc + lt, lc - lt, -lc + lt, -lc - lt)

    @property
    def wheel_span(self) -> float:
        """Distance from the first to the last wheelset [m]."""
        return 2.0 * (self.half_bogie_spacing + self.half_wheelbase)

    @property
    def static_wheel_load(self) -> float:
        """Static load of one wheel on one rail [N] (the car is statically determinate)."""
        return GRAVITY * (self.carbody_mass / 8 + self.bogie_mass / 4 + self.wheelset_mass / 2)
