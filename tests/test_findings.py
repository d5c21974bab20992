"""The abstract's findings on the no-maintenance baseline, fast preset, 30 years.

The criteria are the study's (:mod:`track_env.studies.paper_baseline.findings`), the same
function the reproduction script prints; the test pins per scenario which way each falls.
What the model shows is pinned here, including where it departs from the abstract: with a
severe unsupported area the gap depth and the stress peaks fall, but the unsupported length
does not shrink and the rail profile (and car-body acceleration) worsen, because the contact
shoulders settle and the concrete layer sinks into a widening trough.
"""

from __future__ import annotations

import pytest

from track_env.studies.paper_baseline import SEVERE_GAP_MM, SMALL_RATIO, findings, run_scenario

SEVERE = ("cosine_l10m_a10mm", "cosine_l10m_a20mm")
MILD = ("cosine_l20m_a10mm", "cosine_l40m_a10mm", "cosine_l40m_a20mm")
SCENARIOS = SEVERE + MILD

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp("findings")
    return {n: run_scenario(n, "fast", 30.0, root / n) for n in SCENARIOS}


@pytest.fixture(scope="module")
def found(results):
    return findings(list(results.values()))


def test_increments_are_small_without_severe_unsupported_areas(results, found) -> None:
    for name in SCENARIOS:
        assert results[name].series.years_after[-1] == pytest.approx(30.0)
        inc, _ = found.scenario(name)
        assert inc is not None
        assert inc.severe_gap == (name in SEVERE), name
        # the one criterion: small ⇔ ratio ≤ SMALL_RATIO; it holds exactly where no severe gap
        assert inc.small == (inc.ratio <= SMALL_RATIO)
        assert inc.small == (name in MILD), (name, inc.ratio)
    assert found.small_increments.holds_without_severe_gaps
    assert not found.small_increments.holds


def test_severe_unsupported_areas_evolve_most(results, found) -> None:
    severe = {n for n, r in results.items() if r.initial["gap_max_mm"] >= SEVERE_GAP_MM}
    mild = {n for n, r in results.items() if r.initial["gap_max_mm"] < 0.1}
    assert severe == set(SEVERE) and mild == set(MILD)
    evo = found.evolution
    assert evo.every_severe_gap_above_every_other
    rel = {e.scenario: e.relative_profile_change for e in evo.ranking_by_change}
    assert min(rel[n] for n in severe) > 5 * max(rel[n] for n in mild)
    assert [e.scenario for e in evo.ranking_by_change][:2] == sorted(
        SEVERE, key=lambda n: -results[n].max_abs_profile_change_mm
    )


@pytest.mark.parametrize("name", SEVERE)
def test_abnormal_responses_of_a_gap_are_alleviated(results, found, name) -> None:
    ini, fin = results[name].initial, results[name].final
    assert fin["subgrade_stress_max_kPa"] < 0.8 * ini["subgrade_stress_max_kPa"]
    assert fin["gap_max_mm"] < 0.6 * ini["gap_max_mm"]
    _, res = found.scenario(name)
    assert res is not None
    for key in ("subgrade_stress_max_kPa", "gap_max_mm"):
        assert res.signs[key] == "down", key
    # the peak wheel–rail force of the shallower 10 m wave stays within 0.5 % (full preset,
    # 30 years: 60.04 → 59.91 kN, −0.23 %; fast −0.34 %), the deeper wave's falls
    peak_sign = "same" if name == "cosine_l10m_a10mm" else "down"
    assert res.signs["wheel_rail_force_max_kN"] == peak_sign
    assert res.signs["wheel_unloading_rate"] == "down"
    # departures from the abstract, pinned: the trough widens and the rail follows it
    assert res.signs["unsupported_length_m"] in ("same", "up")
    assert res.signs["carbody_acceleration_max_ms2"] == "up"
    assert (name, "carbody_acceleration_max_ms2") in found.responses.increased


def test_a_shallow_gap_closes(results, found) -> None:
    r = results["cosine_l20m_a10mm"]
    assert r.initial["unsupported_length_m"] > 5.0
    assert r.final["unsupported_length_m"] == 0.0
    _, res = found.scenario("cosine_l20m_a10mm")
    assert res is not None and res.signs["unsupported_length_m"] == "down"
