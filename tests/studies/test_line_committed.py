"""The committed line study folders: their summaries follow from their episodes, and an
episode re-runs bit for bit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents.tuning.line import LineEnvSpec, LinePlan, run_line_episode, summarise
from track_env.studies.line_headroom.study import summarise as summarise_headroom

ROOT = Path(__file__).resolve().parents[2] / "agents" / "zoo" / "evaluations"
ROUNDS = [ROOT / "line_tuning_v2" / "round1", ROOT / "line_tuning_v2" / "round2"]
HEADROOM = ROOT / "line_headroom_v2"


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


@pytest.mark.parametrize("folder", ROUNDS, ids=["round1", "round2"])
def test_each_tuning_round_summary_is_the_best_of_its_episodes(folder):
    summary = json.loads((folder / "tuned.json").read_text(encoding="utf-8"))
    records = _records(folder / "episodes.jsonl")
    assert len(records) == summary["budget_per_rule"] * len(summary["rules"])
    assert summarise(records) == summary["rules"]


def test_the_study_uses_the_better_round_and_its_summary_follows_from_its_episodes():
    study = json.loads((HEADROOM / "summary.json").read_text(encoding="utf-8"))
    rounds = [json.loads((f / "tuned.json").read_text(encoding="utf-8"))["rules"] for f in ROUNDS]
    for kind, params in study["tuned"].items():
        best = min(rounds, key=lambda r: r[kind]["mean_cost"])[kind]
        assert params == best["params"]
    fresh = summarise_headroom(_records(HEADROOM / "episodes.jsonl"))
    assert json.dumps(fresh, sort_keys=True) == json.dumps(
        {k: study[k] for k in fresh}, sort_keys=True
    )
    assert len(study["seeds"]) >= 20


@pytest.mark.slow
def test_a_committed_tuning_episode_re_runs_bit_for_bit():
    record = min(_records(ROUNDS[1] / "episodes.jsonl"), key=lambda r: r["wall_s"])
    spec = LineEnvSpec()
    assert record["env"] == spec.key()
    again = run_line_episode(LinePlan(record["kind"], record["params"]), record["seed"], spec)
    assert again["total_cost"] == record["total_cost"]
    assert again["costs"] == record["costs"]
