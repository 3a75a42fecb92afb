"""On-disk cache of expensive artefacts (rendered images, descriptors, vocabularies, topic
models, trees, likelihood matrices, scenario pools).

An entry is a set of named numpy arrays plus a small JSON ``meta`` dict, stored under
``<root>/<kind>/`` in one of two layouts:

- ``<key>.npz`` (the default): one uncompressed npz archive;
- ``<key>.<version>.d/<name>.npy`` (``save(..., mmap=True)``): one ``.npy`` file per array, which
  ``load(..., mmap=True)`` opens memory-mapped (read-only, shared between processes). The folder
  is named by a checksum of its content, so rewriting an entry never removes files a reader is
  using (a same-content rewrite keeps the folder; a new content gets a new folder, and the
  manifest names the one that counts).

Either way a ``<key>.json`` manifest, written *last* and atomically, records the SHA-256 of every
data file and the entry's ``meta``, and a SHA-256 of itself (``checksum``); it is the commit
marker. Data files are byte-reproducible (the archive members carry a fixed date), so equal arrays
give equal data checksums, and :meth:`Cache.digests` compares two caches' contents. A manifest
written before manifests had a ``checksum`` still loads (its data files are
verified, its ``meta`` is not). Files and folders are created with the permissions the umask
allows (``0o666`` / ``0o777`` less the umask), so a cache shared by a group can be read by it.
What the cache guarantees:

- **Detection.** An entry without a manifest, with a checksum mismatch or that fails to load is
  treated as absent: it is logged, removed and rebuilt, never half-read. (Data without a manifest
  that is younger than ``IN_FLIGHT_SECONDS`` may be another process's write in flight: it is
  treated as absent but not removed.)
- **Atomic writes, concurrent builders.** Data is written to temporary names and renamed into
  place before the manifest; two processes building the same entry both succeed and the last
  rename wins (builds are deterministic, and the checksums are verified on every load, so a mixed
  entry is detected, not used); a reader that finds the entry replaced while it read it reads it
  again. A process verifies an unchanged ``.npy`` file (same inode, size
  and mtime) once.
- **Read-only, full or blocked caches.** If the cache cannot be written (read-only file system,
  no permission, a full disk or quota, a file-size limit; a short write, whose ``OSError`` carries
  no errno, counts as full), it warns once and works in memory: each entry built from then on is
  kept in this ``Cache`` object's memory and found there by later loads (so a step that stores an
  entry and a later one that loads it still meet, and results are identical), not stored on disk;
  a corrupt entry it cannot remove stays on disk (and is rebuilt again next time). Other
  processes do not see the entries held in memory: code that hands work to spawned workers
  through the cache runs that work in-process once ``Cache.writable`` is false.
  A directory where an entry file should be is not deleted (the cache deletes only what it
  wrote): that entry is rebuilt in memory, with a warning. ``Cache.writable`` tells which case
  applies. (The CLI refuses an unwritable ``--cache-dir`` up front, ``_config.check_cache_dir``.)
- **Leaked temporaries.** A run killed mid-write leaves ``.<key>.<host>-<pid>.<random>.<ext>``
  temporaries. The first use of a kind directory in a process removes those that are
  stale: written on this host by a process that is no longer running, or (any host, and legacy
  names without a pid) not modified for ``STALE_SECONDS`` (1 hour). A live writer's temporary is
  never removed: its pid is running, and an in-flight write is younger than an hour.

The root is, in order: the ``root`` argument, ``$SELFHELP_CACHE``, ``$XDG_CACHE_HOME/selfhelp-env``,
``~/.cache/selfhelp-env``.
"""

from __future__ import annotations

import errno
import hashlib
import json
import logging
import os
import re
import shutil
import socket
import tempfile
import time
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)

ArrayDict = dict[str, np.ndarray]

#: a temporary not modified for this long is stale whoever wrote it
STALE_SECONDS = 3600.0
#: entry data without a manifest younger than this may be a write in flight: not removed on load
IN_FLIGHT_SECONDS = 60.0

_HOST = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:6]
_TEMP_RE = re.compile(r"^\.(?P<key>.+?)\.(?:(?P<host>[0-9a-f]{6})-(?P<pid>\d+)\.)?[A-Za-z0-9_]+\.(?:npz|json|d)$")


def default_cache_dir() -> Path:
    env = os.environ.get("SELFHELP_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "selfhelp-env"


#: the keys of a manifest written before manifests carried their own ``checksum``
_LEGACY_MANIFEST_KEYS = {"sha256", "files", "dir", "meta"}


def _manifest_text(record: Mapping[str, Any]) -> str:
    """The canonical JSON of a manifest's content (what its ``checksum`` covers)."""
    return json.dumps(record, sort_keys=True, default=str)


def _parse_manifest(text: str) -> dict[str, Any]:
    """A manifest's content, verified against its ``checksum`` (``ValueError`` if it does not
    match); a legacy manifest without one is accepted as it is."""
    manifest = json.loads(text)
    if not isinstance(manifest, dict):
        raise ValueError("the manifest is not a JSON object")
    checksum = manifest.pop("checksum", None)
    if checksum is None:
        if not set(manifest) <= _LEGACY_MANIFEST_KEYS:
            raise ValueError(f"the manifest has no checksum and unknown keys {sorted(set(manifest) - _LEGACY_MANIFEST_KEYS)}")
    elif hashlib.sha256(_manifest_text(manifest).encode()).hexdigest() != checksum:
        raise ValueError("manifest checksum mismatch")
    return manifest


def _umask() -> int:
    """The process's umask (from ``/proc`` where it is shown, so it is read without being changed)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: the date of every member of an ``.npz`` entry (zip's earliest), so equal arrays give equal bytes
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def _write_npz(f, arrays: Mapping[str, np.ndarray]) -> None:
    """``numpy.savez`` (uncompressed, ``<name>.npy`` members) with a fixed member date."""
    with zipfile.ZipFile(f, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, value in arrays.items():
            with zf.open(zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE), "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=True)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 22), b""):
            h.update(block)
    return h.hexdigest()


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def _is_stale(path: Path, now: float) -> bool:
    m = _TEMP_RE.match(path.name)
    if m is None:
        return False
    try:
        age = now - path.lstat().st_mtime
    except FileNotFoundError:
        return False
    if age > STALE_SECONDS:
        return True
    return m["host"] == _HOST and m["pid"] is not None and int(m["pid"]) != os.getpid() and not _pid_alive(int(m["pid"]))


def _rm(path: Path, own_dir: bool = False) -> None:
    """Remove a file, or (``own_dir``) one of the cache's own ``.d`` directories; absent is fine.
    Any other directory raises ``IsADirectoryError``: the cache does not delete what it did not write."""
    if own_dir and path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.is_dir() and not path.is_symlink():
        raise IsADirectoryError(errno.EISDIR, "a directory where a cache file should be", str(path))
    else:
        path.unlink(missing_ok=True)


#: errors that make the whole cache unwritable (rather than one entry blocked)
_CACHE_WIDE = {errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOSPC, errno.EDQUOT, errno.EFBIG, None}
#: the failures that mean no space (``None``: a short write, numpy's "N requested and M written")
_FULL = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, None}

# kind directories this process has swept for stale temporaries
_SWEPT: set[str] = set()

# (path, inode, size, mtime_ns) of .npy files whose checksum this process has verified
_verified: set[tuple[str, int, int, int]] = set()


def _check_file(path: Path, digest: str) -> None:
    st = path.stat()
    stamp = (str(path), st.st_ino, st.st_size, st.st_mtime_ns)
    if stamp in _verified:
        return
    if _sha256(path) != digest:
        raise ValueError(f"checksum mismatch in {path.name}")
    _verified.add(stamp)


def _holds(folder: Path, files: Mapping[str, str]) -> bool:
    """Whether ``folder`` holds exactly ``files`` (name -> sha256 of ``<name>.npy``), intact."""
    try:
        if sorted(p.name for p in folder.iterdir()) != sorted(f"{n}.npy" for n in files):
            return False
        return all(_sha256(folder / f"{n}.npy") == d for n, d in files.items())
    except OSError:
        return False


class Cache:
    """A directory of verified artefacts. ``Cache(None)`` uses :func:`default_cache_dir`.

    ``enabled=False`` gives a cache that never stores or finds anything (everything is rebuilt).
    """

    def __init__(self, root: str | os.PathLike[str] | None = None, enabled: bool = True) -> None:
        self.root = Path(root).expanduser() if root is not None else default_cache_dir()
        self.enabled = bool(enabled)
        self._write_error: str | None = None  # set after the first failed store: work in memory
        self._memory: dict[tuple[str, str], tuple[ArrayDict, dict[str, Any]]] = {}  # entries held meanwhile

    def __repr__(self) -> str:
        return f"Cache({str(self.root)!r}, enabled={self.enabled})"

    @property
    def writable(self) -> bool:
        """False once a store or removal has failed (read-only, full or blocked cache)."""
        return self._write_error is None

    @property
    def write_error(self) -> str | None:
        """The failure that turned stores off (``None`` while the cache is writable)."""
        return self._write_error

    def _paths(self, kind: str, key: str) -> tuple[Path, Path]:
        """``(<key>.npz, <key>.json)`` of an entry; its ``.npy`` folders are :meth:`_dirs`."""
        if not kind or "/" in kind or kind.startswith(".") or not key or "/" in key or key.startswith("."):
            raise ValueError(f"cache kind={kind!r} and key={key!r} must be non-empty names without '/' or a leading '.'")
        d = self.root / kind
        return d / f"{key}.npz", d / f"{key}.json"

    def _dirs(self, kind: str, key: str) -> list[Path]:
        """The entry's ``.npy`` folders on disk: ``<key>.<version>.d`` (and a legacy ``<key>.d``)."""
        d = self.root / kind
        pattern = re.compile(re.escape(key) + r"(\.[0-9a-f]{16})?\.d")
        try:
            return [p for p in d.iterdir() if pattern.fullmatch(p.name)]
        except OSError:
            return []

    def _sweep(self, kind: str) -> None:
        """Remove stale temporaries of ``kind`` (once per process, cache root and kind)."""
        d = self.root / kind
        if str(d) in _SWEPT:
            return
        _SWEPT.add(str(d))
        try:
            names = [p for p in d.iterdir() if p.name.startswith(".")]
        except OSError:
            return
        now = time.time()
        for p in names:
            if _is_stale(p, now):
                try:
                    _rm(p, own_dir=True)
                    log.info("removed stale cache temporary %s", p)
                except OSError as exc:
                    log.debug("cannot remove stale cache temporary %s: %s", p, exc)

    def _blocked(self, what: str, exc: OSError) -> None:
        """A store or removal failed: warn; a cache-wide cause (read-only, no permission, full)
        turns further stores off for this object, a blocked entry affects that entry only."""
        text = f"{type(exc).__name__}: {exc}"
        if exc.errno not in _CACHE_WIDE:
            log.warning("cache %s: %s failed (%s); working in memory for this entry", self.root, what, text)
        elif self._write_error is None:
            self._write_error = text
            state = "full" if exc.errno in _FULL else "read-only"
            log.warning("cache %s is %s (%s while %s); working in memory: what is built from now on is held in "
                        "memory, not stored",
                        self.root, state, text, what)
        else:
            log.debug("cache %s: %s failed (%s)", self.root, what, text)

    def contains(self, kind: str, key: str) -> bool:
        return self.enabled and ((kind, key) in self._memory or self._paths(kind, key)[1].is_file())

    def load(self, kind: str, key: str, *, mmap: bool = False) -> tuple[ArrayDict, dict[str, Any]] | None:
        """The arrays and meta of a verified entry, or ``None`` (absent, partial or corrupt).

        ``mmap=True`` opens the arrays of an entry saved with ``mmap=True`` memory-mapped and
        read-only; an ``.npz`` entry is loaded into memory either way."""
        if not self.enabled:
            return None
        held = self._memory.get((kind, key))
        if held is not None:
            return dict(held[0]), dict(held[1])
        self._sweep(kind)
        npz_path, manifest_path = self._paths(kind, key)
        for attempt in range(2):
            try:
                stamp = manifest_path.lstat().st_ino
            except FileNotFoundError:
                self._drop_orphan(kind, key)
                return None
            try:
                manifest = _parse_manifest(manifest_path.read_text())
                arrays = self._read(manifest, npz_path, key, mmap)
                break
            except Exception as exc:  # corrupt entry of any kind: rebuild
                try:
                    replaced = manifest_path.lstat().st_ino != stamp
                except FileNotFoundError:
                    return None  # removed meanwhile (by a concurrent loader or writer)
                if replaced and attempt == 0:
                    continue  # a concurrent writer replaced the entry while we read it: read again
                log.warning("cache entry %s/%s is corrupt (%s: %s); rebuilding", kind, key, type(exc).__name__, exc)
                self.remove(kind, key)
                return None
        log.debug("cache hit %s/%s", kind, key)
        return arrays, manifest.get("meta", {})

    @staticmethod
    def _read(manifest: Mapping[str, Any], npz_path: Path, key: str, mmap: bool) -> ArrayDict:
        if "files" in manifest:  # one .npy per array, in the folder the manifest names
            folder = npz_path.parent / manifest.get("dir", f"{key}.d")
            arrays = {}
            for name, digest in manifest["files"].items():
                path = folder / f"{name}.npy"
                _check_file(path, digest)
                arrays[name] = np.load(path, mmap_mode="r" if mmap else None, allow_pickle=False)
            return arrays
        if _sha256(npz_path) != manifest["sha256"]:
            raise ValueError("checksum mismatch")
        with np.load(npz_path, allow_pickle=False) as npz:
            return {name: npz[name] for name in npz.files}

    def _drop_orphan(self, kind: str, key: str) -> None:
        """Data without a manifest: a write that died before its commit marker (removed), or one
        in flight in another process (left alone while younger than ``IN_FLIGHT_SECONDS``)."""
        now = time.time()
        for p in [self._paths(kind, key)[0], *self._dirs(kind, key)]:
            try:
                age = now - p.lstat().st_mtime
            except FileNotFoundError:
                continue
            if age < IN_FLIGHT_SECONDS:
                log.debug("cache entry %s/%s has no manifest yet (a write in flight?)", kind, key)
                return
            log.warning("cache entry %s/%s has no manifest (partial write); rebuilding", kind, key)
            self.remove(kind, key)
            return

    def save(
        self,
        kind: str,
        key: str,
        arrays: Mapping[str, np.ndarray],
        meta: Mapping[str, Any] | None = None,
        *,
        mmap: bool = False,
    ) -> bool:
        """Store an entry atomically: data first, manifest (the commit marker) last.

        ``mmap=True`` stores one uncompressed ``.npy`` per array, in a folder named by the
        content's checksum (``<key>.<version>.d``), so that ``load(..., mmap=True)`` can
        memory-map them and a rewrite never removes files a reader is using. Returns whether the
        entry was stored: ``False`` for a disabled cache or when the cache cannot be written
        (warned once; see the module docstring)."""
        if not self.enabled:
            return False
        npz_path, manifest_path = self._paths(kind, key)
        if mmap:
            bad = [n for n in arrays if not isinstance(n, str) or not n or "/" in n or n.startswith(".")]
            if bad:
                raise ValueError(f"array names {bad!r} cannot be file names; use non-empty names without '/'")
        if self._write_error is not None:
            log.debug("cache %s not writable; %s/%s held in memory", self.root, kind, key)
            self._hold(kind, key, arrays, meta)
            return False
        self._sweep(kind)
        prefix = f".{key}.{_HOST}-{os.getpid()}."
        umask = _umask()
        tmp: Path | None = None
        keep: Path | None = None
        placed: Path | None = None  # data renamed into place before its manifest
        try:
            npz_path.parent.mkdir(parents=True, exist_ok=True)
            if mmap:
                tmp = Path(tempfile.mkdtemp(dir=npz_path.parent, prefix=prefix, suffix=".d"))
                os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0o700
                files = {}
                for name, value in arrays.items():
                    path = tmp / f"{name}.npy"
                    np.save(path, np.asarray(value), allow_pickle=False)
                    files[name] = _sha256(path)
                version = hashlib.sha256(json.dumps(sorted(files.items())).encode()).hexdigest()[:16]
                keep = npz_path.parent / f"{key}.{version}.d"
                if not _holds(keep, files):  # (identical content already there: keep it)
                    if os.path.lexists(keep):  # a damaged copy: move it aside, then drop it
                        trash = Path(tempfile.mkdtemp(dir=npz_path.parent, prefix=prefix, suffix=".d"))
                        os.replace(keep, trash / "damaged")
                        shutil.rmtree(trash, ignore_errors=True)
                    try:
                        os.replace(tmp, keep)
                        tmp = None
                    except OSError as exc:
                        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                            raise
                        log.debug("cache %s/%s: a concurrent writer stored the same content first", kind, key)
                if tmp is not None:  # not needed: the same content is stored already
                    shutil.rmtree(tmp, ignore_errors=True)
                    tmp = None
                record: dict[str, Any] = {"files": files, "dir": keep.name}
            else:
                fd, name = tempfile.mkstemp(dir=npz_path.parent, prefix=prefix, suffix=".npz")
                tmp = Path(name)
                os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes it 0o600
                with os.fdopen(fd, "wb") as f:
                    _write_npz(f, {k: np.asarray(v) for k, v in arrays.items()})
                digest = _sha256(tmp)
                os.replace(tmp, npz_path)
                tmp, placed = None, npz_path
                record = {"sha256": digest}
            record["meta"] = dict(meta or {})
            record = json.loads(_manifest_text(record))  # as a reader will see it (tuples as lists, ...)
            checksum = hashlib.sha256(_manifest_text(record).encode()).hexdigest()
            text = _manifest_text({**record, "checksum": checksum})
            fd2, name2 = tempfile.mkstemp(dir=npz_path.parent, prefix=prefix, suffix=".json")
            tmp = Path(name2)
            os.fchmod(fd2, 0o666 & ~umask)
            with os.fdopen(fd2, "w") as f:
                f.write(text)
            os.replace(tmp, manifest_path)
            tmp = None
            # the other layout's data and older versions are no longer referenced
            if mmap:
                npz_path.unlink(missing_ok=True)
            for old in self._dirs(kind, key):
                if old != keep:
                    shutil.rmtree(old, ignore_errors=True)
        except OSError as exc:
            if placed is not None and not os.path.lexists(manifest_path):  # no manifest will name it
                try:
                    placed.unlink()
                except OSError:
                    pass
            self._blocked(f"storing {kind}/{key}", exc)
            if self._write_error is not None:
                self._hold(kind, key, arrays, meta)
            return False
        finally:
            if tmp is not None and os.path.lexists(tmp):
                try:
                    _rm(tmp, own_dir=True)
                except OSError:
                    pass
        log.debug("cache store %s/%s", kind, key)
        return True

    def _hold(self, kind: str, key: str, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None) -> None:
        """Keep an entry that could not be stored in memory, as a reader would load it."""
        record = json.loads(_manifest_text({"meta": dict(meta or {})}))["meta"]
        self._memory[(kind, key)] = ({k: np.asarray(v) for k, v in arrays.items()}, record)

    def digests(self) -> dict[str, str]:
        """``{"kind/key": data checksum}`` of every committed entry (its manifest verified): the
        SHA-256 of its ``.npz``, or of its arrays' checksums (mmap entries). Two caches with the
        same digests hold the same arrays; ``meta`` (which may hold timings) is not covered."""
        out: dict[str, str] = {}
        if not self.enabled or not self.root.is_dir():
            return out
        for manifest_path in sorted(self.root.glob("*/*.json")):
            try:
                manifest = _parse_manifest(manifest_path.read_text())
            except (OSError, ValueError) as exc:
                log.warning("cache manifest %s is unreadable (%s); left out of the digests", manifest_path, exc)
                continue
            files = manifest.get("files")
            digest = manifest.get("sha256") if files is None else \
                hashlib.sha256(json.dumps(sorted(files.items())).encode()).hexdigest()
            out[f"{manifest_path.parent.name}/{manifest_path.stem}"] = str(digest)
        return out

    def remove(self, kind: str, key: str) -> bool:
        """Remove an entry (both layouts); ``False`` (warned once) if it cannot be removed."""
        self._memory.pop((kind, key), None)
        try:
            npz_path, manifest_path = self._paths(kind, key)
            for p in (manifest_path, npz_path):
                if os.path.lexists(p):
                    _rm(p)
            for p in self._dirs(kind, key):
                _rm(p, own_dir=True)
        except OSError as exc:
            self._blocked(f"removing {kind}/{key}", exc)
            return False
        return True

    def get_or_build(
        self,
        kind: str,
        key: str,
        build: Callable[[], tuple[Mapping[str, np.ndarray], Mapping[str, Any]]],
        *,
        mmap: bool = False,
    ) -> tuple[ArrayDict, dict[str, Any]]:
        """Load ``kind/key`` or call ``build() -> (arrays, meta)``, store and return its result.

        With ``mmap=True`` the entry is stored as ``.npy`` files and a hit is memory-mapped; a
        fresh build returns the arrays it built, in memory."""
        hit = self.load(kind, key, mmap=mmap)
        if hit is not None:
            return hit
        arrays, meta = build()
        arrays = {k: np.asarray(v) for k, v in arrays.items()}
        self.save(kind, key, arrays, meta, mmap=mmap)
        return arrays, dict(meta)


def as_cache(cache: Cache | str | os.PathLike[str] | None) -> Cache:
    """Accept a :class:`Cache`, a directory path or ``None`` (the default directory)."""
    return cache if isinstance(cache, Cache) else Cache(cache)
