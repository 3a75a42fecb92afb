"""The sharded repository build of the journeys world: its shard plan, a build killed with kill -9
and resumed, and a build on a local Ray cluster (a head and a worker node), each ending with the
same cache entries, bit for bit, as the in-process build of the session's tiny repository."""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from selfhelp_env.cache import Cache
from selfhelp_env.scenario import ScenarioConfig
from selfhelp_env.scenario.repository import build_repository, shard_plan, shard_source
from selfhelp_env.world import WorldConfig, shard_key, shard_sizes

ROOT = str(Path(__file__).resolve().parents[1])
#: the kinds of cache entry a repository build writes
KINDS = {"world", "textures", "vision-features", "vision-vocabulary", "vision-bags", "lda", "chowliu", "repository"}


def _env(cache: Path) -> dict[str, str]:
    return {**os.environ, "SELFHELP_CACHE": str(cache), "MUJOCO_GL": "egl",
            "PYTHONPATH": os.pathsep.join([ROOT, *filter(None, [os.environ.get("PYTHONPATH")])])}


def _build_command(cache: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "selfhelp_env.cli", "build", "--preset", "tiny", "--repository-only",
            "--cache-dir", str(cache), *extra]


@pytest.fixture(scope="module")
def tiny_repository(tiny_cache):
    """The tiny repository built in this process into the session cache (``tiny_scenario`` builds
    the same entries; the lock is its lock): the reference every other build must equal."""
    from filelock import FileLock

    with FileLock(f"{tiny_cache}.lock"):
        build_repository(ScenarioConfig.from_preset("tiny"), tiny_cache)
    return tiny_cache


def _same_as_reference(cache: Path, reference: Path) -> None:
    """Every entry of ``cache`` is in ``reference`` with the same data checksum, and the build wrote
    every kind of entry."""
    built, ref = Cache(cache).digests(), Cache(reference).digests()
    assert {k.split("/")[0] for k in built} == KINDS, sorted(built)
    differ = sorted(k for k in built if ref.get(k) != built[k])
    assert not differ, differ


def test_shard_plan_covers_every_image_and_skips_stored_shards(tmp_path):
    for n, size in ((20_000, 250), (2_000, 250), (1_001, 250), (120, 60), (7, 8)):
        sizes = shard_sizes(WorldConfig.from_preset("tiny", n_urban=n, shard_size=size))
        assert sum(sizes) == n and max(sizes) <= size and max(sizes) - min(sizes) <= 1
        assert len(sizes) == -(-n // size) and list(sizes) == sorted(sizes, reverse=True)
    city = ScenarioConfig.from_preset("city")
    assert shard_sizes(city.world) == (250,) * 80 and city.world.n_citycentre >= 2474
    with pytest.raises(ValueError, match="layout='towns'"):  # the earlier worlds have no city
        WorldConfig.from_preset("city", layout="towns")
    assert len({shard_source(city.world, s) for s in range(80)}) == 80  # one name per shard
    cfg = ScenarioConfig.from_preset("tiny", n_urban=250)
    from selfhelp_env.vision.build import features_key

    cache = Cache(tmp_path)
    assert shard_plan(cfg, cache) == {"features": [0, 1, 2, 3, 4], "bags": [0, 1, 2, 3, 4]}
    for s in (1, 3):  # stored renders and features: those shards are done
        cache.save("world", shard_key(cfg.world, s), {"x": np.zeros(1)})
        cache.save("vision-features", features_key(cfg.vision, shard_source(cfg.world, s)), {"x": np.zeros(1)})
    cache.save("world", shard_key(cfg.world, 4), {"x": np.zeros(1)})  # a render without its features is not
    assert shard_plan(cfg, cache) == {"features": [0, 2, 4], "bags": [0, 1, 2, 3, 4]}


def test_a_build_killed_with_kill_9_resumes_to_the_same_entries(tmp_path, tiny_repository):
    cache = tmp_path / "cache"
    cfg = ScenarioConfig.from_preset("tiny")
    proc = subprocess.Popen(_build_command(cache, "--workers", "2"), env=_env(cache), cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:  # kill the build and its workers once the first shard's features are stored
        deadline = time.monotonic() + 180
        while not list((cache / "vision-features").glob("*.json")):
            assert proc.poll() is None, proc.communicate()[1][-2000:]
            assert time.monotonic() < deadline, "no shard finished in 180 s"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    left = shard_plan(cfg, cache)["features"]
    assert len(left) < len(shard_sizes(cfg.world))  # at least one shard finished before the kill
    assert not Cache(cache).contains("repository", "x") and not (cache / "repository").exists()
    timings: dict = {}
    build_repository(cfg, cache, workers=1, timings=timings)
    assert timings["features_run"] == left  # only the unfinished shards ran again
    _same_as_reference(cache, tiny_repository)


# Ray's start-up (a head and a worker node) and two shard tasks in fresh Ray workers; Ray writes
# only below ray_tmpdir (its ray_current_cluster file too), and the fixture ends whatever is left
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray (the [dist] extra) is not installed")
def test_build_on_a_local_ray_cluster_equals_the_in_process_build(tmp_path, tiny_repository, ray_tmpdir):
    from ray.cluster_utils import Cluster

    cache = tmp_path / "cache"
    cluster = Cluster(shutdown_at_exit=False, enable_token_auth=False)
    try:  # the head is started inside the try: a failing start still shuts down what it started
        cluster.add_node(num_cpus=1, include_dashboard=False, temp_dir=str(ray_tmpdir / "ray"))
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        assert (ray_tmpdir / "ray" / "ray_current_cluster").read_text().strip() == cluster.address
        proc = subprocess.run(_build_command(cache, "--ray", cluster.address, "--workers", "2"), env=_env(cache),
                              cwd=tmp_path, capture_output=True, text=True, timeout=600)
    finally:
        cluster.shutdown()
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "repository of 120 images in 2 shards" in proc.stdout, proc.stdout
    _same_as_reference(cache, tiny_repository)
