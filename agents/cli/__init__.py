"""The agents' commands of ``track-env``: ``train``, ``evaluate``, ``tune-rules``.

They plug into the CLI through the entry-point group ``track_env.commands``
(``agents = "agents.cli:register"`` in ``pyproject.toml``), so ``track_env`` never imports
``agents``. :func:`register` adds the three parsers (:mod:`agents.cli.train`,
:mod:`agents.cli.evaluate`); each command is ``cmd(args) -> int`` and fails by raising
:class:`~track_env.cli.common.CommandError` (one line; exit 2 for a bad argument), which the
CLI main prints. Progress bars (episodes) go to stderr, only when it is a terminal, and never
with ``--quiet``.
"""

from __future__ import annotations

import argparse

from agents.cli import evaluate, train, tune_rules

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``train``, ``evaluate`` and ``tune-rules`` to the ``track-env`` parser.

    Args:
        subparsers: the parser's ``add_subparsers()`` object.
    """
    train.add_train(subparsers)
    evaluate.add_evaluate(subparsers)
    tune_rules.add_tune_rules(subparsers)
