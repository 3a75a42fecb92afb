"""On-disk cache of expensive artefacts (rendered images, descriptors, vocabularies, topic
models, trees, likelihood matrices).

An entry is a set of named numpy arrays plus a small JSON ``meta`` dict, stored under
``<root>/<kind>/<key>.npz`` with a ``<key>.json`` manifest written *last* (atomically) that
records the SHA-256 of the array file. An entry without a manifest, with a hash mismatch or
that fails to load is treated as absent: it is logged, removed and rebuilt, never half-read.

The root is, in order: the ``root`` argument, ``$SELFHELP_CACHE``, ``$XDG_CACHE_HOME/selfhelp-env``,
``~/.cache/selfhelp-env``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

log = logging.getLogger(__name__)

ArrayDict = dict[str, np.ndarray]


def default_cache_dir() -> Path:
    env = os.environ.get("SELFHELP_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "selfhelp-env"


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 22), b""):
            h.update(block)
    return h.hexdigest()


class Cache:
    """A directory of verified artefacts. ``Cache(None)`` uses :func:`default_cache_dir`.

    ``enabled=False`` gives a cache that never stores or finds anything (everything is rebuilt).
    """

    def __init__(self, root: str | os.PathLike | None = None, enabled: bool = True) -> None:
        self.root = Path(root).expanduser() if root is not None else default_cache_dir()
        self.enabled = bool(enabled)

    def __repr__(self) -> str:
        return f"Cache({str(self.root)!r}, enabled={self.enabled})"

    def _paths(self, kind: str, key: str) -> tuple[Path, Path]:
        if not kind or "/" in kind or not key or "/" in key:
            raise ValueError(f"cache kind={kind!r} and key={key!r} must be non-empty names without '/'")
        d = self.root / kind
        return d / f"{key}.npz", d / f"{key}.json"

    def contains(self, kind: str, key: str) -> bool:
        return self.enabled and self._paths(kind, key)[1].exists()

    def load(self, kind: str, key: str) -> tuple[ArrayDict, dict[str, Any]] | None:
        """The arrays and meta of a verified entry, or ``None`` (absent, partial or corrupt)."""
        if not self.enabled:
            return None
        data_path, manifest_path = self._paths(kind, key)
        if not manifest_path.exists():
            if data_path.exists():
                log.warning("cache entry %s/%s has no manifest (partial write); rebuilding", kind, key)
                self.remove(kind, key)
            return None
        try:
            manifest = json.loads(manifest_path.read_text())
            if _sha256(data_path) != manifest["sha256"]:
                raise ValueError("checksum mismatch")
            with np.load(data_path, allow_pickle=False) as npz:
                arrays = {name: npz[name] for name in npz.files}
        except Exception as exc:  # corrupt entry of any kind: rebuild
            log.warning("cache entry %s/%s is corrupt (%s); rebuilding", kind, key, exc)
            self.remove(kind, key)
            return None
        log.debug("cache hit %s/%s", kind, key)
        return arrays, manifest.get("meta", {})

    def save(self, kind: str, key: str, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None) -> None:
        """Store an entry atomically: array file first, manifest (the commit marker) last."""
        if not self.enabled:
            return
        data_path, manifest_path = self._paths(kind, key)
        data_path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=data_path.parent, prefix=f".{key}.", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})
            digest = _sha256(Path(tmp))
            os.replace(tmp, data_path)
            manifest = json.dumps({"sha256": digest, "meta": dict(meta or {})}, sort_keys=True, default=str)
            fd2, tmp2 = tempfile.mkstemp(dir=data_path.parent, prefix=f".{key}.", suffix=".json")
            with os.fdopen(fd2, "w") as f:
                f.write(manifest)
            os.replace(tmp2, manifest_path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        log.debug("cache store %s/%s", kind, key)

    def remove(self, kind: str, key: str) -> None:
        for p in self._paths(kind, key):
            p.unlink(missing_ok=True)

    def get_or_build(
        self,
        kind: str,
        key: str,
        build: Callable[[], tuple[Mapping[str, np.ndarray], Mapping[str, Any]]],
    ) -> tuple[ArrayDict, dict[str, Any]]:
        """Load ``kind/key`` or call ``build() -> (arrays, meta)``, store and return its result."""
        hit = self.load(kind, key)
        if hit is not None:
            return hit
        arrays, meta = build()
        arrays = {k: np.asarray(v) for k, v in arrays.items()}
        self.save(kind, key, arrays, meta)
        return arrays, dict(meta)


def as_cache(cache: "Cache | str | os.PathLike | None") -> Cache:
    """Accept a :class:`Cache`, a directory path or ``None`` (the default directory)."""
    return cache if isinstance(cache, Cache) else Cache(cache)
