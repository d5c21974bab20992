"""The committed model zoo: every entry loads from a fresh clone and plays the physics env."""

from __future__ import annotations

import pytest

pytest.importorskip("sb3_contrib")

from agents.evaluation.evaluate import ZOO_DIR, EnvFactory, policies_from_names, run_episode  # noqa: E402

ENTRIES = sorted(p.name for p in ZOO_DIR.iterdir() if (p / "model.zip").is_file())


def test_the_zoo_is_not_empty_and_small() -> None:
    assert ENTRIES
    for name in ENTRIES:
        folder = ZOO_DIR / name
        assert (folder / "vecnormalize.pkl").is_file() and (folder / "model_card.md").is_file()
        assert sum(f.stat().st_size for f in folder.iterdir()) < 2 * 2**20, name


@pytest.mark.parametrize("name", ENTRIES)
def test_zoo_policy_plays_a_physics_episode_with_valid_actions(name: str) -> None:
    policies = policies_from_names([f"zoo:{name}"])
    ((label, spec),) = policies.items()
    # a coarse settlement threshold: fewer iterations (passes) per decision; the observation
    # and action spaces, which the entry must fit, are those of the published env
    factory = EnvFactory(
        "TrackMaintenanceFast-v1", horizon_years=1.0, overrides=(("settlement_threshold_mm", 3.0),)
    )
    record = run_episode(label, spec, 100_000, factory)
    assert record["steps"] == 2 and record["invalid_actions"] == 0
    card = (ZOO_DIR / name / "model_card.md").read_text()
    assert "TrackMaintenanceSurrogate-v1" in card and "TrackMaintenanceFast-v1" in card


def test_committed_tuned_rules_are_the_warm_starts_teacher_and_the_search_constant() -> None:
    """agents/zoo/tuned_rules_v1.json (the published table's rules) loads as a v1 tuned-rules file,
    and its condition rule is the teacher every warm-started entry records and the constant
    the hindsight studies start from — so the three cannot drift apart."""
    import json

    from agents.rules.tuned import load_tuned_rules
    from agents.tuning.coordinate import TUNED_CONDITION_V1

    tuned, data = load_tuned_rules(ZOO_DIR / "tuned_rules_v1.json")
    assert set(tuned) == {"condition", "schedule", "condition_horizon"}
    assert data["best_rule"] == "condition_horizon"
    assert tuned["condition"] == TUNED_CONDITION_V1
    assert tuned["schedule"] == {"period_years": 7.5, "work_deviation_mm": 1.5}
    # the horizon-aware rule was searched from the tuned one: the same nine and two more
    horizon = {"end_cutoff_years", "min_ride_years"}
    assert set(tuned["condition_horizon"]) == set(TUNED_CONDITION_V1) | horizon
    teachers = [ZOO_DIR / n / "warm_start.json" for n in ENTRIES if n.startswith("bc_")]
    assert teachers
    for path in teachers:
        params = json.loads(path.read_text())["config"]["params"]
        assert params == TUNED_CONDITION_V1, path
