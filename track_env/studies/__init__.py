"""Studies built on the simulation: each collects runs, checks them and reads findings off them.

* :mod:`~track_env.studies.paper_baseline`: the paper's no-maintenance baseline (flat track
  and six cosine settlements) read against the abstract's three findings.
"""
