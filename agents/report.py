"""Results of an evaluation: summaries with confidence intervals, tables, CSV, files on disk.

:class:`EvaluationResults` holds every policy's episodes on the same seeds and gives the mean
and 95 % confidence interval (Student t) per policy and metric as a Markdown table or CSV;
:func:`write_outputs` writes them, the episodes, the run's metadata and the figures
(:mod:`agents.plots`) into a folder.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents import plots
from agents.episodes import METRICS, EpisodeResult
from agents.stats import MetricSummary, format_value
from track_env.io.results import atomic_write_json

__all__ = ["TABLE_METRICS", "EvaluationResults", "write_outputs"]

TABLE_METRICS = (
    "return",
    "maintenance_cost",
    "ride_quality_cost",
    "safety_violations",
    "interventions",
    "steps",
    "years",
)
"""Columns of the printed (Markdown) table; the CSV has every metric."""


@dataclass
class EvaluationResults:
    """Episodes of every policy on the same seeds.

    Attributes:
        seeds: the reset seeds, in order.
        episodes: per policy label, one :class:`~agents.episodes.EpisodeResult` per seed.
    """

    seeds: list[int]
    episodes: dict[str, list[EpisodeResult]]

    @property
    def policies(self) -> list[str]:
        """Policy labels, in the order given."""
        return list(self.episodes)

    def values(self, policy: str, metric: str) -> np.ndarray:
        """One metric of a policy over the seeds."""
        return np.array([e.metrics[metric] for e in self.episodes[policy]])

    def summary(self) -> dict[str, dict[str, MetricSummary]]:
        """Per policy and metric: mean and 95 % confidence interval."""
        return {p: {m: MetricSummary.of(self.values(p, m)) for m in METRICS} for p in self.episodes}

    def episode(self, policy: str | None = None, seed: int | None = None) -> EpisodeResult:
        """One episode (default: the first policy that is not ``do_nothing``, the first seed)."""
        if policy is None:
            policy = next((p for p in self.policies if p != "do_nothing"), self.policies[0])
        seed = self.seeds[0] if seed is None else seed
        return next(e for e in self.episodes[policy] if e.seed == seed)

    def to_json(self) -> dict[str, Any]:
        """Everything, JSON-ready (traces included)."""
        return {
            "seeds": list(self.seeds),
            "episodes": {p: [e.to_json() for e in eps] for p, eps in self.episodes.items()},
        }

    def markdown(self, metrics: Sequence[str] = TABLE_METRICS) -> str:
        """A Markdown table: one row per policy, ``mean ± 95 % CI half-width`` per metric."""
        summary = self.summary()
        n = len(self.seeds)
        head = ["policy"] + [METRICS[m] for m in metrics]
        lines = [
            "| " + " | ".join(head) + " |",
            "|" + "|".join(["---"] + ["---:"] * len(metrics)) + "|",
        ]
        for p in self.episodes:
            cells = [f"`{p}`"]
            for m in metrics:
                s = summary[p][m]
                cells.append(
                    format_value(s.mean) + ("" if n < 2 else f" ± {format_value(s.half_width)}")
                )
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        ci = (
            "Mean ± 95 % confidence half-width (Student t)"
            if n >= 2
            else "Means (n=1: no confidence interval)"
        )
        lines.append(
            f"{ci} over {n} episode{'s' if n != 1 else ''} (seeds {self.seeds[0]}…"
            f"{self.seeds[-1]}); costs in the env config's cost unit (an assumed monetary "
            "unit); return = −cost × reward_scale."
        )
        return "\n".join(lines)

    def csv(self) -> str:
        """The summary as CSV: ``policy, metric, n, mean, std, ci95_half, ci95_low, ci95_high``."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["policy", "metric", "n", "mean", "std", "ci95_half", "ci95_low", "ci95_high"])
        for p, per in self.summary().items():
            for m, s in per.items():
                w.writerow(
                    [p, m, s.n, repr(s.mean), repr(s.std), repr(s.half_width)]
                    + [repr(s.low), repr(s.high)]
                )
        return buf.getvalue()

    def episodes_csv(self) -> str:
        """Every episode's metrics as CSV: ``policy, seed, <metrics>``."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["policy", "seed", *METRICS])
        for p, eps in self.episodes.items():
            for e in eps:
                w.writerow([p, e.seed, *(repr(e.metrics[m]) for m in METRICS)])
        return buf.getvalue()

    def plot_comparison(self, path: str | Path) -> Path:
        """Return and cost components per policy (:func:`agents.plots.plot_comparison`)."""
        return plots.plot_comparison(self.summary(), len(self.seeds), path)

    def plot_interventions(
        self,
        path: str | Path,
        policy: str | None = None,
        seed: int | None = None,
        time_axis: str = "step",
    ) -> Path:
        """One episode's work, safety events and costs (:func:`agents.plots.plot_interventions`).

        Args:
            path: the PNG to write.
            policy: a policy label (default: the first that is not ``do_nothing``).
            seed: one of the seeds (default: the first).
            time_axis: ``"step"`` or ``"years"``.
        """
        return plots.plot_interventions(self.episode(policy, seed), path, time_axis)


def write_outputs(
    results: EvaluationResults,
    out_dir: str | Path,
    plot_policy: str | None = None,
    plot_seed: int | None = None,
    meta: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Write the table, the episodes, the run's metadata and the figures into a folder.

    Files: ``table.md``, ``table.csv``, ``episodes.csv``, ``episodes.json`` (traces),
    ``evaluation.json`` (``meta``), ``comparison.png`` and ``interventions.png``. JSON files
    are strict (NaN and infinities written as ``null``).

    Returns:
        The paths written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in (
        ("table.md", results.markdown() + "\n"),
        ("table.csv", results.csv()),
        ("episodes.csv", results.episodes_csv()),
    ):
        (out / name).write_text(text, encoding="utf-8")
        paths.append(out / name)
    for name, obj in (("episodes.json", results.to_json()), ("evaluation.json", dict(meta or {}))):
        atomic_write_json(out / name, obj)
        paths.append(out / name)
    paths.append(results.plot_comparison(out / "comparison.png"))
    paths.append(results.plot_interventions(out / "interventions.png", plot_policy, plot_seed))
    return paths
