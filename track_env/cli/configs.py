"""``track-env configs``: every config kind, its names and each file's first comment line."""

from __future__ import annotations

import argparse

from track_env.cli.common import EXIT_OK

__all__ = ["cmd_configs", "configs_text", "register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``configs`` command."""
    p = subparsers.add_parser(
        "configs",
        help="list the available configs of every kind (scenarios, vehicles, …, agents)",
        description="List the configs found in the configs folder by kind (scenarios, "
        "vehicles, tracks, numerics, longterm, env, agents), each name with its file's "
        "first comment line. A name is what --config, --numerics, --env-config … accept.",
    )
    p.set_defaults(func=cmd_configs)


def configs_text() -> list[str]:
    """The lines ``track-env configs`` prints: per kind a ``KIND:`` line, then the names."""
    from track_env.io.config_loader import (  # noqa: PLC0415
        CONFIG_KINDS,
        config_dir,
        config_path,
        config_summary,
        list_configs,
    )

    lines = [f"configs folder: {config_dir()}"]
    for kind in CONFIG_KINDS:
        names = list_configs(kind)
        lines.append(f"{kind}:")
        width = max((len(n) for n in names), default=0)
        for name in names:
            summary = config_summary(config_path(kind, name))
            lines.append(f"  {name:<{width}}  {summary}".rstrip() if summary else f"  {name}")
        if not names:
            lines.append("  (none)")
    return lines


def cmd_configs(args: argparse.Namespace) -> int:
    """Print :func:`configs_text`, a line at a time (so ``| head`` stops it early)."""
    for line in configs_text():
        print(line)
    return EXIT_OK
