"""Tuning the line's rules (agents.tuning.line): declared budget, resumable file, best plan."""

from __future__ import annotations

import json

import pytest

from agents.tuning.line import LineEnvSpec, budget_plans, summarise, tune_line_rules

TINY = LineEnvSpec(
    config={"n_sites": 1, "horizon_years": 1.0, "settlement_threshold_mm": 2.0},
    numerics="fast",
)


def test_budget_plans_sample_valid_sets_the_same_way_every_time():
    a = budget_plans("line_grouping", 7)
    assert [p.label for p in a] == [p.label for p in budget_plans("line_grouping", 7)]
    assert len(a) == 7 and all(p.params["group_mm"] <= p.params["trigger_mm"] for p in a)
    assert [p.label for p in budget_plans("line_grouping", 7, shuffle_seed=1)] != [
        p.label for p in a
    ]
    with pytest.raises(ValueError, match="n_plans"):
        budget_plans("line_schedule", 0)
    with pytest.raises(ValueError, match="no such parameter"):
        budget_plans("line_schedule", 1, grid={"colour": (1, 2)})


def test_the_summary_takes_the_lowest_mean_on_common_seeds():
    records = [
        {"kind": "k", "label": "a", "params": {"x": 1}, "seed": 0, "total_cost": 10.0},
        {"kind": "k", "label": "a", "params": {"x": 1}, "seed": 1, "total_cost": 30.0},
        {"kind": "k", "label": "b", "params": {"x": 2}, "seed": 0, "total_cost": 15.0},
        {"kind": "k", "label": "b", "params": {"x": 2}, "seed": 1, "total_cost": 16.0},
        {"kind": "k", "label": "b", "params": {"x": 2}, "seed": 2, "total_cost": 0.0},
    ]
    best = summarise(records)["k"]
    # seed 2 only b ran: not counted; a's mean 20 > b's 15.5
    assert best["label"] == "b" and best["mean_cost"] == pytest.approx(15.5)
    assert best["n_seeds"] == 2 and best["n_plans"] == 2


def test_tuning_runs_the_declared_budget_and_resumes(tmp_path):
    summary = tune_line_rules(["line_schedule"], [0], 2, TINY, tmp_path)
    lines = (tmp_path / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == 2 and summary["budget_per_rule"] == 2
    costs = {json.loads(x)["label"]: json.loads(x)["total_cost"] for x in lines}
    best = summary["rules"]["line_schedule"]
    assert best["mean_cost"] == pytest.approx(min(costs.values()))
    assert json.loads((tmp_path / "tuned.json").read_text())["rules"] == summary["rules"]
    again = tune_line_rules(["line_schedule"], [0], 2, TINY, tmp_path)  # nothing to run
    assert (tmp_path / "episodes.jsonl").read_text().splitlines() == lines
    assert again["rules"] == summary["rules"]


def test_tuning_refuses_evaluation_seeds_a_short_budget_and_unknown_rules(tmp_path):
    with pytest.raises(ValueError, match="training"):
        tune_line_rules(["line_schedule"], [100_000], 2, TINY, tmp_path)
    with pytest.raises(ValueError, match="budget = 1"):
        tune_line_rules(["line_schedule"], [0, 1], 1, TINY, tmp_path)
    with pytest.raises(ValueError, match="unknown line rule"):
        tune_line_rules(["line_magic"], [0], 2, TINY, tmp_path)


def test_a_given_grid_replaces_only_the_parameters_it_names(tmp_path):
    grid = {"line_schedule": {"period_years": [7.0, 9.0]}}
    summary = tune_line_rules(["line_schedule"], [0], 2, TINY, tmp_path, grids=grid)
    used = summary["grids"]["line_schedule"]
    assert used["period_years"] == [7.0, 9.0] and used["n_worst"] == [1, 2, 3, 4, 6]
    periods = {
        json.loads(x)["params"]["period_years"]
        for x in (tmp_path / "episodes.jsonl").read_text().splitlines()
    }
    assert periods <= {7.0, 9.0}
    with pytest.raises(ValueError, match="not tuned"):
        tune_line_rules(
            ["line_schedule"], [0], 2, TINY, tmp_path / "b", grids={"line_practice": {}}
        )
