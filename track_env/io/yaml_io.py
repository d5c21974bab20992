"""YAML reading for every config: YAML 1.2 floats, duplicate keys refused, deep merge.

Plain PyYAML (YAML 1.1) reads ``4.0e7`` and ``1e-4`` as *strings*; :class:`_Loader`, still a
``SafeLoader``, resolves them as floats, as YAML 1.2 does. Plain PyYAML also keeps the last of
two equal keys silently; here that is a :class:`ConfigError` naming the key and both lines.
:func:`deep_merge` is how ``base:`` sections are overridden.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from track_env.physics.validation import ConfigError

__all__ = ["deep_merge", "load_yaml"]


class _GivenTwice:
    """The "value" of a duplicate key in an error message: ``<given twice: lines 3 and 9>``."""

    def __init__(self, first_line: int, second_line: int) -> None:
        self.lines = (first_line, second_line)

    def __repr__(self) -> str:
        return f"<given twice: lines {self.lines[0]} and {self.lines[1]}>"


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``1e-4`` and ``4.0e7``."""


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _find_duplicate(node: yaml.Node, path: str = "", seen: set[int] | None = None) -> Any:
    """The first key given twice in one mapping of a composed YAML tree, or None.

    Returns:
        ``(dotted key path, first line, second line)`` (lines 1-based), or None.
    """
    seen = set() if seen is None else seen
    if id(node) in seen:  # an alias of a node already walked
        return None
    seen.add(id(node))
    if isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            found = _find_duplicate(item, f"{path}[{i}]", seen)
            if found:
                return found
    elif isinstance(node, yaml.MappingNode):
        lines: dict[tuple[str, str], int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor` merges are fine
                continue
            line = key_node.start_mark.line + 1
            first = lines.setdefault((key_node.tag, key_node.value), line)
            if first != line:
                return _join(path, key_node.value), first, line
            found = _find_duplicate(value_node, _join(path, key_node.value), seen)
            if found:
                return found
    return None


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read one YAML file that must hold a mapping (``yaml.safe_load``).

    Args:
        path: the file.

    Returns:
        The mapping (an empty file gives ``{}``).

    Raises:
        ConfigError: the file cannot be read, is not valid YAML, holds a key twice in one
            mapping (naming the dotted key path and both lines) or does not hold a mapping.
    """
    path = Path(path)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            "config", file, f"a readable file ({exc.strerror or exc})", file
        ) from None
    except UnicodeDecodeError as exc:
        raise ConfigError("config", file, f"a UTF-8 text file ({exc.reason})", file) from None
    loader = _Loader(text)
    try:
        # compose first: the node tree still has every key with its line, so a key given
        # twice can be named (construction would keep the last one silently)
        node = loader.get_single_node()
        duplicate = _find_duplicate(node) if node is not None else None
        if duplicate is not None:
            key, first, second = duplicate
            raise ConfigError(
                key,
                _GivenTwice(first, second),
                "each key once per mapping (plain YAML would silently keep the last)",
                file,
            )
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "?"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(
            "config", f"YAML syntax error at {where}", f"valid YAML ({problem})", file
        ) from None
    finally:
        loader.dispose()
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            "config", data, "a YAML mapping (key: value lines) at the top level", file
        )
    return dict(data)


def deep_merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``override`` on top of ``base``: nested mappings merge, everything else replaces."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out
