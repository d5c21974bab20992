"""Small helpers of the agents' commands."""

from __future__ import annotations

import argparse
import sys

from track_env.cli.common import PROG, UsageError

__all__ = ["at_least", "command_line"]


def command_line(args: argparse.Namespace) -> list[str]:
    """The command line as run (recorded in result files)."""
    return [PROG, *getattr(args, "argv", sys.argv[1:])]


def at_least(value: int | None, lo: int, option: str) -> None:
    """Check an optional integer option.

    Raises:
        UsageError: ``value`` is given and below ``lo``.
    """
    if value is not None and value < lo:
        raise UsageError(f"argument {option}: must be ≥ {lo}, not {value}")
