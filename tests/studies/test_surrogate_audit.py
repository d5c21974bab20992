"""The surrogate's on-trajectory audit: every pass of an episode re-run by the physics."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from agents.tuning.plans import EnvSpec  # noqa: E402
from track_env.studies.surrogate_audit.audit import AUDIT_KEYS, audit_episode, summarise_audits  # noqa: E402
from track_env.studies.surrogate_gate.gate import DO_NOTHING  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SHORT = EnvSpec(env_id="TrackMaintenanceSurrogate-v1", horizon_years=0.5)


def test_every_surrogate_pass_of_an_episode_is_audited() -> None:
    rec = audit_episode(DO_NOTHING, 0, SHORT)
    counts = rec["pass_model"]
    # all but the reset's own pass, which runs before the pass model exists to be switched
    assert counts["audited"] == counts["surrogate"] - 1 == len(rec["audits"]) > 0
    for a in rec["audits"]:
        assert 0.0 <= a["year"] <= 0.5 + 1e-9
        assert all(np.isfinite(a[k]) and a[k] >= 0 for k in AUDIT_KEYS)
    summary = summarise_audits([rec])[DO_NOTHING.label]
    assert summary["stress_rel_l2"]["n"] == len(rec["audits"])
    assert summary["stress_rel_l2_by_year"]["0-5 y"]["n"] == len(rec["audits"])
    with pytest.raises(ValueError, match="TrackMaintenanceSurrogate-v1"):
        audit_episode(DO_NOTHING, 0, EnvSpec(env_id="TrackMaintenanceFast-v1"))


@pytest.mark.slow  # a validation: three physics-and-surrogate episodes, run twice
def test_the_audit_script_resumes(tmp_path) -> None:
    spec = importlib.util.spec_from_file_location("sa", ROOT / "scripts" / "surrogate_audit.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    args = ["--seeds", "1", "--horizon-years", "0.5", "--out", str(tmp_path / "a")]
    assert module.main(args) == 0
    lines = (tmp_path / "a" / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == 3  # do-nothing, schedule, condition on seed 0
    assert module.main(args) == 0  # nothing left to run: the file is unchanged
    assert (tmp_path / "a" / "episodes.jsonl").read_text().splitlines() == lines
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert len(summary["plans"]) == 3
