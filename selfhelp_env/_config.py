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
import numbers
import os
import shutil
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from selfhelp_env.cache import default_cache_dir

PRESET_NAMES = ("paper", "small", "tiny", "city")

#: Field metadata of a config field added after cache entries were keyed on its dataclass: while the
#: field holds its default, :func:`config_key` leaves it out, so existing entries keep their keys
#: (``dataclasses.field(default=1, metadata={KEY_OMITS_DEFAULT: True})``).
KEY_OMITS_DEFAULT = "key_omits_default"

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


def _number(name: str, value: Any, what: str) -> Any:
    """``value`` as a plain Python number if it is a real number (Python or numpy scalar, or a
    0-d numeric array), else ``ValueError``. Strings and booleans are refused: a config must
    hold real numbers, and ``"0.7"`` or ``True`` in a numeric field is a mistake, not a value."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}={value!r} is a {type(value).__name__}, not a number; {what} is required")
    return value


def check_int(name: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an ``int`` in ``[lo, hi]``, or ``ValueError`` naming ``name``.

    Accepts Python and numpy integers (and 0-d integer arrays). Refuses booleans, strings and
    every float, even an integral one such as ``2.0``: an unconverted float stored in a config
    would change its cache key and fail later as an index."""
    value = _number(name, value, f"an integer{_range_text(lo, hi)}")
    if not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}={value!r} must be an integer{_range_text(lo, hi)}, not {type(value).__name__}")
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
    """``value`` as a finite ``float`` in the given range, or ``ValueError`` naming ``name``.

    Accepts Python and numpy integers and floats (and 0-d numeric arrays); refuses booleans,
    strings, NaN and infinities. Store the returned value (``object.__setattr__`` in a frozen
    dataclass) so that the config holds a real ``float``."""
    rng = _range_text(lo, hi, lo_open, hi_open)
    value = _number(name, value, f"a number{rng}")
    try:
        f = float(value)
    except OverflowError:  # an int too large for a float
        f = math.inf
    if not math.isfinite(f):
        raise ValueError(f"{name}={value!r} must be a finite number{rng}")
    bad_lo = lo is not None and (f <= lo if lo_open else f < lo)
    bad_hi = hi is not None and (f >= hi if hi_open else f > hi)
    if bad_lo or bad_hi:
        raise ValueError(f"{name}={value!r} is out of range; allowed: a number{rng}")
    return f


def check_prob(name: str, value: Any) -> float:
    """``value`` as a ``float`` probability in [0, 1] (see :func:`check_float`)."""
    return check_float(name, value, 0.0, 1.0)


def set_checked(obj: Any, **values: Any) -> None:
    """Store checked values on a frozen dataclass from its ``__post_init__``:
    ``set_checked(self, n=check_int("n", self.n, 1), p=check_prob("p", self.p))``."""
    for name, value in values.items():
        object.__setattr__(obj, name, value)


# ----------------------------------------------------------------------------------------------
# locations: checked before any work, creating nothing (docs/INTERFACES.md, "Shared infrastructure")


def _nearest_existing(path: Path) -> Path:
    p = path
    while not os.path.lexists(p):
        if p.parent == p:
            break
        p = p.parent
    return p


def _probe_writable(directory: Path) -> str | None:
    """``None`` if a file can be created (and is then deleted) in ``directory``, else why not."""
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=".selfhelp-probe-")
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    try:
        os.unlink(tmp)
    except OSError:
        pass
    return None


#: Bytes the package may add to an output or cache folder's path: the longest relative name it
#: writes below it (a cache entry ``vision-vocabulary/<key>.npz``, a figure, a sweep's task record)
#: with its temporary's decoration (``.<name>.<pid>.<token>.tmp``)
DIR_RESERVE = 128
#: Bytes a file's temporary adds to its name (``.<name>.<pid>.<token>.tmp``)
TEMP_RESERVE = 32


def _shown_path(path: Any) -> str:
    text = repr(str(path))
    return text if len(text) <= 80 else f"{text[:60]}...' ({len(str(path)):,} characters)"


def _check_lengths(arg: str, path: Any, p: Path, reserve: int) -> None:
    """Refuse ``p`` if one of its names is longer than the file system allows (``PC_NAME_MAX``) or
    if its absolute path plus ``reserve`` bytes (what will be written below it) reaches
    ``PC_PATH_MAX``, both read for its nearest existing folder."""
    base = _nearest_existing(p)
    try:
        name_max, path_max = os.pathconf(base, "PC_NAME_MAX"), os.pathconf(base, "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    longest = max((os.fsencode(part) for part in p.parts), key=len, default=b"")
    if len(longest) > name_max:
        raise ValueError(f"{arg}={_shown_path(path)} has a name of {len(longest):,} bytes "
                         f"({os.fsdecode(longest[:30])!r}...); allowed: names of at most {name_max} bytes "
                         f"(PC_NAME_MAX of {str(base)!r})")
    full = len(os.fsencode(os.path.abspath(p)))
    if full + reserve >= path_max:
        raise ValueError(f"{arg}={_shown_path(path)} is {full:,} bytes long as an absolute path; allowed: at most "
                         f"{path_max - 1 - reserve:,} bytes (PC_PATH_MAX {path_max} of {str(base)!r}, less {reserve} "
                         f"for the names written below it)")


def _as_path(arg: str, path: Any, what: str) -> Path:
    if path is None or (isinstance(path, (str, os.PathLike)) and not os.fspath(path)):
        raise ValueError(f"{arg}={path!r} is empty; give a {what} to write")
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"{arg}={path!r} must be a {what} path, not {type(path).__name__}")
    return Path(path).expanduser()


def check_output_dir(arg: str, path: Any, reserve: int = DIR_RESERVE) -> Path:
    """A directory the command may create and write into, checked before any work.

    Refuses ``None`` or ``""``, a path that is an existing file (or lies under one), a path too
    long for its file system (a name over ``PC_NAME_MAX``, or an absolute path that with
    ``reserve`` more bytes, the names written below it, reaches ``PC_PATH_MAX``) and a place
    where no file can be created (read-only, permission denied, ``/proc``...). Writability is
    probed by creating and deleting a temporary file in ``path`` or its nearest existing
    ancestor, so nothing is left behind and no folder is created. Returns the path (expanded)."""
    p = _as_path(arg, path, "directory")
    _check_lengths(arg, path, p, reserve)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{arg}={str(path)!r} is an existing file, not a directory")
    base = _nearest_existing(p)
    if not base.is_dir():
        raise ValueError(f"{arg}={str(path)!r} cannot be created: {str(base)!r} is a file, not a directory")
    why = _probe_writable(base)
    if why is not None:
        where = "" if base == p else f" (nearest existing folder {str(base)!r})"
        raise ValueError(f"{arg}={str(path)!r} is not writable{where}: {why}")
    return p


def check_output_file(arg: str, path: Any, suffixes: Iterable[str] | None = None) -> Path:
    """A file the command may write, checked before any work like :func:`check_output_dir`
    (its folder must be creatable and writable; the file itself is not created). Refuses ``""``,
    an existing directory and, if ``suffixes`` is given (e.g. ``(".png", ".jpg")``), any other
    extension (case-insensitive)."""
    p = _as_path(arg, path, "file")
    if suffixes is not None:
        allowed = tuple(s.lower() for s in suffixes)
        if p.suffix.lower() not in allowed:
            has = f"extension {p.suffix!r}" if p.suffix else "no extension"
            raise ValueError(f"{arg}={str(path)!r} has {has}; allowed: {', '.join(allowed)}")
    if p.is_dir():
        raise ValueError(f"{arg}={str(path)!r} is an existing directory, not a file")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{arg}={str(path)!r} exists and is not writable")
    _check_lengths(arg, path, p, TEMP_RESERVE)
    try:
        check_output_dir("folder", p.parent, reserve=len(os.fsencode(p.name)) + TEMP_RESERVE)
    except ValueError as exc:
        raise ValueError(f"{arg}={str(path)!r}: {exc}") from None
    return p


def check_free_space(arg: str, path: Any, need: int) -> Path:
    """``path`` (a directory to be written, checked by :func:`check_output_dir` first) if the file
    system holding it has at least ``need`` bytes free, else ``ValueError`` naming ``arg``. The
    writability probe creates an empty file, which a full disk still allows; this is the check
    that sees a full disk (space used by others during the run is not foreseen)."""
    p = Path(path)
    base = _nearest_existing(p)
    try:
        free = shutil.disk_usage(base).free
    except OSError as exc:
        raise ValueError(f"{arg}={str(path)!r}: the free space of {str(base)!r} cannot be read: "
                         f"{exc.strerror or exc}") from None
    if free < need:
        raise ValueError(f"{arg}={str(path)!r} has {free / 2**20:.1f} MiB free on its file system; allowed: a "
                         f"folder with at least {need / 2**20:.0f} MiB free")
    return p


def check_cache_dir(arg: str, path: Any) -> Path:
    """The cache root a command will use (``None``: the default, see
    :func:`selfhelp_env.cache.default_cache_dir`), checked like :func:`check_output_dir`: a build
    writes there, so an unwritable cache is refused before any work."""
    if path is None:
        default = default_cache_dir()
        source = ("$SELFHELP_CACHE" if os.environ.get("SELFHELP_CACHE")
                  else "$XDG_CACHE_HOME/selfhelp-env" if os.environ.get("XDG_CACHE_HOME") else "~/.cache/selfhelp-env")
        try:
            return check_output_dir(source, default)
        except ValueError as exc:
            raise ValueError(f"{arg} is not given and its default, {exc}; allowed: give {arg} a writable folder, "
                             f"or set $SELFHELP_CACHE to one") from None
    return check_output_dir(arg, path)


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
        omitted = {f.name for f in dataclasses.fields(obj)
                   if f.metadata.get(KEY_OMITS_DEFAULT) and getattr(obj, f.name) == f.default}
        return {"__type__": type(obj).__name__,
                **{k: _jsonable(v) for k, v in dataclasses.asdict(obj).items() if k not in omitted}}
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
