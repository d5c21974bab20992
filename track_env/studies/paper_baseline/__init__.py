"""The paper's no-maintenance baseline as library code: collect → diagnostics → findings.

* :mod:`.collect`: run (or resume) one scenario's baseline and collect its numbers into a
  :class:`ScenarioResult`;
* :mod:`.diagnostics`: plausibility checks of one run (:class:`Diagnostics`);
* :mod:`.findings`: the abstract's three findings computed from the results
  (:func:`findings`, the one criterion the script and the tests both use);
* :mod:`.report`: ``table.md``, ``table.csv``, the JSON document and ``comparison.png``.

``scripts/reproduce_paper_baseline.py`` is the command line over these.
"""

from track_env.studies.paper_baseline.collect import (
    QUANTITIES,
    SCENARIOS,
    ScenarioResult,
    collect,
    run_scenario,
)
from track_env.studies.paper_baseline.diagnostics import Diagnostics, diagnostics
from track_env.studies.paper_baseline.findings import (
    SEVERE_GAP_MM,
    SMALL_RATIO,
    UNCHANGED,
    Findings,
    findings,
)

__all__ = [
    "QUANTITIES",
    "SCENARIOS",
    "SEVERE_GAP_MM",
    "SMALL_RATIO",
    "UNCHANGED",
    "Diagnostics",
    "Findings",
    "ScenarioResult",
    "collect",
    "diagnostics",
    "findings",
    "run_scenario",
]
