"""Command line: ``track-env <command> ...`` (one module per command group).

Core commands:

* ``pass`` (:mod:`~track_env.cli.pass_command`): one vehicle pass of a scenario; its indices
  as a table or JSON, optionally figures plus ``indices.json`` and ``resolved_config.json``.
* ``configs`` (:mod:`~track_env.cli.configs`): every config kind with its names and each
  file's first comment line.
* ``baseline`` / ``plot-baseline`` (:mod:`~track_env.cli.baseline`): the long-term
  no-maintenance run of a scenario into a result folder (resumable) and its figures.

Other packages add commands through the entry-point group ``track_env.commands`` (the agents'
``train``, ``evaluate``, ``tune-rules``); see :mod:`~track_env.cli.app`.
"""

from track_env.cli.app import build_parser, main
from track_env.cli.common import PROG, CommandError

__all__ = ["PROG", "CommandError", "build_parser", "main"]
