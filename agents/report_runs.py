"""A learner's training runs in an evaluation's summary and table (``evaluate --group``).

:func:`summarise_groups` pools each group's runs against the reference with
:func:`agents.run_stats.across_runs`; :func:`groups_table` prints them below the per-policy
table of :func:`agents.report.paired_table`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from agents.run_stats import across_runs
from agents.stats import format_value

__all__ = ["check_group", "groups_table", "summarise_groups"]


def check_group(name: str, members: Sequence[str], labels: Sequence[str], reference: str) -> None:
    """Refuse a group that is empty, repeats a label, or names the reference or an unknown label.

    Raises:
        ValueError: naming the group, what is wrong, and the labels it may hold.
    """
    allowed = [p for p in labels if p != reference]
    bad = [m for m in members if m not in allowed]
    if not members or bad or len(set(members)) < len(members):
        what = "no label" if not members else f"label {bad[0]!r}" if bad else "a label repeated"
        raise ValueError(
            f"group {name!r} = {list(members)}: {what}; each label once, one of the evaluated "
            f"policies other than the reference {reference!r}: {', '.join(allowed) or 'none'}"
        )


def summarise_groups(
    groups: Mapping[str, Sequence[str]],
    per: Mapping[str, Sequence[Mapping[str, Any]]],
    reference: str,
    bootstrap: int,
) -> dict[str, Any]:
    """Name → the group's ``labels`` and the :class:`~agents.run_stats.RunsSummary` of their costs.

    Args:
        groups: name → labels of one learner's training runs.
        per: label → its episode records, in the seeds' order (the reference's included).
        reference: the label every run is paired with.
        bootstrap: two-way bootstrap resamples (seeded; 0: none).

    Raises:
        ValueError: a group :func:`check_group` refuses.
    """
    ref_cost = [r["total_cost"] for r in per[reference]]
    out: dict[str, Any] = {}
    for name, members in groups.items():
        members = list(members)
        check_group(name, members, list(per), reference)
        costs = [[r["total_cost"] for r in per[m]] for m in members]
        runs = across_runs(costs, ref_cost, bootstrap=bootstrap).to_json()
        out[name] = {"labels": members, **runs}
    return out


def groups_table(groups: Mapping[str, Any], reference: str) -> list[str]:
    """Markdown lines: one row per group of :func:`summarise_groups`, and what the columns mean."""
    lines = [
        "| learner (runs) | Δ vs reference | t-CI over runs | two-way bootstrap 95 % | Δ % "
        "| runs cheaper | Δ per run |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, g in groups.items():
        lo, hi, b_lo, b_hi = g["low"], g["high"], g["bootstrap_low"], g["bootstrap_high"]
        t_ci = "–" if lo is None else f"[{format_value(lo)}, {format_value(hi)}]"
        boot = "–" if b_lo is None else f"[{format_value(b_lo)}, {format_value(b_hi)}]"
        rel = "–" if g["relative"] is None else f"{100 * g['relative']:+.1f} %"
        each = ", ".join(format_value(d) for d in g["run_mean_diffs"])
        lines.append(
            f"| {name} ({g['runs']}) | {format_value(g['mean_diff'])} | {t_ci} | {boot} | {rel} "
            f"| {g['runs_cheaper']} of {g['runs']} | {each} |"
        )
    lines += [
        "",
        f"A learner's training runs pooled against `{reference}`: Δ = mean over runs and "
        "episodes; the t-CI is over the runs' mean Δ (runs − 1 degrees of freedom); the "
        "bootstrap draws runs and episodes (an episode for all runs at once).",
    ]
    return lines
