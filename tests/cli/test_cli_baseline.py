"""Command line: ``track-env baseline`` / ``track-env plot-baseline`` run in-process."""

from __future__ import annotations

import contextlib
import io
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from track_env.baseline import RunExistsError, run_baseline
from track_env.cli import main
from track_env.cli.baseline import BASELINE_TABLE
from track_env.io.config_loader import load_config
from track_env.io.results import RunFolder

SCENARIO = "cosine_l10m_a20mm"
YEARS = "0.05"
PNGS = ("settlement_evolution.png", "gap_evolution.png", "indices_evolution.png")
JSON_KEYS = {
    "scenario",
    "numerics",
    "folder",
    "horizon_years",
    "years",
    "iterations",
    "resumed_from",
    "finished",
    "initial",
    "final",
    "final_indices",
    "wall_time_s",
    "plots",
}


def _argv(out: Path, *extra: str, years: str = YEARS) -> list[str]:
    return [
        "baseline",
        "--config",
        SCENARIO,
        "--numerics",
        "fast",
        "--years",
        years,
        "--out",
        str(out),
        *extra,
    ]


STALE = "profiles/iter_99999.npz"
"""A file of an older run in the folder that :func:`run` overwrites."""


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, str]:
    """One finished short baseline run with --json: (folder, printed JSON, stderr).

    It is written with --overwrite over the remains of another run (a stale fingerprint, a
    99-year row and a profile), so that one whole run serves the overwrite checks too.
    """
    out = tmp_path_factory.mktemp("baseline") / "run"
    (out / "profiles").mkdir(parents=True)
    (out / "run.json").write_text('{"fingerprint": "stale"}', encoding="utf-8")
    (out / "iterations.csv").write_text("iteration,years\n1,99.0\n", encoding="utf-8")
    (out / STALE).write_bytes(b"stale")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        assert main(_argv(out, "--overwrite", "--json")) == 0
    return out, json.loads(stdout.getvalue()), stderr.getvalue()


@pytest.fixture()
def run_dir(run: tuple[Path, dict, str]) -> Path:
    """The folder of :func:`run`."""
    return run[0]


def _assert_png(path: Path) -> None:
    assert path.is_file() and path.stat().st_size > 1000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _err_lines(capsys) -> list[str]:
    """stderr as lines, less the warning a plug-in command group that fails to load adds."""
    err = capsys.readouterr().err.strip().splitlines()
    return [line for line in err if not line.startswith("track-env: warning:")]


def test_baseline_folder(run_dir: Path) -> None:
    folder = RunFolder(run_dir)
    rows = folder.rows()
    assert len(rows) >= 2
    assert rows[-1]["years"] == pytest.approx(0.05)
    assert [int(r["iteration"]) for r in rows] == list(range(1, len(rows) + 1))
    profiles = sorted((run_dir / "profiles").glob("iter_*.npz"))
    assert len(profiles) == len(rows)
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    assert summary["finished"] is True
    assert summary["iterations"] == len(rows)
    assert (run_dir / "checkpoint.npz").is_file() and (run_dir / "run.json").is_file()
    for name in PNGS:
        _assert_png(run_dir / name)


def test_baseline_json(run: tuple[Path, dict, str]) -> None:
    out, data, err = run
    assert JSON_KEYS <= set(data)
    assert data["scenario"] == SCENARIO and data["numerics"] == "fast"
    assert data["folder"] == str(out)
    assert data["finished"] is True and data["resumed_from"] == 0
    assert data["years"] == pytest.approx(0.05) and data["horizon_years"] == pytest.approx(0.05)
    assert data["iterations"] == len(RunFolder(out).rows())
    keys = {k for k, _ in BASELINE_TABLE}
    assert set(data["initial"]) == keys and set(data["final"]) == keys
    assert all(isinstance(v, float) for v in data["final"].values())
    assert data["final"]["reference_settlement_mm"] > data["initial"]["reference_settlement_mm"]
    for when in ("initial", "final"):  # surveyed = relative + uniform, never negative
        v = data[when]
        assert v["max_surveyed_settlement_mm"] == pytest.approx(
            v["max_relative_settlement_mm"] + v["reference_settlement_mm"]
        )
        assert v["max_surveyed_settlement_mm"] >= 0.0
    # the trough's depth below the line falls, yet the surveyed maximum only grows
    ini, fin = data["initial"], data["final"]
    assert fin["max_relative_settlement_mm"] < ini["max_relative_settlement_mm"]
    assert fin["max_surveyed_settlement_mm"] > ini["max_surveyed_settlement_mm"]
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert data["final"]["max_surveyed_settlement_mm"] == summary["max_surveyed_settlement_mm"]
    final_force = data["final"]["wheel_rail_force_max_kN"]
    assert data["final_indices"]["wheel_rail_force_max_kN"] == final_force
    assert [Path(p).name for p in data["plots"]] == list(PNGS)
    assert "%" in err and "it=" in err  # the progress bar went to stderr


def test_overwrite_replaced_the_older_run(run_dir: Path) -> None:
    assert not (run_dir / STALE).exists()
    folder = RunFolder(run_dir)
    rows = folder.rows()
    assert rows[0]["iteration"] == 1 and rows[0]["years"] < 99.0
    assert rows[-1]["years"] == pytest.approx(0.05)
    assert folder.fingerprint() not in (None, "stale")


def test_resume_finished_run_adds_nothing_and_prints_the_table(
    run_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = (run_dir / "iterations.csv").read_text(encoding="utf-8")
    n = len(RunFolder(run_dir).rows())
    assert main(_argv(run_dir, "--resume")) == 0
    header, columns, *rest = capsys.readouterr().out.splitlines()
    assert SCENARIO in header and "finished" in header and "NOT finished" not in header
    assert f"{n} iterations (resumed at iteration {n})" in header  # resumed with none to add
    assert columns.split() == ["initial", "final", "change"]
    for _, label in BASELINE_TABLE:
        assert any(line.strip().startswith(label) for line in rest), label
    assert sum(line.startswith("wrote ") and line.endswith(".png") for line in rest) == 3
    assert (run_dir / "iterations.csv").read_text(encoding="utf-8") == before


def test_resume_with_other_years_fails(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = (run_dir / "iterations.csv").read_text(encoding="utf-8")
    assert main(_argv(run_dir, "--resume", years="0.1")) == 2
    err = _err_lines(capsys)
    assert len(err) == 1 and err[0].startswith("track-env: error:") and "resume" in err[0]
    assert (run_dir / "iterations.csv").read_text(encoding="utf-8") == before


@pytest.mark.slow  # a second whole run; the library's resume is checked in the fast lane
# (tests/physics/test_settlement.py::test_resume_gives_the_same_numbers_as_an_uninterrupted_run)
def test_resume_partial_run_matches_uninterrupted(
    run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = load_config(SCENARIO, numerics="fast")
    out = tmp_path / "partial"
    partial = run_baseline(config, out, years=float(YEARS), stop_after=3)
    assert partial.iterations == 3 and not partial.final_indices
    assert main(_argv(out, "--resume", "--json")) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["resumed_from"] == 3 and data["finished"] is True
    assert RunFolder(out).rows() == RunFolder(run_dir).rows()


def test_plot_baseline_redraws(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name in PNGS:
        (run_dir / name).unlink()
    assert main(["plot-baseline", str(run_dir)]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 3
    for name in PNGS:
        _assert_png(run_dir / name)


def test_plot_baseline_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plot-baseline", str(tmp_path)]) == 2
    assert _err_lines(capsys)[0].startswith("track-env: error:")


@pytest.mark.parametrize("years", ["0", "-1", "nan"])
def test_baseline_bad_years(tmp_path: Path, years: str, capsys) -> None:
    assert main(_argv(tmp_path / "run", years=years)) == 2
    assert _err_lines(capsys)[0].startswith("track-env: error: argument --years")
    assert not (tmp_path / "run").exists()


def test_baseline_unknown_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["baseline", "--config", "no_such_scenario", "--out", str(tmp_path / "run")]
    assert main(argv) == 2
    err = _err_lines(capsys)
    assert len(err) == 1 and err[0].startswith("track-env: error:")


def test_refuses_to_overwrite_a_run(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()}
    assert main(_argv(run_dir)) == 2
    err = _err_lines(capsys)
    assert len(err) == 1 and err[0].startswith("track-env: error:")
    assert str(run_dir) in err[0] and "--resume" in err[0] and "--overwrite" in err[0]
    assert {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()} == before


@pytest.mark.parametrize("state", ["missing", "empty"])
def test_resume_needs_a_run(tmp_path: Path, state: str, capsys) -> None:
    out = tmp_path / "run"
    if state == "empty":
        out.mkdir()
    assert main(_argv(out, "--resume")) == 2
    err = _err_lines(capsys)
    assert len(err) == 1 and err[0].startswith("track-env: error: --resume:")
    assert "nothing to resume" in err[0] and str(out) in err[0]
    assert ("does not exist" in err[0]) == (state == "missing")
    assert not (out / "run.json").exists()  # nothing was started


def test_resume_and_overwrite_exclude_each_other(tmp_path: Path, capsys) -> None:
    assert main(_argv(tmp_path / "run", "--resume", "--overwrite")) == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_library_refuses_too(run_dir: Path, tmp_path: Path) -> None:
    config = load_config(SCENARIO, numerics="fast")
    with pytest.raises(RunExistsError, match="finished iteration"):
        run_baseline(config, run_dir, years=float(YEARS))
    with pytest.raises(FileNotFoundError, match="nothing to resume"):
        run_baseline(config, tmp_path / "none", years=float(YEARS), resume=True)


@pytest.mark.slow
def test_sigint_ends_with_one_line_and_resumes(tmp_path: Path) -> None:
    """A real Ctrl-C in a running baseline: one line, exit 130, and --resume finishes it."""
    out = tmp_path / "run"
    # 30 years (~40 iterations after the first checkpoint): a 0.5-year run could finish on a
    # quiet machine before the interrupt arrives
    argv = [sys.executable, "-m", "track_env.cli", *_argv(out, years="30")]
    # a shell's background job (`cmd &`) ignores SIGINT, and an ignored SIGINT survives exec,
    # so Python would never raise KeyboardInterrupt: give the child the default disposition
    child = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not (out / "checkpoint.npz").is_file():  # interrupt mid-run, after an iteration
        assert child.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    assert "Traceback" not in err
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.startswith("track-env:")]
    assert lines[-1] == "track-env: interrupted; continue with --resume"
    done = subprocess.run([*argv, "--resume", "--json"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["finished"] is True and data["resumed_from"] >= 1
