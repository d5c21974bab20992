"""The line's hindsight search and headroom study on a short, cheap line."""

from __future__ import annotations

import json

import pytest

from agents.rules.line import GroupingRule
from agents.tuning.line import LineEnvSpec, process_pass_cache
from track_env.studies.line_headroom.search import (
    line_hindsight_search,
    run_open_loop,
    run_policy,
)
from track_env.studies.line_headroom.study import run_line_headroom

SPEC = LineEnvSpec(
    config={
        "n_sites": 2,
        "horizon_years": 2.0,
        "settlement_threshold_mm": 3.0,
        "site_types": {"embankment": {"draws": {"amplitude_mm": {"low": 15.0, "high": 20.0}}}},
        "site_mix": {"embankment": 1.0, "soft_spot": 0.0, "stable": 0.0, "transition": 0.0},
    }
)
RULE = GroupingRule(trigger_mm=3.0, group_mm=2.0, end_cutoff_years=0.0, horizon_years=2.0)


def make():
    return SPEC.make(process_pass_cache())


def test_a_rules_treatments_replayed_cost_what_the_rule_cost_and_hindsight_improves_on_them():
    run = run_policy(make(), 2, RULE)
    assert run.treated, "the rule should treat on this line (a trough of 15–20 mm)"
    replay = run_open_loop(make(), 2, run.treated)
    assert replay.cost == run.cost and replay.treated == run.treated
    found = line_hindsight_search(make, 2, run.treated, budget=12)
    assert found["start_cost"] == run.cost
    assert found["cost"] <= run.cost
    assert found["cost"] == found["search_cost"]  # the plan re-run from a fresh env
    assert 1 <= found["episodes"] <= 12
    again = run_open_loop(make(), 2, [tuple(t) for t in found["plan"]])
    assert again.cost == found["cost"]


@pytest.mark.slow
def test_the_study_resumes_and_refuses_another_budget(tmp_path):
    tuned = {"line_grouping": {"trigger_mm": 3.0, "group_mm": 2.0, "end_cutoff_years": 0.0}}
    first = run_line_headroom([0, 1], SPEC, tuned, 4, tmp_path)
    lines = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == 2 and first["reference"] == "line_grouping"
    hs = first["policies"]["hindsight"]
    assert hs["vs_reference"]["mean_diff"] <= 0.0
    again = run_line_headroom([0, 1], SPEC, tuned, 4, tmp_path)
    assert (tmp_path / "episodes.jsonl").read_text().splitlines() == lines
    assert json.dumps(again, sort_keys=True) == json.dumps(first, sort_keys=True)
    with pytest.raises(ValueError, match="another env, budget"):
        run_line_headroom([0, 1], SPEC, tuned, 5, tmp_path)
    with pytest.raises(ValueError, match="budget = 0"):
        line_hindsight_search(make, 0, [], budget=0)
