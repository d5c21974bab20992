"""Results of an evaluation: summaries with confidence intervals, tables, CSV, files on disk.

:class:`EvaluationResults` holds every policy's episodes on the same seeds and gives the mean
and 95 % confidence interval (Student t) per policy and metric as a Markdown table or CSV;
:func:`write_outputs` writes them, the episodes, the run's metadata and the figures
(:mod:`agents.plots`) into a folder (the v0 env).

For the v1 env (:mod:`agents.evaluate_v1`, episode records as dicts), :func:`summarise_v1`
gives each policy's life-cycle cost and its paired difference to a reference policy,
:func:`paired_table` prints it and :func:`write_outputs_v1` writes the files.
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
from agents.report_runs import groups_table, summarise_groups
from agents.stats import MetricSummary, format_value, paired_difference
from track_env.io.results import atomic_write_json

__all__ = [
    "EPISODE_COLUMNS_V1",
    "TABLE_METRICS",
    "EvaluationResults",
    "episodes_csv_v1",
    "paired_table",
    "summarise_v1",
    "write_outputs",
    "write_outputs_v1",
]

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


# --------------------------------------------------------------------------------------------
# v1: records (agents.evaluate_v1.run_episode_v1), paired against a reference
# --------------------------------------------------------------------------------------------

EPISODE_COLUMNS_V1 = (
    "total_cost",
    "return",
    "steps",
    "years",
    "possessions",
    "inspections",
    "invalid_actions",
    "safety_end",
    "wall_s",
)
"""Per-episode columns of ``episodes.csv`` (v1), after ``policy, seed``; then the cost terms."""


def _ci(values: Sequence[float]) -> dict[str, float | int | None]:
    s = MetricSummary.of(values)
    fin = {k: (v if np.isfinite(v) else None) for k, v in (("std", s.std), ("ci95", s.half_width))}
    return {"mean": s.mean, **fin, "n": s.n}


def summarise_v1(
    records: Sequence[Mapping[str, Any]],
    labels: Sequence[str],
    seeds: Sequence[int],
    reference: str,
    *,
    bootstrap: int = 10_000,
    groups: Mapping[str, Sequence[str]] | None = None,
) -> dict[str, Any]:
    """Per policy: life-cycle cost and other figures, and the paired difference to ``reference``.

    Args:
        records: episode records, one per (label, seed) at least for these.
        labels: the policies, in table order.
        seeds: the seeds (the same for every policy: the pairs).
        reference: the label every policy is compared with (the best tuned rule).
        bootstrap: resamples of the paired bootstrap CI (seeded; 0: none).
        groups: name → labels of one learner's training runs, pooled against ``reference``
            (:func:`agents.report_runs.summarise_groups`).

    Returns:
        JSON-ready: ``reference``, ``seeds``, ``policies`` (label → ``total_cost``, ``return``,
        ``wall_s`` as mean/std/ci95/n; ``possessions``, ``inspections``, ``invalid_actions``
        means; ``safety_ends`` count; ``costs`` term means; ``paired``: the
        :class:`~agents.stats.PairedSummary` of total cost vs the reference, ``None`` for
        the reference itself); with ``groups``, ``groups`` (name → ``labels`` and the
        :class:`~agents.run_stats.RunsSummary` of their total costs).

    Raises:
        ValueError: ``reference`` not among ``labels``, a missing (label, seed) episode, or a
            group that is empty, repeats a label, names one not among ``labels`` or the
            reference.
    """
    if reference not in labels:
        raise ValueError(f"reference = {reference!r}; allowed: one of {', '.join(labels)}")
    by = {(r["label"], int(r["seed"])): r for r in records}
    missing = [(p, s) for p in labels for s in seeds if (p, int(s)) not in by]
    if missing:
        raise ValueError(f"no episode of {missing[0][0]!r} on seed {missing[0][1]}")
    per = {p: [by[(p, int(s))] for s in seeds] for p in labels}
    ref_cost = [r["total_cost"] for r in per[reference]]
    out: dict[str, Any] = {}
    for p, recs in per.items():
        cost = [r["total_cost"] for r in recs]
        terms = sorted({k for r in recs for k in r["costs"]})
        paired = None
        if p != reference:
            paired = paired_difference(cost, ref_cost, bootstrap=bootstrap).to_json()
        out[p] = {
            "total_cost": _ci(cost),
            "return": _ci([r["return"] for r in recs]),
            "wall_s": _ci([r["wall_s"] for r in recs]),
            **{k: float(np.mean([r[k] for r in recs])) for k in _MEANS_V1},
            "safety_ends": int(sum(bool(r["safety_end"]) for r in recs)),
            "costs": {k: float(np.mean([r["costs"].get(k, 0.0) for r in recs])) for k in terms},
            "paired": paired,
        }
    summary = {"reference": reference, "seeds": [int(s) for s in seeds], "policies": out}
    if groups:
        summary["groups"] = summarise_groups(groups, per, reference, bootstrap)
    return summary


_MEANS_V1 = ("possessions", "inspections", "invalid_actions", "steps", "years")


def _pm(mean: float, half: float | None) -> str:
    return format_value(mean) + ("" if half is None else f" ± {format_value(half)}")


def paired_table(summary: Mapping[str, Any]) -> str:
    """A Markdown table of :func:`summarise_v1`: cost, paired Δ to the reference and its CIs."""
    ref = summary["reference"]
    head = (
        "| policy | life-cycle cost | Δ vs reference (95 % t-CI) | Δ bootstrap 95 % | Δ % "
        "| return | possessions | inspections | safety ends |"
    )
    lines = [head, "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p, row in summary["policies"].items():
        c, pr = row["total_cost"], row["paired"]
        if pr is None:
            delta = boot = rel = "reference"
        else:
            lo, hi = pr["low"], pr["high"]
            ci = "" if lo is None else f" [{format_value(lo)}, {format_value(hi)}]"
            delta = format_value(pr["mean_diff"]) + ci
            b_lo, b_hi = pr["bootstrap_low"], pr["bootstrap_high"]
            boot = "–" if b_lo is None else f"[{format_value(b_lo)}, {format_value(b_hi)}]"
            rel = "–" if pr["relative"] is None else f"{100 * pr['relative']:+.1f} %"
        lines.append(
            f"| `{p}` | {_pm(c['mean'], c['ci95'])} | {delta} | {boot} | {rel} | "
            f"{_pm(row['return']['mean'], row['return']['ci95'])} | "
            f"{format_value(row['possessions'])} | {format_value(row['inspections'])} | "
            f"{row['safety_ends']} |"
        )
    n = len(summary["seeds"])
    lines += [
        "",
        f"Over {n} paired episodes (seeds {summary['seeds'][0]}…{summary['seeds'][-1]}, the "
        f"same reset(seed) for every policy); reference `{ref}`. Cost: mean ± 95 % t half-width, "
        "in the env config's cost unit (assumed, undiscounted); Δ = policy − reference per seed "
        "(negative: cheaper); Δ % = mean Δ / reference mean; possessions and inspections are "
        "means per episode; safety ends are counted.",
    ]
    if summary.get("groups"):
        lines += ["", *groups_table(summary["groups"], ref)]
    return "\n".join(lines)


def episodes_csv_v1(records: Sequence[Mapping[str, Any]]) -> str:
    """Every episode as CSV: ``policy, seed``, :data:`EPISODE_COLUMNS_V1`, the cost terms."""
    terms = sorted({k for r in records for k in r["costs"]})
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["policy", "seed", *EPISODE_COLUMNS_V1, *terms])
    for r in records:
        w.writerow(
            [r["label"], r["seed"], *(repr(r[k]) for k in EPISODE_COLUMNS_V1)]
            + [repr(r["costs"].get(k, 0.0)) for k in terms]
        )
    return buf.getvalue()


def write_outputs_v1(
    records: Sequence[Mapping[str, Any]],
    summary: Mapping[str, Any],
    out_dir: str | Path,
    meta: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Write ``summary.json`` (summary + ``meta``, strict JSON), ``table.md``, ``episodes.csv``.

    The episodes themselves (``episodes.jsonl``) are written as they finish by
    :func:`agents.evaluate_v1.evaluate_v1`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(paired_table(summary) + "\n", encoding="utf-8")
    (out / "episodes.csv").write_text(episodes_csv_v1(records), encoding="utf-8")
    atomic_write_json(out / "summary.json", {**summary, "run": dict(meta or {})})
    return [out / "summary.json", out / "table.md", out / "episodes.csv"]
