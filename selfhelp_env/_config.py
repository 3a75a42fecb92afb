"""Shared helpers for the frozen, validated configuration dataclasses of every stage.

Every stage owns a frozen dataclass (``WorldConfig``, ``VisionConfig``, ...) with a
``PRESETS`` table and a ``from_preset(name, **overrides)`` constructor built on
:func:`from_preset`. Bad values raise ``ValueError`` naming the field, the value and what is
allowed; :func:`config_key` turns configurations into a stable cache key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from typing import Any, Iterable, Mapping, TypeVar

import numpy as np

PRESET_NAMES = ("paper", "small", "tiny")

T = TypeVar("T")


def check_preset(preset: str, arg: str = "preset") -> str:
    if preset not in PRESET_NAMES:
        raise ValueError(f"{arg}={preset!r} is not a preset; allowed: {', '.join(PRESET_NAMES)}")
    return preset


def check_choice(name: str, value: Any, allowed: Iterable[Any]) -> Any:
    allowed = tuple(allowed)
    if value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {', '.join(map(repr, allowed))}")
    return value


def check_int(name: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}={value!r} must be an integer{_range_text(lo, hi)}")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise ValueError(f"{name}={value!r} is out of range; allowed: integer{_range_text(lo, hi)}")
    return value


def check_float(
    name: str,
    value: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a number{_range_text(lo, hi, lo_open, hi_open)}") from None
    if isinstance(value, (bool, np.bool_)) or not math.isfinite(f):
        raise ValueError(f"{name}={value!r} must be a finite number{_range_text(lo, hi, lo_open, hi_open)}")
    bad_lo = lo is not None and (f <= lo if lo_open else f < lo)
    bad_hi = hi is not None and (f >= hi if hi_open else f > hi)
    if bad_lo or bad_hi:
        raise ValueError(f"{name}={value!r} is out of range; allowed: a number{_range_text(lo, hi, lo_open, hi_open)}")
    return f


def check_prob(name: str, value: Any) -> float:
    return check_float(name, value, 0.0, 1.0)


def _range_text(lo, hi, lo_open: bool = False, hi_open: bool = False) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" {'>' if lo_open else '>='} {lo}"
    if lo is None:
        return f" {'<' if hi_open else '<='} {hi}"
    return f" in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"


def from_preset(cls: type[T], table: Mapping[str, Mapping[str, Any]], preset: str, overrides: Mapping[str, Any]) -> T:
    """Build ``cls`` from ``table[preset]`` with ``overrides`` applied; unknown fields are errors."""
    check_preset(preset)
    fields = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} field(s) {unknown}; allowed: {', '.join(sorted(fields))}")
    values = dict(table[preset])
    values.update(overrides)
    return cls(**values)


def _jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"__type__": type(obj).__name__, **{k: _jsonable(v) for k, v in dataclasses.asdict(obj).items()}}
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in sorted(obj.items())}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float):
        return repr(obj)
    return obj


def config_key(*parts: Any, length: int = 16) -> str:
    """A stable hex key for cache entries from configurations, seeds and version strings."""
    text = json.dumps([_jsonable(p) for p in parts], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:length]
