"""Validation helpers shared by every configuration dataclass (physics, env, agents).

:class:`ConfigError` is the one error type of bad configuration input; :func:`param` makes a
dataclass field whose metadata records its unit, its source mark and two ranges:

* the **hard** range ``lo``/``hi``: what the equations accept at all (a mass > 0). Checked by
  :class:`Validated` on every construction.
* the **plausible** range ``plausible=(lo, hi)``: what any real high-speed or heavy-haul
  vehicle and slab / ballastless track lies in, narrow enough that grams for kilograms or
  millimetres for metres falls outside. Checked when a configuration is *read*
  (:func:`track_env.io.config_loader.from_mapping`, hence every YAML file) and by
  :func:`check_plausible`, and named as the cause when a scenario's time step is unstable.
  Code may build idealised models outside it on purpose (a rigid foundation, a rail without
  fasteners: the analytic verification tests do).

The module imports nothing but the standard library, so any layer may use it.

Source marks (see ``track_env/physics/README.md``): ``[S]`` read in a public source,
``[D]`` derived from other values, ``[A]`` an assumption of ours.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any

__all__ = [
    "ConfigError",
    "Validated",
    "check_plausible",
    "param",
    "plausible_text",
    "range_text",
]


class ConfigError(ValueError):
    """Invalid configuration value: names the file, the key path, the value and what is allowed."""

    def __init__(self, key: str, value: Any, allowed: str, file: str | None = None) -> None:
        """Build the message ``FILE: KEY = VALUE is invalid; allowed: ALLOWED``.

        Args:
            key: dotted key path of the bad value (``track.rail.mass_per_length``).
            value: the value given.
            allowed: what is allowed, with the unit (``[30, 90] kg/m``).
            file: the file the value came from, if any.
        """
        self.key = key
        self.value = value
        self.allowed = allowed
        self.file = file
        where = f"{file}: " if file else ""
        super().__init__(f"{where}{key} = {value!r} is invalid; allowed: {allowed}")

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        """Pickle by the constructor's arguments, so the error crosses process pools intact."""
        return (type(self), (self.key, self.value, self.allowed, self.file))

    def within(self, prefix: str | None = None, file: str | None = None) -> ConfigError:
        """Return the same error with a key-path prefix and/or a file name added."""
        key = f"{prefix}.{self.key}" if prefix else self.key
        return ConfigError(key, self.value, self.allowed, file or self.file)


def param(
    unit: str,
    source: str = "",
    *,
    default: Any = dataclasses.MISSING,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple[Any, ...] | None = None,
    plausible: tuple[float | None, float | None] | None = None,
    doc: str = "",
) -> Any:
    """A dataclass field with unit, source and allowed range in its metadata.

    Args:
        unit: the field's unit (``""`` for dimensionless or non-numeric fields).
        source: where the default or the bounds come from, with a mark ``[S]``/``[D]``/``[A]``.
        default: the default value (none: the field is required).
        lo: lower bound (None: unbounded below).
        hi: upper bound (None: unbounded above).
        lo_open: the lower bound itself is excluded.
        hi_open: the upper bound itself is excluded.
        choices: the allowed values of a non-numeric field.
        plausible: ``(lo, hi)`` closed range of real-world values, checked when a config is
            read (see the module docstring); ``None`` on a side: no plausibility bound there.
        doc: a longer explanation.

    Returns:
        A :func:`dataclasses.field` carrying the metadata.
    """
    meta = {
        "unit": unit,
        "source": source,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
        "choices": choices,
        "plausible": plausible,
        "doc": doc,
    }
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def range_text(meta: dict[str, Any]) -> str:
    """The allowed range of a field's metadata as text, e.g. ``[30, 90] kg/m``."""
    if meta.get("choices") is not None:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta.get("lo"), meta.get("hi")
    left = "(" if meta.get("lo_open") or lo is None else "["
    right = ")" if meta.get("hi_open") or hi is None else "]"
    lo_t = "-inf" if lo is None else f"{lo:g}"
    hi_t = "inf" if hi is None else f"{hi:g}"
    unit = meta.get("unit") or ""
    return f"{left}{lo_t}, {hi_t}{right} {unit}".rstrip()


def plausible_text(meta: Any) -> str:
    """The plausible range of a field's metadata as text, e.g. ``[30, 90] kg/m``."""
    lo, hi = meta["plausible"]
    return range_text({"lo": lo, "hi": hi, "unit": meta.get("unit", "")})


def _plausible_error(name: str, value: Any, meta: Any) -> ConfigError | None:
    """A ConfigError if the number ``value`` is outside the field's plausible range."""
    bounds = meta.get("plausible") if meta else None
    if bounds is None or value is None or isinstance(value, bool):
        return None
    if not isinstance(value, int | float) or not math.isfinite(value):
        return None  # type and finiteness are the hard check's business
    lo, hi = bounds
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        source = f"; bounds: {meta['source']}" if meta.get("source") else ""
        return ConfigError(
            name,
            value,
            f"{plausible_text(meta)} (plausible range; check the unit{source})",
        )
    return None


def check_plausible_values(cls: type, values: dict[str, Any]) -> None:
    """Check the plausible ranges of the given field values of dataclass ``cls``.

    Args:
        cls: a dataclass whose fields carry :func:`param` metadata.
        values: field name → value (fields not given are skipped).

    Raises:
        ConfigError: the first value outside its plausible range, naming the key, the value,
            the range and the unit.
    """
    for f in dataclasses.fields(cls):
        if f.name in values:
            err = _plausible_error(f.name, values[f.name], f.metadata)
            if err is not None:
                raise err


def check_plausible(obj: Any) -> None:
    """Check the plausible ranges of every field of ``obj`` and of its nested dataclasses.

    Args:
        obj: a :class:`Validated` dataclass instance (e.g. a whole ScenarioConfig).

    Raises:
        ConfigError: the first value outside its plausible range, with its dotted key path
            (``track.rail.mass_per_length``).
    """
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        err = _plausible_error(f.name, value, f.metadata)
        if err is not None:
            raise err
        items = value if isinstance(value, tuple) else (value,)
        for i, item in enumerate(items):
            if dataclasses.is_dataclass(item) and not isinstance(item, type):
                key = f"{f.name}[{i}]" if isinstance(value, tuple) else f.name
                try:
                    check_plausible(item)
                except ConfigError as exc:
                    raise exc.within(key) from None


def _check_field(name: str, value: Any, meta: Any) -> None:
    """Raise ConfigError if ``value`` is outside the range / choices in ``meta``."""
    if meta.get("choices") is not None:
        if value not in meta["choices"]:
            raise ConfigError(name, value, range_text(meta))
        return
    lo, hi = meta.get("lo"), meta.get("hi")
    if (lo is None and hi is None) or value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(name, value, "a number in " + range_text(meta))
    if not math.isfinite(value):
        raise ConfigError(name, value, "a finite number in " + range_text(meta))
    bad_lo = lo is not None and (value <= lo if meta.get("lo_open") else value < lo)
    bad_hi = hi is not None and (value >= hi if meta.get("hi_open") else value > hi)
    if bad_lo or bad_hi:
        raise ConfigError(name, value, range_text(meta))


class Validated:
    """Mixin: checks types and hard ranges of all fields from their metadata after construction.

    Every field's own range is checked first (in field order), then :meth:`_check` runs the
    cross-field checks. Plausible ranges are not checked here (see the module docstring):
    the loader checks them before constructing, and a cross-field check that fails may call
    :func:`check_plausible` to name an implausible value as the cause (the scenario's
    time-step check does: a 1e30 rail EI is reported as such, not as a time-step problem).
    """

    def __post_init__(self) -> None:
        """Check every field against its metadata, then the cross-field checks."""
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.metadata:
                _check_field(f.name, getattr(self, f.name), f.metadata)
        self._check()

    def _check(self) -> None:
        """Cross-field checks; subclasses override."""
