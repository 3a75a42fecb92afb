"""The one pool loader of the environments: process-wide caches of loaded scenario arrays.

v0's and v1's backends (:mod:`.legacy._backend`: ``get_backend``, ``get_pool``, ``folder_backend``) and
v2's and v3's journeys (:mod:`._journeys`: ``load_journeys``, ``synthetic_journey``) keep what
they load in a :class:`ProcessCache` each: a dict keyed by what identifies the arrays (each
module's own keys) behind a lock, so every env of a process shares one copy and spawned
vector-env workers load their own (from the disk cache) instead of receiving it by pickle. This
module imports nothing heavy (the journey env loads no scenario machinery at import).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)
S = TypeVar("S", bound=Hashable)
V = TypeVar("V")


def cache_root(cache_dir: str | os.PathLike[str] | None) -> str:
    """The artefact cache's root folder (``$SELFHELP_CACHE``, ...) as a string (part of the keys)."""
    from selfhelp_env.cache import as_cache

    return str(as_cache(cache_dir).root)


class ProcessCache(Generic[K, V]):
    """Loaded objects of this process by key (``items``, a plain dict: tests may patch entries)."""

    def __init__(self) -> None:
        self.items: dict[K, V] = {}
        self.lock = threading.Lock()

    def get(self, key: K) -> V | None:
        with self.lock:
            return self.items.get(key)

    def keep(self, key: K, value: V) -> V:
        """``value`` stored under ``key`` unless another thread stored one first (that one is returned)."""
        with self.lock:
            return self.items.setdefault(key, value)

    def get_or_make(self, key: K, make: Callable[[], V], exclusive: bool = False) -> V:
        """The object under ``key``, made by ``make()`` on first use. ``exclusive``: make it while
        holding the lock (one build at a time); else make it outside and keep the first stored."""
        if exclusive:
            with self.lock:
                hit = self.items.get(key)
                if hit is None:
                    hit = self.items[key] = make()
                return hit
        hit = self.get(key)
        return self.keep(key, make()) if hit is None else hit

    def load(self, keys: Mapping[S, K], make_missing: Callable[[Sequence[S]], Mapping[S, V]]) -> dict[S, V]:
        """``{name: object}`` for every ``name -> key`` of ``keys``, in their order: the cached ones,
        and the others made together by ``make_missing(names)`` (one call, outside the lock) and kept."""
        with self.lock:
            out: dict[S, V | None] = {s: self.items.get(k) for s, k in keys.items()}
        missing = [s for s, v in out.items() if v is None]
        if missing:
            made = make_missing(missing)
            with self.lock:
                for s in missing:
                    out[s] = self.items.setdefault(keys[s], made[s])
        return {s: v for s, v in out.items() if v is not None}  # every name has its object now

    def clear(self) -> None:
        with self.lock:
            self.items.clear()
