"""Settlement events: local troughs that appear during operation (maintenance env v1).

Besides the traffic-driven settlement of the long-term law, real subgrades settle locally at
times nobody can schedule: a fill consolidating under a culvert transition, a groundwater
change, a leaking drain. Such an event is modelled as a cosine trough that grows toward its
final depth over months (all values assumptions [A], no public source found):

* arrivals: a Poisson process over the episode, ``rate_per_year`` for the whole monitored zone
  (default 0.15/yr: ≈ 4.5 events in 30 years);
* position: the trough centre uniform over the monitored zone;
* shape: s(x) = D(t)·½·(1 + cos(2π(x − x_c)/L)) for |x − x_c| ≤ L/2, zero outside, wavelength
  L uniform in [``wavelength_min_m``, ``wavelength_max_m``];
* growth: D(t) = D·(1 − exp(−(t − t₀)/τ)) for t ≥ t₀ (zero before), final depth D uniform in
  [``depth_min_mm``, ``depth_max_mm``], time constant τ uniform in
  [``tau_min_months``, ``tau_max_months``] (consolidation of a fill, a drawdown).

Settlement is downward positive, in metres. The environment adds
:meth:`SettlementEvents.settlement` into ``LongTermState.external_settlement`` before every
settlement iteration; the long-term model fades it out over the zone's ends. Every draw comes
from the generator passed in (the env's ``np_random``), never from the global RNG; with
``enabled: false`` nothing is drawn and no event happens.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from track_env.physics.validation import ConfigError, Validated, param

__all__ = ["MONTHS_PER_YEAR", "EventParams", "SettlementEvents", "draw_events"]

MONTHS_PER_YEAR = 12.0


@dataclass(frozen=True)
class EventParams(Validated):
    """How often settlement events happen and what they look like (all [A])."""

    enabled: bool = param("", "draw settlement events per episode", default=True)
    rate_per_year: float = param(
        "1/year",
        "[A] Poisson arrival rate for the whole monitored zone; 0–5",
        default=0.15,
        lo=0,
        hi=5,
        plausible=(0.0, 5.0),
    )
    wavelength_min_m: float = param(
        "m", "[A] trough wavelength, lower end; 1–100 m", default=4.0, lo=1, hi=100
    )
    wavelength_max_m: float = param(
        "m", "[A] trough wavelength, upper end; 1–100 m", default=20.0, lo=1, hi=100
    )
    depth_min_mm: float = param(
        "mm", "[A] final trough depth, lower end; 0–100 mm", default=2.0, lo=0, hi=100
    )
    depth_max_mm: float = param(
        "mm", "[A] final trough depth, upper end; 0–100 mm", default=15.0, lo=0, hi=100
    )
    tau_min_months: float = param(
        "month",
        "[A] growth time constant, lower end; (0, 120] months",
        default=1.0,
        lo=0,
        lo_open=True,
        hi=120,
    )
    tau_max_months: float = param(
        "month",
        "[A] growth time constant, upper end; (0, 120] months",
        default=12.0,
        lo=0,
        lo_open=True,
        hi=120,
    )

    def _check(self) -> None:
        for low, high, unit in (
            ("wavelength_min_m", "wavelength_max_m", "m"),
            ("depth_min_mm", "depth_max_mm", "mm"),
            ("tau_min_months", "tau_max_months", "months"),
        ):
            lo, hi = getattr(self, low), getattr(self, high)
            if hi < lo:
                raise ConfigError(high, hi, f"≥ {low} = {lo} {unit}")


@dataclass(frozen=True, eq=False)
class SettlementEvents:
    """The settlement events of one episode (arrays of equal length, one entry per event).

    Attributes:
        start_years: arrival time t₀ [year].
        centre_m: trough centre x_c along the model beam [m].
        wavelength_m: trough wavelength L [m].
        depth_m: final depth D [m], downward positive.
        tau_years: growth time constant τ [year].
    """

    start_years: np.ndarray
    centre_m: np.ndarray
    wavelength_m: np.ndarray
    depth_m: np.ndarray
    tau_years: np.ndarray

    @classmethod
    def none(cls) -> SettlementEvents:
        """No events (the feature switched off)."""
        empty = np.zeros(0)
        return cls(empty, empty, empty, empty, empty)

    def __len__(self) -> int:
        """Number of events."""
        return len(self.start_years)

    def depth(self, years: float) -> np.ndarray:
        """Depth of every event's trough at time ``years``, D·(1 − exp(−(t − t₀)/τ)) [m]."""
        age = np.maximum(years - self.start_years, 0.0)
        return self.depth_m * -np.expm1(-age / self.tau_years)

    def settlement(self, years: float, spring_x: np.ndarray) -> np.ndarray:
        """Settlement of all events at time ``years`` at the positions ``spring_x`` [m].

        Args:
            years: service time [year].
            spring_x: positions along the model beam [m] (the subgrade springs).

        Returns:
            Summed trough depth per position [m], downward positive (zeros without events).
        """
        x = np.asarray(spring_x, dtype=float)
        out = np.zeros_like(x)
        for d, xc, lam in zip(self.depth(years), self.centre_m, self.wavelength_m, strict=True):
            if d <= 0.0:
                continue
            u = (x - xc) / lam
            out += np.where(np.abs(u) <= 0.5, 0.5 * d * (1.0 + np.cos(2.0 * np.pi * u)), 0.0)
        return out

    def summary(self) -> list[dict[str, float]]:
        """The events as plain rows (units in the keys), e.g. for ``info``."""
        return [
            {
                "start_years": float(t0),
                "centre_m": float(xc),
                "wavelength_m": float(lam),
                "depth_mm": float(d) * 1e3,
                "tau_months": float(tau) * MONTHS_PER_YEAR,
            }
            for t0, xc, lam, d, tau in zip(
                self.start_years,
                self.centre_m,
                self.wavelength_m,
                self.depth_m,
                self.tau_years,
                strict=True,
            )
        ]


def draw_events(
    rng: np.random.Generator,
    params: EventParams,
    zone_start_m: float,
    zone_end_m: float,
    horizon_years: float,
) -> SettlementEvents:
    """Draw the settlement events of one episode.

    Poisson process: the number of events is Poisson(rate × horizon) and, given the number,
    the arrival times are independent and uniform over [0, horizon] (sorted). Centre, wavelength,
    final depth and τ are uniform in their ranges.

    Args:
        rng: the generator to draw from (the env's ``np_random``).
        params: rates and ranges.
        zone_start_m: start of the monitored zone along the model beam [m].
        zone_end_m: end of the monitored zone [m].
        horizon_years: episode length [year].

    Returns:
        The events (none, and nothing drawn, when ``params.enabled`` is false or the rate 0).

    Raises:
        ConfigError: an empty zone or a negative horizon.
    """
    if not zone_end_m > zone_start_m:
        raise ConfigError("zone_end_m", zone_end_m, f"> zone_start_m = {zone_start_m} m")
    if not horizon_years >= 0.0:
        raise ConfigError("horizon_years", horizon_years, "≥ 0 years")
    if not params.enabled or params.rate_per_year == 0.0:
        return SettlementEvents.none()
    n = int(rng.poisson(params.rate_per_year * horizon_years))
    start = np.sort(rng.uniform(0.0, horizon_years, n))
    centre = rng.uniform(zone_start_m, zone_end_m, n)
    wavelength = rng.uniform(params.wavelength_min_m, params.wavelength_max_m, n)
    depth = rng.uniform(params.depth_min_mm, params.depth_max_mm, n) * 1e-3
    tau = rng.uniform(params.tau_min_months, params.tau_max_months, n) / MONTHS_PER_YEAR
    return SettlementEvents(start, centre, wavelength, depth, tau)
