"""The line's headroom study: tuned rules against hindsight, paired on training seeds.

:func:`~track_env.studies.line_headroom.search.line_hindsight_search` finds, knowing the
episode, a cheaper plan of possessions and per-site recipes than a tuned rule's;
:func:`~track_env.studies.line_headroom.study.run_line_headroom` runs it with the do-nothing
and tuned baselines on each seed and summarises the paired differences. Command:
``scripts/line_headroom.py``.
"""
