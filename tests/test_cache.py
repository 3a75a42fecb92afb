"""selfhelp_env.cache: permissions follow the umask, the manifest's meta is covered by its checksum,
and a full cache is warned about once while the work goes on in memory with the same results."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

# ----------------------------------------------------------------------------------------------
# shared caches: permissions follow the umask; the manifest's meta is covered by its checksum


@pytest.mark.parametrize("mmap", [False, True], ids=["npz", "npy"])
def test_cache_files_follow_the_umask(cache_dir, mmap):
    from selfhelp_env.cache import Cache

    old = os.umask(0o022)
    try:
        Cache(cache_dir).save("kind", "entry", {"a": np.arange(3)}, {"n": 1}, mmap=mmap)
    finally:
        os.umask(old)
    modes = {str(p.relative_to(cache_dir)): p.stat().st_mode & 0o777 for p in cache_dir.rglob("*")}
    assert modes and all(m == (0o755 if (cache_dir / p).is_dir() else 0o644) for p, m in modes.items()), modes


def test_cache_meta_is_covered_by_the_manifest_checksum(cache_dir, caplog):
    from selfhelp_env.cache import Cache

    cache = Cache(cache_dir)
    cache.save("kind", "entry", {"a": np.arange(3)}, {"n_images": 80, "labels": ("a", "b")})
    assert cache.load("kind", "entry")[1] == {"n_images": 80, "labels": ["a", "b"]}
    manifest = cache_dir / "kind" / "entry.json"
    record = json.loads(manifest.read_text())
    record["meta"]["n_images"] = 81  # still valid JSON, and the data file is intact
    manifest.write_text(json.dumps(record))
    with caplog.at_level("WARNING"):
        assert cache.load("kind", "entry") is None
    assert "checksum" in caplog.text and not manifest.exists()  # removed, to be rebuilt


def test_cache_manifest_without_a_checksum_still_loads(cache_dir):
    """Manifests written before the checksum existed load as they are (their data is verified)."""
    from selfhelp_env.cache import Cache

    cache = Cache(cache_dir)
    for mmap in (False, True):
        cache.save("kind", f"e{mmap:d}", {"a": np.arange(4)}, {"k": 2}, mmap=mmap)
        manifest = cache_dir / "kind" / f"e{mmap:d}.json"
        record = json.loads(manifest.read_text())
        del record["checksum"]
        manifest.write_text(json.dumps(record, sort_keys=True))
        arrays, meta = cache.load("kind", f"e{mmap:d}", mmap=mmap)
        assert meta == {"k": 2} and np.array_equal(arrays["a"], np.arange(4))
        record["extra"] = 1  # a flipped key name is not a legacy manifest
        manifest.write_text(json.dumps(record, sort_keys=True))
        assert cache.load("kind", f"e{mmap:d}", mmap=mmap) is None


# ----------------------------------------------------------------------------------------------
# a full cache: warned once per process, the work goes on in memory, the results are the same

_FULL_CACHE_CHILD = textwrap.dedent(
    r"""
    import hashlib, json, logging, resource, sys
    import numpy as np
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    limit = int(sys.argv[2])
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))  # every later write past it is a short write
    from selfhelp_env.cache import Cache
    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.repository import build_repository

    cache = Cache(sys.argv[1])
    repo = build_repository(ScenarioConfig.from_preset("tiny"), cache, workers=2)
    parts = {"vocabulary": repo.vocabulary.to_arrays()[0], "bags": repo.bags.to_arrays()[0],
             "lda": repo.lda.to_arrays()[0], "tree": repo.tree.to_arrays()[0], "labels": repo.labels}
    print("DIGESTS" + json.dumps({k: {n: hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()
                                      for n, a in sorted(v.items())} for k, v in parts.items()}))
    print("WRITABLE", cache.writable)
    """
)


def _repository_digests(repo) -> dict:
    import hashlib

    parts = {"vocabulary": repo.vocabulary.to_arrays()[0], "bags": repo.bags.to_arrays()[0],
             "lda": repo.lda.to_arrays()[0], "tree": repo.tree.to_arrays()[0], "labels": repo.labels}
    return {k: {n: hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest() for n, a in sorted(v.items())}
            for k, v in parts.items()}


@pytest.mark.tiny_scenario
def test_a_full_cache_warns_once_and_builds_the_same_repository_in_memory(request, tiny_cache, tmp_path):
    import shutil

    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.repository import load_repository

    request.getfixturevalue("tiny_scenario")  # the tiny repository is in tiny_cache
    reference = load_repository(ScenarioConfig.from_preset("tiny"), tiny_cache)
    assert reference is not None
    cache = tmp_path / "cache"
    for kind in ("world", "textures", "vision-features"):  # the renders and features fit; then the disk is full
        shutil.copytree(tiny_cache / kind, cache / kind, ignore=shutil.ignore_patterns(".*"))
    before = sorted(str(p.relative_to(cache)) for p in cache.rglob("*") if not p.is_dir())
    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    proc = subprocess.run([sys.executable, "-c", _FULL_CACHE_CHILD, str(cache), "512"], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = next(x for x in proc.stdout.splitlines() if x.startswith("DIGESTS"))
    assert json.loads(line[len("DIGESTS"):]) == _repository_digests(reference)  # the same results
    assert "WRITABLE False" in proc.stdout
    warnings = [x for x in proc.stderr.splitlines() if x.startswith("WARNING")]
    assert len([x for x in warnings if " is full " in x]) == 1 and len(warnings) == 1, warnings  # warned once
    assert "Traceback" not in proc.stderr
    assert sorted(str(p.relative_to(cache)) for p in cache.rglob("*") if not p.is_dir()) == before  # nothing half written
