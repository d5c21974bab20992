"""The agents' commands (train, evaluate, tune-rules), their module layout and config checks."""

from __future__ import annotations

import argparse
import ast
import json
import math
import sys
from pathlib import Path

import pytest

from agents.cli import register
from agents.config import validate_agent_config
from agents.policy import Policy
from agents.rules import DoNothing, PeriodicRule, ThresholdRule
from track_env.cli import main
from track_env.cli.common import Parser, UsageError
from track_env.physics.validation import ConfigError

AGENTS = Path(__file__).resolve().parents[1] / "agents"
TINY = ["--years", "0.01", "--workers", "1"]
TUNE_PERIODIC = ["tune-rules", "--rules", "periodic", "--train-seeds"]


def _strict(text: str) -> object:
    def refuse(name: str) -> object:
        raise AssertionError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


# --------------------------------------------------------------------------------------------
# the parsers, built here (register) and through track-env's main (entry point)
# --------------------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    parser = Parser(prog="track-env")
    register(parser.add_subparsers(dest="command", required=True))
    return parser


def test_register_adds_the_three_commands_with_their_options():
    parser = _parser()
    args = parser.parse_args(["evaluate", "--policies", "threshold", "--seeds", "3", "--quiet"])
    assert args.func.__name__ == "_cmd_evaluate" and args.seeds == 3 and args.quiet
    args = parser.parse_args(["tune-rules", "--train-seeds", "2", "--years", "0.5"])
    assert args.func.__name__ == "_cmd_tune_rules" and args.years == 0.5 and not args.quiet
    args = parser.parse_args(["train", "--algo", "ppo", "--resume", "--out", "x"])
    assert args.func.__name__ == "_cmd_train" and args.resume and args.out == Path("x")
    with pytest.raises(UsageError, match="invalid choice"):
        parser.parse_args(["train", "--algo", "dqn"])


@pytest.mark.parametrize("command", ["evaluate", "tune-rules"])
def test_help_prints_a_single_percent_sign(command, capsys):
    assert main([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert "95 %" in " ".join(out.split())
    assert "%%" not in out
    assert "--quiet" in out


def test_argument_errors_are_one_line_with_exit_2(tmp_path, capsys):
    common = [*TINY, "--out", str(tmp_path)]
    assert main(["evaluate", "--policies", "threshold", "--seeds", "0", *common]) == 2
    assert "--seeds: must be ≥ 1, not 0" in capsys.readouterr().err
    assert main(["tune-rules", "--rules", "random", "--train-seeds", "1", *common]) == 2
    err = capsys.readouterr().err
    assert "no parameter grid for rule 'random'" in err and len(err.strip().splitlines()) == 1
    assert main(["evaluate", "--policies", "threshold", *common, "--years", "-1"]) == 2
    assert "--years" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# tune-rules with one seed; progress bars
# --------------------------------------------------------------------------------------------


def test_tune_rules_with_one_seed_says_no_ci_instead_of_nan(tmp_path, capsys):
    args = [
        "tune-rules",
        "--rules",
        "periodic",
        "--train-seeds",
        "1",
        *TINY,
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("  {")]
    assert len(rows) == 4  # the periodic grid
    assert all("(n=1, no CI)" in row for row in rows)
    assert "nan" not in out.lower() and "±" not in out
    data = _strict((tmp_path / "tuned_rules.json").read_text())
    assert all(row["ci95"] is None and row["n"] == 1 for row in data["rules"]["periodic"]["table"])


@pytest.mark.slow
def test_tune_rules_with_two_seeds_prints_the_interval(tmp_path, capsys):
    args = [
        "tune-rules",
        "--rules",
        "periodic",
        "--train-seeds",
        "2",
        *TINY,
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  {")]
    assert rows and all(" ± " in row and "no CI" not in row for row in rows)


def _pretend_terminal(monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)


@pytest.mark.slow
def test_evaluate_shows_a_progress_bar_on_a_terminal_only(tmp_path, capsys, monkeypatch):
    args = ["evaluate", "--policies", "do_nothing", "--seeds", "2", *TINY]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert "2/2" not in capsys.readouterr().err  # stderr is not a terminal: no bar
    _pretend_terminal(monkeypatch)
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "evaluate" in err and "2/2" in err and "100%" in err
    assert main([*args, "--out", str(tmp_path / "c"), "--quiet"]) == 0
    assert "2/2" not in capsys.readouterr().err
    meta = _strict((tmp_path / "b" / "evaluation.json").read_text())
    assert meta["seeds"] == [100_000, 100_001]


def test_tune_rules_progress_counts_every_grid_episode(tmp_path, capsys, monkeypatch):
    _pretend_terminal(monkeypatch)
    args = [
        "tune-rules",
        "--rules",
        "periodic",
        "--train-seeds",
        "1",
        *TINY,
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 0
    assert "4/4" in capsys.readouterr().err  # 4 grid points × 1 seed


# --------------------------------------------------------------------------------------------
# layout: one policy protocol, no import cycle, rules without the env class
# --------------------------------------------------------------------------------------------


def _imports(path: Path) -> set[str]:
    """Every module imported anywhere in a file (lazy imports included)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return out


def _module_name(path: Path) -> str:
    rel = path.relative_to(AGENTS.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def test_agents_import_graph_is_acyclic_and_rules_do_not_import_the_env_class():
    files = {_module_name(p): p for p in AGENTS.rglob("*.py")}
    graph = {m: {i for i in _imports(p) if i in files and i != m} for m, p in files.items()}
    assert "agents.evaluate" not in graph["agents.rules"]
    rule_imports = _imports(files["agents.rules"])
    assert not {"track_env.env", "track_env.env.environment"} & rule_imports
    assert "track_env.env.observation" in rule_imports
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in graph[m]:
            assert state.get(n) != 1, f"import cycle: {' → '.join([*path, m, n])}"
            if n not in state:
                visit(n, [*path, m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])
    big = {m: len(p.read_text().splitlines()) for m, p in files.items()}
    assert max(big.values()) <= 400, big


def test_rules_follow_the_policy_protocol():
    for rule in (DoNothing(), ThresholdRule(), PeriodicRule()):
        assert isinstance(rule, Policy)


# --------------------------------------------------------------------------------------------
# agent config
# --------------------------------------------------------------------------------------------


def test_agent_config_reads_rl_zoo_numbers_and_checks_ranges():
    cfg = validate_agent_config({"algo": "ppo", "n_timesteps": 2.0e5, "normalize": True})
    assert cfg.n_timesteps == 200_000 and isinstance(cfg.n_timesteps, int)
    assert cfg.normalize == {"norm_obs": True, "norm_reward": True}
    assert cfg.normalize_kwargs() == {"norm_obs": True, "norm_reward": True, "gamma": 0.99}
    assert cfg.algo_kwargs() == {} and "learning_rate" not in cfg.to_dict()
    with pytest.raises(ConfigError, match=r"x\.yaml: gamma = 1\.5 .*\[0, 1\]"):
        validate_agent_config({"algo": "ppo", "n_timesteps": 1, "gamma": 1.5}, file="x.yaml")
    with pytest.raises(ConfigError, match=r"n_envs = 500 .*\[1, 100\]"):
        validate_agent_config({"algo": "ppo", "n_timesteps": 1, "n_envs": 500})
    with pytest.raises(ConfigError, match="n_timesteps = 2.5"):
        validate_agent_config({"algo": "ppo", "n_timesteps": 2.5})
    with pytest.raises(ConfigError, match="normalize.norm_rewards"):
        validate_agent_config({"algo": "ppo", "n_timesteps": 1, "normalize": {"norm_rewards": 1}})
    with pytest.raises(ConfigError, match="env_kwargs.config"):
        validate_agent_config({"algo": "ppo", "n_timesteps": 1, "env_kwargs": {"config": "x"}})
    assert math.isclose(
        validate_agent_config({"algo": "ppo", "n_timesteps": 1, "gamma": 0.9}).normalize_kwargs()[
            "gamma"
        ],
        0.9,
    )
