"""Evaluation figures: units, bars within physical bounds, safety events, titles inside."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.container import ErrorbarContainer  # noqa: E402

from agents import plots  # noqa: E402
from agents.episodes import METRICS, EpisodeResult  # noqa: E402
from agents.report import EvaluationResults, write_outputs  # noqa: E402
from agents.stats import MetricSummary  # noqa: E402


def episode(policy: str, seed: int, *, maintenance: float, safety_at: int | None) -> EpisodeResult:
    """A synthetic 6-step, 4-segment episode; ``safety_at``: the step that ended it for safety."""
    steps, n = 6, 4
    cost_m = np.zeros(steps)
    cost_m[1] = maintenance
    cost_s = np.zeros(steps)
    if safety_at is not None:
        cost_s[safety_at] = 20_000.0
    applied = np.zeros((steps, n), dtype=np.int64)
    applied[1, 2] = 3
    years = np.linspace(0.0, 3.0, steps + 1)
    metrics = dict.fromkeys(METRICS, 0.0)
    metrics.update(
        maintenance_cost=float(cost_m.sum()),
        safety_cost=float(cost_s.sum()),
        ride_quality_cost=1.0,
        total_cost=float(cost_m.sum() + cost_s.sum() + 1.0),
        safety_violations=float(safety_at is not None),
        interventions=1.0,
        possessions=1.0,
        steps=float(steps),
        years=3.0,
    )
    metrics["return"] = -1e-4 * metrics["total_cost"]
    return EpisodeResult(
        policy=policy,
        seed=seed,
        metrics=metrics,
        draws={"amplitude_mm": 12.0, "wavelength": 20.0, "centre_offset": 0.3, "x": 1.0},
        years_before=years[:-1],
        years_after=years[1:],
        actions=applied.copy(),
        applied=applied,
        deviation_mm=np.full((steps, n), 3.0),
        gap_mm=np.full((steps, n), 1.0),
        rewards=-1e-4 * (cost_m + cost_s),
        cost_maintenance=cost_m,
        cost_ride_quality=np.full(steps, 1.0 / steps),
        cost_safety=cost_s,
    )


@pytest.fixture()
def figures(monkeypatch):
    """The figures the plot functions close, kept open for inspection (closed afterwards)."""
    closed, real_close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: closed.append(fig))
    yield closed
    for fig in closed:
        real_close(fig)


def test_error_bars_stay_within_physical_bounds():
    # costs 0, 0, 0, 90: mean 22.5, Student-t half-width ≈ 71.6 > mean
    cost = MetricSummary.of([0.0, 0.0, 0.0, 90.0])
    assert cost.low < 0.0  # the symmetric interval would cross zero
    means, below, above = plots.error_bars([cost], "maintenance_cost")
    assert means[0] - below[0] == 0.0 and above[0] == pytest.approx(cost.half_width)
    ret = MetricSummary.of([0.0, -0.1, 0.0, -9.0])
    assert ret.high > 0.0
    means, below, above = plots.error_bars([ret], "return")
    assert means[0] + above[0] == 0.0 and below[0] == pytest.approx(ret.half_width)
    one = MetricSummary.of([5.0])  # n = 1: no interval, no bar
    assert plots.error_bars([one], "safety_cost")[1:] == (np.zeros(1), np.zeros(1))


def test_comparison_has_units_and_no_bar_below_zero(tmp_path, figures):
    res = EvaluationResults(
        seeds=[1, 2, 3, 4],
        episodes={
            "rare_work": [
                episode("rare_work", s, maintenance=m, safety_at=None)
                for s, m in zip([1, 2, 3, 4], [0.0, 0.0, 0.0, 90.0], strict=True)
            ],
            "unsafe": [episode("unsafe", s, maintenance=10.0, safety_at=5) for s in [1, 2, 3, 4]],
        },
    )
    path = res.plot_comparison(tmp_path / "comparison.png")
    assert path.is_file() and path.stat().st_size > 10_000
    (fig,) = figures
    for ax in fig.axes:
        label = ax.get_ylabel()
        metric = next(m for m in plots.COMPARISON_PANELS if label.startswith(METRICS[m]))
        assert f"[{plots.UNITS[metric]}]" in label and "[A]" not in label
        ends = [
            y
            for c in ax.containers
            if isinstance(c, ErrorbarContainer)
            for seg in c.lines[2][0].get_segments()
            for y in seg[:, 1]
        ]
        if metric == "return":
            assert max(ends) <= 0.0 and ax.get_ylim()[1] <= 0.0
        else:
            assert min(ends) >= 0.0 and ax.get_ylim()[0] >= 0.0
    assert "cost units, assumed" in plots.UNITS["maintenance_cost"]


def _inside(fig, artist) -> bool:
    fig.canvas.draw()
    box = artist.get_window_extent(fig.canvas.get_renderer())
    return box.x0 >= 0 and box.y0 >= 0 and box.x1 <= fig.bbox.x1 and box.y1 <= fig.bbox.y1


def test_interventions_marks_safety_events_and_draws_the_safety_cost(tmp_path, figures):
    ep = episode("threshold", 7, maintenance=5_000.0, safety_at=5)
    res = EvaluationResults(seeds=[7], episodes={"threshold": [ep]})
    for axis in ("step", "years"):
        path = res.plot_interventions(tmp_path / f"interventions_{axis}.png", time_axis=axis)
        assert path.is_file()
    fig = figures[0]
    title = fig._suptitle
    assert "safety limit exceeded at 3 years" in title.get_text()
    assert _inside(fig, title)  # not clipped
    heat, _, cost = fig.axes[:3]
    marks = [ln for ln in heat.get_lines() if ln.get_color() == "red"]
    assert len(marks) == 1 and marks[0].get_xdata()[0] == 5.5  # decision 5, step axis
    assert "safety limit exceeded" in [t.get_text() for t in heat.get_legend().get_texts()]
    curves = {ln.get_label(): ln for ln in cost.get_lines()}
    assert {"maintenance", "ride quality", "safety", "total"} <= set(curves)
    assert curves["safety"].get_ydata()[-1] == 20_000.0
    assert "cost units, assumed" in cost.get_ylabel() and "[A]" not in cost.get_ylabel()


def test_interventions_without_safety_event_says_so(tmp_path, figures):
    ep = episode("threshold", 7, maintenance=5_000.0, safety_at=None)
    EvaluationResults(seeds=[7], episodes={"t": [ep]}).plot_interventions(tmp_path / "i.png")
    fig = figures[0]
    assert "no safety limit exceeded" in fig._suptitle.get_text()
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_color() == "red"]


def test_write_outputs_writes_strict_json_and_every_figure(tmp_path):
    ep = episode("threshold", 7, maintenance=5_000.0, safety_at=5)
    res = EvaluationResults(seeds=[7], episodes={"threshold": [ep]})
    names = {p.name for p in write_outputs(res, tmp_path, meta={"x": float("nan")})}
    assert {"comparison.png", "interventions.png", "episodes.json", "evaluation.json"} <= names
    assert "NaN" not in (tmp_path / "evaluation.json").read_text()
    assert "n=1: no confidence interval" in (tmp_path / "table.md").read_text()
