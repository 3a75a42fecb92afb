"""Atomic writes of the package's text and JSON files (results, reports, task records, models' metadata).

A file is written to a temporary name in its own folder, flushed to disk (``fsync``) and renamed
over the target, so a reader sees the old file or the new one, never a part; a writer killed
half-way leaves only its temporary (``.<name>.<pid>.<token>.tmp``). JSON is strict: NaN and
infinities are refused (``allow_nan=False``) with an error naming the file, so no non-standard
``NaN`` token reaches a result file. The cache's entries have their own commit protocol
(:mod:`selfhelp_env.cache`).
"""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path
from typing import Any, Callable


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (its folder is created if missing); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "x") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_json_atomic(
    path: str | os.PathLike,
    obj: Any,
    *,
    indent: int | None = 2,
    sort_keys: bool = False,
    default: Callable[[Any], Any] | None = None,
    end: str = "\n",
) -> Path:
    """Write ``obj`` as JSON (``json.dumps(obj, indent=..., sort_keys=..., default=...)`` then
    ``end``) to ``path`` atomically; returns the path.

    Raises ``ValueError`` naming ``path`` when ``obj`` holds a NaN or an infinity (nothing is
    written); ``default`` converts objects JSON does not know, as in :func:`json.dumps`."""
    try:
        text = json.dumps(obj, indent=indent, sort_keys=sort_keys, default=default, allow_nan=False)
    except ValueError as exc:
        if "Out of range float" not in str(exc):
            raise
        raise ValueError(f"{os.fspath(path)}: not written: the data hold a NaN or an infinity, which JSON "
                         "does not allow") from None
    return write_text_atomic(path, text + end)
