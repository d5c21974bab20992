"""The ``fast`` preset against ``full`` (issue 10 item 0): same wave placement, indices within 5 %.

``fast`` is a short, auto-sized model at twice the time step; ``full`` is the paper's 200 m
model. A short settlement wave's indices depend on where it starts within a bay of the discrete
supports (up to ±12 % on the unloading rate of λ 10 m / A 20 mm), so fast places its default
wave where full has it relative to the fastener grid (``layout.default_wave_centre``).
"""

from __future__ import annotations

import dataclasses

import pytest

from track_env.io.config_loader import load_config
from track_env.physics import TrackSystem
from track_env.physics.layout import (
    REFERENCE_RUN_IN,
    REFERENCE_TRACK_LENGTH,
    default_wave_centre,
    make_layout,
    reference_centre_offset,
    settlement_extent,
)

SCENARIOS = (
    "flat",
    "cosine_l10m_a10mm",
    "cosine_l10m_a20mm",
    "cosine_l20m_a10mm",
    "cosine_l20m_a20mm",
    "cosine_l40m_a10mm",
    "cosine_l40m_a20mm",
)
HEADLINE = (
    "wheel_rail_force_max_kN",
    "wheel_rail_force_min_kN",
    "wheel_unloading_rate",
    "carbody_acceleration_max_ms2",
    "fastener_force_max_kN",
    "subgrade_stress_max_kPa",
    "rail_deflection_max_mm",
)
TOLERANCE = 0.05
"""Issue 10 item 0: fast within 5 % of full on every headline index."""

ABSOLUTE_FLOOR = {
    "wheel_unloading_rate": 2e-3,
    "carbody_acceleration_max_ms2": 1e-3,
}
"""Absolute tolerance of indices whose full value can be ~0 (flat track: unloading rate 0.0008,
car-body acceleration 6e-5 m/s², both start-up residue of a smooth track, where 5 % of the value
is below the numerics' noise). 2e-3 is 0.11 kN of a 55.9 kN wheel load and 5 % of the smallest
non-zero scenario's rate (0.043, λ 40 m / A 10 mm); 1e-3 m/s² is 0.3 % of the smallest
scenario's car-body acceleration (0.33 m/s²). Each floor only acts where 5 % of |full| is
below it, i.e. on the flat track."""


def _wave_phase(name: str, numerics: str) -> float:
    """Start of the scenario's wave within a bay of the spring grid, in [0, 1)."""
    cfg = load_config(name, numerics=numerics)
    lay = make_layout(cfg)
    start = settlement_extent(cfg, lay)[0]
    return ((start - lay.spring_x[0]) / lay.spring_spacing) % 1.0


def test_reference_is_the_full_preset() -> None:
    """The layout's reference model is the full preset, and full's wave is not moved."""
    num = load_config("flat", numerics="full").numerics
    assert num.track_length == REFERENCE_TRACK_LENGTH
    assert num.run_in == REFERENCE_RUN_IN
    cfg = load_config("cosine_l10m_a20mm", numerics="full")
    lay = make_layout(cfg)
    assert default_wave_centre(cfg, lay) == pytest.approx(0.5 * sum(lay.window), abs=1e-12)
    # 200.2 m model, window middle 110.1 m = 169 bays + 0.25 m
    assert reference_centre_offset(0.65) == pytest.approx(0.25, abs=1e-9)


@pytest.mark.parametrize("name", SCENARIOS[1:])
def test_fast_wave_sits_on_the_grid_like_full(name: str) -> None:
    """Fast's default wave starts at the same place within a support bay as full's."""
    p_full, p_fast = _wave_phase(name, "full"), _wave_phase(name, "fast")
    diff = (p_fast - p_full + 0.5) % 1.0 - 0.5
    assert abs(diff) < 1e-6, f"{name}: fast phase {p_fast:.4f}, full {p_full:.4f}"


@pytest.mark.parametrize("wavelength", [3.0, 7.3, 10.0, 16.9, 55.5])
def test_moved_wave_stays_in_window_without_padding(wavelength: float) -> None:
    """With no window padding the moved wave still fits (the extra bay) and keeps the phase."""
    base = load_config("cosine_l10m_a20mm", numerics="fast")
    cfg = base.replace(
        numerics=dataclasses.replace(base.numerics, window_padding=0.0),
        settlement=dataclasses.replace(base.settlement, wavelength=wavelength),
    )
    lay = make_layout(cfg)  # the replace above ran check_scenario (wave inside the window)
    w0, w1 = lay.window
    centre = default_wave_centre(cfg, lay)
    assert w0 <= centre - wavelength / 2 and centre + wavelength / 2 <= w1
    assert abs(centre - 0.5 * (w0 + w1)) <= 0.5 * lay.fastener_spacing + 1e-12
    offset = centre % lay.fastener_spacing
    ref = reference_centre_offset(lay.fastener_spacing)
    assert min(abs(offset - ref), lay.fastener_spacing - abs(offset - ref)) < 1e-9


@pytest.mark.slow
def test_fast_within_five_percent_of_full_on_paper_scenarios() -> None:
    """One pass at 350 km/h: every headline index of fast within 5 % of full (floors: above)."""
    failures = []
    for name in SCENARIOS:
        full = TrackSystem(load_config(name, numerics="full")).run_pass().indices
        fast = TrackSystem(load_config(name, numerics="fast")).run_pass().indices
        for key in HEADLINE:
            allowed = max(TOLERANCE * abs(full[key]), ABSOLUTE_FLOOR.get(key, 0.0))
            if not abs(fast[key] - full[key]) <= allowed:
                failures.append(f"{name} {key}: fast {fast[key]:.5g}, full {full[key]:.5g}")
    assert not failures, "; ".join(failures)
