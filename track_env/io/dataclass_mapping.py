"""Mapping (from YAML) → validated, frozen dataclass, with errors naming file and key path.

Field types come from the type hints; each field's :func:`~track_env.physics.validation.param`
metadata gives its unit (quoted in errors) and its plausible range, which is checked here,
before the dataclass's own hard-range and cross-field checks (so a unit slip is named as such).
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from track_env.physics.validation import ConfigError, check_plausible_values

__all__ = ["MISSING", "from_mapping", "type_text"]

T = TypeVar("T")


class _Missing:
    """Placeholder value of a required key that is absent (prints as ``<missing>``)."""

    def __repr__(self) -> str:
        return "<missing>"


MISSING = _Missing()
"""The value shown for a required key that is absent."""


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _unit_text(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def type_text(tp: Any) -> str:
    """Human description of a type hint."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        parts = [type_text(a) for a in args if a is not type(None)]
        if type(None) in args:
            parts.append("null")
        return " or ".join(parts)
    if origin is tuple:
        return f"a list of {type_text(typing.get_args(tp)[0])}"
    if dataclasses.is_dataclass(tp):
        return f"a mapping ({tp.__name__})"
    return {
        float: "a number",
        int: "an integer",
        str: "a string",
        bool: "true or false",
    }.get(tp, getattr(tp, "__name__", str(tp)))


def _looks_numeric(value: str) -> bool:
    try:
        float(value)
    except ValueError:
        return False
    return True


def _convert_union(tp: Any, value: Any, *, file: str | None, key: str, unit: str) -> Any:
    """``X | None`` or ``X | Y``: null where allowed, else the first arm that fits."""
    args = typing.get_args(tp)
    if value is None:
        if type(None) in args:
            return None
        raise ConfigError(key, value, type_text(tp) + _unit_text(unit), file)
    arms = [a for a in args if a is not type(None)]
    if len(arms) == 1:
        try:
            return _convert(arms[0], value, file=file, key=key, unit=unit)
        except ConfigError as exc:
            if exc.key != key:  # error deeper inside a nested value: keep it
                raise
            raise ConfigError(key, value, type_text(tp) + _unit_text(unit), file) from None
    for arm in arms:
        try:
            return _convert(arm, value, file=file, key=key, unit=unit)
        except ConfigError:
            continue
    raise ConfigError(key, value, type_text(tp) + _unit_text(unit), file)


def _convert_tuple(tp: Any, value: Any, *, file: str | None, key: str, unit: str) -> Any:
    """``tuple[X, ...]``: a YAML list, each item converted (key ``key[i]``)."""
    args = typing.get_args(tp)
    if len(args) != 2 or args[1] is not Ellipsis:
        raise TypeError(f"unsupported field type {tp!r} at {key}")
    if not isinstance(value, list | tuple):
        raise ConfigError(key, value, type_text(tp), file)
    return tuple(
        _convert(args[0], item, file=file, key=f"{key}[{i}]", unit=unit)
        for i, item in enumerate(value)
    )


def _convert_scalar(tp: Any, value: Any, *, file: str | None, key: str, unit: str) -> Any:
    """``float`` (an int or a float), ``int``, ``bool``, ``str`` or ``Any``."""
    if tp is Any:
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            hint = ""
            if isinstance(value, str) and _looks_numeric(value):
                hint = " (quoted numbers are text: remove the quotes)"
            raise ConfigError(key, value, "a number" + _unit_text(unit) + hint, file)
        return float(value)
    # bool is a subclass of int: an int field must not take true/false
    checks = {
        int: (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
        bool: (lambda v: isinstance(v, bool), "true or false"),
        str: (lambda v: isinstance(v, str), "a string"),
    }
    if tp not in checks:
        raise TypeError(f"unsupported field type {tp!r} at {key}")
    ok, text = checks[tp]
    if not ok(value):
        raise ConfigError(key, value, text + ("" if tp is bool else _unit_text(unit)), file)
    return value


def _convert(tp: Any, value: Any, *, file: str | None, key: str, unit: str) -> Any:
    """Convert one YAML value to the type hint ``tp``; ConfigError if it does not fit."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return _convert_union(tp, value, file=file, key=key, unit=unit)
    if origin is tuple:
        return _convert_tuple(tp, value, file=file, key=key, unit=unit)
    if dataclasses.is_dataclass(tp):
        return from_mapping(tp, value, file=file, key_prefix=key)
    return _convert_scalar(tp, value, file=file, key=key, unit=unit)


def from_mapping(cls: type[T], data: Any, *, file: str | None = None, key_prefix: str = "") -> T:
    """Build a (nested) dataclass from a mapping, checking keys and types.

    Field types come from ``typing.get_type_hints(cls)``: ``float`` takes an int or a float
    (not a bool or a string), ``int`` only an int, ``str`` a string, ``bool`` true/false,
    ``X | None`` also null, a dataclass a mapping, ``tuple[X, ...]`` a list. Fields with a
    default may be left out.

    Args:
        cls: the dataclass to build.
        data: the mapping (from YAML).
        file: the file the mapping came from, for error messages.
        key_prefix: dotted key path of ``data`` inside the file (``""`` at the top level).

    Returns:
        The validated, frozen instance.

    Raises:
        ConfigError: unknown key, missing required key, wrong type, a value outside its
            plausible range (checked here, before the dataclass's own checks), or a hard
            range / cross-field check of the dataclass failed; the error names ``file`` and
            the full key path.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    if not isinstance(data, Mapping):
        raise ConfigError(
            key_prefix or "config",
            data,
            f"a mapping with keys {', '.join(fields)}",
            file,
        )
    unknown = [k for k in data if k not in fields]
    if unknown:
        bad = unknown[0]
        close = difflib.get_close_matches(str(bad), list(fields), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(
            _join(key_prefix, str(bad)),
            data[bad],
            f"a known key of {cls.__name__}: {', '.join(fields)}{hint}",
            file,
        )
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key = _join(key_prefix, name)
        unit = f.metadata.get("unit", "") if f.metadata else ""
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(
                    key,
                    MISSING,
                    f"a required key: {type_text(hints[name])}" + _unit_text(unit),
                    file,
                )
            continue
        kwargs[name] = _convert(hints[name], data[name], file=file, key=key, unit=unit)
    try:
        # plausible ranges first: a unit slip is reported as such, before the hard range or
        # a cross-field check (an unstable time step) could name a consequence of it
        check_plausible_values(cls, kwargs)
        return cls(**kwargs)
    except ConfigError as exc:
        raise exc.within(key_prefix or None, file) from None
