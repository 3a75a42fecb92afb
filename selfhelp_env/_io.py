"""Atomic writes of the package's files (results, reports, figures, task records, models' metadata).

A file is written to a temporary name in its own folder, flushed to disk (``fsync``) and renamed
over the target, so a reader sees the old file or the new one, never a part; a writer killed
half-way leaves only its temporary (``.<name>.<pid>.<token>.tmp``). A write that fails (a full
disk, no permission) removes its temporary and raises an ``OSError`` whose ``filename`` is the
target, so its one-line message names the file. JSON is strict: NaN and infinities are refused
(``allow_nan=False``) with an error naming the file, so no non-standard ``NaN`` token reaches a
result file. Figures are drawn into memory and then written the same way
(:func:`save_figure`), so a failed write leaves no empty or truncated image. The cache's entries
have their own commit protocol (:mod:`selfhelp_env.cache`).
"""

from __future__ import annotations

import io
import json
import os
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import Any


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (its folder is created if missing); returns the path.
    An ``OSError`` names ``path`` and leaves neither a temporary nor a partial file behind."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
    return path


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, as :func:`write_bytes_atomic`; returns the path."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def save_figure(fig: Any, path: str | os.PathLike, **savefig_kwargs: Any) -> Path:
    """Draw a matplotlib figure into memory (``fig.savefig``, the format from ``path``'s extension)
    and write it atomically (:func:`write_bytes_atomic`); returns the path."""
    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip(".").lower() or "png", **savefig_kwargs)
    return write_bytes_atomic(path, buf.getvalue())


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
