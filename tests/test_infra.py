"""The shared infrastructure: validated configuration helpers, the verified cache, the CLI."""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np
import pytest

from selfhelp_env import _config
from selfhelp_env._io import write_json_atomic
from selfhelp_env.cache import Cache


@dataclasses.dataclass(frozen=True)
class _Demo:
    n: int = 1
    p: float = 0.5

    def __post_init__(self):
        _config.check_int("n", self.n, 1, 10)
        _config.check_prob("p", self.p)


_TABLE = {"paper": {"n": 10}, "small": {"n": 5}, "tiny": {"n": 1}}


def test_from_preset_applies_overrides_and_rejects_unknown_fields():
    assert _config.from_preset(_Demo, _TABLE, "small", {}).n == 5
    assert _config.from_preset(_Demo, _TABLE, "tiny", {"p": 0.25}) == _Demo(1, 0.25)
    with pytest.raises(ValueError, match="unknown _Demo field"):
        _config.from_preset(_Demo, _TABLE, "tiny", {"q": 1})
    with pytest.raises(ValueError, match="preset='huge'.*paper, small, tiny"):
        _config.from_preset(_Demo, _TABLE, "huge", {})


@pytest.mark.parametrize("value", [0, 11, 2.5, True, "3"])
def test_check_int_names_argument_value_and_range(value):
    with pytest.raises(ValueError, match=r"n=.*\[1, 10\]"):
        _config.check_int("n", value, 1, 10)


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), float("inf"), "x"])
def test_check_prob_rejects(value):
    with pytest.raises(ValueError, match="p="):
        _config.check_prob("p", value)


def test_config_key_is_stable_and_sensitive():
    assert _config.config_key(_Demo(2), 3) == _config.config_key(_Demo(2), 3)
    assert _config.config_key(_Demo(2), 3) != _config.config_key(_Demo(2), 4)
    assert _config.config_key(_Demo(2, 0.1)) != _config.config_key(_Demo(2, 0.1000001))


def test_cache_round_trip_and_get_or_build(tmp_path):
    cache = Cache(tmp_path)
    arrays = {"a": np.arange(12, dtype=np.int32).reshape(3, 4), "b": np.linspace(0, 1, 5)}
    cache.save("demo", "k1", arrays, {"x": 1})
    got, meta = cache.load("demo", "k1")
    assert meta == {"x": 1}
    for k in arrays:
        np.testing.assert_array_equal(got[k], arrays[k])
        assert got[k].dtype == arrays[k].dtype
    calls = []

    def build():
        calls.append(1)
        return {"z": np.ones(3)}, {}

    cache.get_or_build("demo", "k2", build)
    cache.get_or_build("demo", "k2", build)
    assert len(calls) == 1


def test_cache_detects_corrupt_and_partial_entries(tmp_path):
    cache = Cache(tmp_path)
    cache.save("demo", "k", {"a": np.arange(1000)}, {})
    data = tmp_path / "demo" / "k.npz"
    raw = bytearray(data.read_bytes())
    raw[-100] ^= 0xFF
    data.write_bytes(bytes(raw))
    assert cache.load("demo", "k") is None
    assert not data.exists()  # corrupt entry removed, to be rebuilt
    # a data file without its manifest (a write that died half-way) is not read
    cache.save("demo", "k", {"a": np.arange(5)}, {})
    (tmp_path / "demo" / "k.json").unlink()
    assert cache.load("demo", "k") is None
    # a manifest that is not JSON
    cache.save("demo", "k", {"a": np.arange(5)}, {})
    (tmp_path / "demo" / "k.json").write_text("{not json")
    assert cache.load("demo", "k") is None


def test_disabled_cache_never_stores(tmp_path):
    cache = Cache(tmp_path, enabled=False)
    cache.save("demo", "k", {"a": np.arange(3)}, {})
    assert cache.load("demo", "k") is None
    assert not (tmp_path / "demo").exists()


def test_json_is_written_atomically_and_nan_is_refused_naming_the_file(tmp_path):
    path = tmp_path / "sub" / "results.json"
    write_json_atomic(path, {"a": np.float64(1.5)}, default=float)
    assert path.read_text() == '{\n  "a": 1.5\n}\n'
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="results.json.*NaN or an infinity"):
            write_json_atomic(path, {"a": [1.0, bad]})
    # refused before any write: the old file is intact and no temporary is left
    assert json.loads(path.read_text()) == {"a": 1.5} and [p.name for p in path.parent.iterdir()] == ["results.json"]
    write_json_atomic(path, [1], indent=None, end="")
    assert path.read_text() == "[1]"


def test_cli_lists_every_subcommand(capsys):
    from selfhelp_env import cli

    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out


def test_env_is_registered():
    import gymnasium

    import selfhelp_env

    assert "SelfHelp/SamplingSet-v0" in gymnasium.registry
    assert json.dumps(selfhelp_env.PRESETS)


# ----------------------------------------------------------------------------------------------
# the cache: memory-mapped entries, read-only or blocked caches, leaked temporaries

import errno
import logging
import os
import subprocess
import sys
import textwrap
import time

from selfhelp_env import cache as cache_mod


def _entry_dir(root, kind="pool", key="k"):
    found = sorted((root / kind).glob(f"{key}.*.d"))
    assert len(found) <= 1, found
    return found[0] if found else root / kind / f"{key}.<none>.d"


def _arrays():
    return {"a": np.arange(24, dtype=np.float32).reshape(4, 6), "s": np.array(["x", "yz"]), "e": np.zeros((0, 3))}


def test_mmap_entry_round_trip_is_memory_mapped_and_verified(tmp_path):
    cache = Cache(tmp_path)
    assert cache.save("pool", "k", _arrays(), {"n": 4}, mmap=True)
    assert cache.contains("pool", "k")
    assert (_entry_dir(tmp_path) / "a.npy").is_file() and not (tmp_path / "pool" / "k.npz").exists()
    got, meta = cache.load("pool", "k", mmap=True)
    assert meta == {"n": 4}
    assert isinstance(got["a"], np.memmap) and not got["a"].flags.writeable
    for k, v in _arrays().items():
        np.testing.assert_array_equal(got[k], v)
        assert got[k].dtype == v.dtype and got[k].shape == v.shape
    mem, _ = cache.load("pool", "k")  # the same entry, read into memory
    assert not isinstance(mem["a"], np.memmap) and mem["a"].flags.writeable
    # a flipped byte in one array file is detected (in a fresh process: no verification memo)
    cache_mod._verified.clear()
    f = _entry_dir(tmp_path) / "a.npy"
    raw = bytearray(f.read_bytes())
    raw[-1] ^= 0xFF
    f.write_bytes(bytes(raw))
    assert Cache(tmp_path).load("pool", "k", mmap=True) is None
    assert not _entry_dir(tmp_path).exists() and not (tmp_path / "pool" / "k.json").exists()


def test_mmap_partial_entry_and_layout_switch(tmp_path):
    cache = Cache(tmp_path)
    cache.save("pool", "k", _arrays(), mmap=True)
    (tmp_path / "pool" / "k.json").unlink()  # no manifest: a write in flight, or one that died
    assert cache.load("pool", "k", mmap=True) is None
    assert _entry_dir(tmp_path).exists()  # fresh: maybe another process's write in flight
    old = time.time() - cache_mod.IN_FLIGHT_SECONDS - 1
    os.utime(_entry_dir(tmp_path), (old, old))
    assert cache.load("pool", "k", mmap=True) is None
    assert not _entry_dir(tmp_path).exists()  # old: the write died; removed
    # an old .npz entry stays readable with mmap=True (in memory), and re-saving switches layout
    cache.save("pool", "k", {"a": np.arange(3)})
    got, _ = cache.load("pool", "k", mmap=True)
    np.testing.assert_array_equal(got["a"], np.arange(3))
    cache.save("pool", "k", {"a": np.arange(4)}, mmap=True)
    assert not (tmp_path / "pool" / "k.npz").exists()
    np.testing.assert_array_equal(cache.load("pool", "k", mmap=True)[0]["a"], np.arange(4))
    cache.save("pool", "k", {"a": np.arange(5)})
    assert not _entry_dir(tmp_path).exists()
    np.testing.assert_array_equal(cache.load("pool", "k")[0]["a"], np.arange(5))
    calls = []
    got, _ = cache.get_or_build("pool", "g", lambda: (calls.append(1) or {"b": np.ones(2)}, {}), mmap=True)
    got, _ = cache.get_or_build("pool", "g", lambda: (calls.append(1) or {"b": np.ones(2)}, {}), mmap=True)
    assert len(calls) == 1 and isinstance(got["b"], np.memmap)
    with pytest.raises(ValueError, match="array names"):
        cache.save("pool", "bad", {"x/y": np.ones(1)}, mmap=True)


@pytest.fixture
def read_only(monkeypatch):
    """Make every write, rename, unlink or mkdir under ``root`` fail with EROFS, at the os level
    (so the test works as root too, where chmod does not stop writes)."""

    def install(root):
        root = str(root)

        def guard(fn, write_only=False):
            def wrapped(path, *args, **kwargs):
                flags = args[0] if args else kwargs.get("flags", 0)
                if str(os.fspath(path)).startswith(root) and (not write_only or flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT)):
                    raise OSError(errno.EROFS, "Read-only file system", os.fspath(path))
                return fn(path, *args, **kwargs)
            return wrapped

        for name in ("unlink", "mkdir", "rmdir", "replace", "rename"):
            monkeypatch.setattr(os, name, guard(getattr(os, name)))
        monkeypatch.setattr(os, "open", guard(os.open, write_only=True))

    return install


def _corrupt(tmp_path, kind="demo", key="k"):
    Cache(tmp_path).save(kind, key, {"a": np.arange(1000)}, {})
    data = tmp_path / kind / f"{key}.npz"
    raw = bytearray(data.read_bytes())
    raw[-100] ^= 0xFF
    data.write_bytes(bytes(raw))


def test_read_only_cache_with_corrupt_entry_rebuilds_in_memory_and_warns(tmp_path, read_only, caplog):
    _corrupt(tmp_path)
    before = sorted(p.name for p in (tmp_path / "demo").iterdir())
    read_only(tmp_path)
    cache = Cache(tmp_path)
    with caplog.at_level(logging.WARNING, logger="selfhelp_env.cache"):
        arrays, _ = cache.get_or_build("demo", "k", lambda: ({"a": np.arange(7)}, {}))
        arrays2, _ = cache.get_or_build("demo", "k2", lambda: ({"b": np.arange(2)}, {}))
    np.testing.assert_array_equal(arrays["a"], np.arange(7))
    np.testing.assert_array_equal(arrays2["b"], np.arange(2))
    assert not cache.writable
    assert any("read-only" in r.getMessage() for r in caplog.records)
    assert len([r for r in caplog.records if "read-only" in r.getMessage()]) == 1  # warned once
    assert sorted(p.name for p in (tmp_path / "demo").iterdir()) == before  # disk untouched


def test_read_only_cache_for_real(tmp_path, caplog):
    """The same through file permissions (not enforced for root: the monkeypatched test above
    covers that case)."""
    if os.geteuid() == 0:
        pytest.skip("running as root: chmod does not make a directory read-only (see the EROFS test)")
    _corrupt(tmp_path)
    os.chmod(tmp_path / "demo", 0o555)
    try:
        cache = Cache(tmp_path)
        with caplog.at_level(logging.WARNING, logger="selfhelp_env.cache"):
            arrays, _ = cache.get_or_build("demo", "k", lambda: ({"a": np.arange(7)}, {}))
        np.testing.assert_array_equal(arrays["a"], np.arange(7))
        assert not cache.writable and any("read-only" in r.getMessage() for r in caplog.records)
    finally:
        os.chmod(tmp_path / "demo", 0o755)


@pytest.mark.parametrize("which", ["npz", "json"])
def test_directory_in_place_of_an_entry_file_is_left_alone_and_rebuilt(tmp_path, which, caplog):
    cache = Cache(tmp_path)
    cache.save("demo", "k", {"a": np.arange(3)}, {})
    target = tmp_path / "demo" / f"k.{which}"
    target.unlink()
    (target / "inner").mkdir(parents=True)  # someone's directory, with content
    with caplog.at_level(logging.WARNING, logger="selfhelp_env.cache"):
        arrays, _ = cache.get_or_build("demo", "k", lambda: ({"a": np.arange(9)}, {}))
    np.testing.assert_array_equal(arrays["a"], np.arange(9))
    assert (target / "inner").is_dir()  # not deleted
    assert any("directory" in r.getMessage() for r in caplog.records)
    assert cache.writable  # one blocked entry does not turn the whole cache off
    assert cache.save("demo", "other", {"a": np.arange(2)})


def _temp_names(d):
    return sorted(p.name for p in d.iterdir() if p.name.startswith("."))


def test_temporaries_of_a_killed_writer_are_removed_on_next_open(tmp_path):
    """Reproduce: SIGKILL while the archive is written leaves a temporary; the next Cache removes it."""
    code = textwrap.dedent(f"""
        import os, signal
        import numpy as np
        from selfhelp_env import cache
        def dying(f, arrays):
            f.write(b"half an archive"); f.flush()
            os.kill(os.getpid(), signal.SIGKILL)
        cache._write_npz = dying
        cache.Cache({str(tmp_path)!r}).save("demo", "k", {{"a": np.arange(10)}})
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120)
    assert proc.returncode == -9, proc.stderr
    leaked = _temp_names(tmp_path / "demo")
    assert len(leaked) == 1 and leaked[0].startswith(".k.") and leaked[0].endswith(".npz")
    assert Cache(tmp_path).load("demo", "k") is None
    assert _temp_names(tmp_path / "demo") == []


def test_stale_temporary_rule_never_touches_a_live_writer(tmp_path):
    d = tmp_path / "demo"
    d.mkdir()
    host = cache_mod._HOST
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead_pid = int(dead.stdout)
    live = [f".k.{host}-{os.getppid()}.abcd1234.npz",  # a running process
            f".k.{host}-{os.getpid()}.efgh5678.json",  # this process
            ".k.legacy12.npz",  # no pid, fresh
            f".k.000000-{dead_pid}.zz99zz99.npz"]  # another host: pid unknown here, fresh
    stale = [f".k.{host}-{dead_pid}.qrst9012.npz", f".k.{host}-{dead_pid}.uvwx3456.d", ".k.old12345.npz"]
    for name in live + stale:
        (d / name).mkdir() if name.endswith(".d") else (d / name).write_bytes(b"x")
    old = time.time() - cache_mod.STALE_SECONDS - 60
    os.utime(d / ".k.old12345.npz", (old, old))
    (d / "keep.npz").write_bytes(b"x")  # not a temporary
    Cache(tmp_path).load("demo", "anything")
    assert _temp_names(d) == sorted(live)
    assert (d / "keep.npz").exists()


def _hammer(root, n):
    import numpy as np

    from selfhelp_env.cache import Cache

    c = Cache(root)
    for _ in range(n):
        c.save("pool", "k", {"a": np.arange(50_000, dtype=np.int64), "b": np.full(7, 3.5)}, {"n": 1}, mmap=True)
        c.save("npz", "k", {"a": np.arange(50_000, dtype=np.int64)}, {"n": 1})


def test_concurrent_writers_and_a_reader_never_see_a_wrong_entry(tmp_path):
    """Two spawned processes rewrite the same entries while this one reads them: every load is
    either a miss or the right arrays, and the entry is intact at the end."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_hammer, args=(str(tmp_path), 40)) for _ in range(2)]
    for p in procs:
        p.start()
    cache, hits, expect = Cache(tmp_path), 0, np.arange(50_000, dtype=np.int64)
    while any(p.is_alive() for p in procs):
        for kind, mmap in (("pool", True), ("npz", False)):
            got = cache.load(kind, "k", mmap=mmap)
            if got is not None:
                hits += 1
                np.testing.assert_array_equal(got[0]["a"], expect)
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    assert hits > 0
    np.testing.assert_array_equal(cache.load("pool", "k", mmap=True)[0]["b"], np.full(7, 3.5))
    np.testing.assert_array_equal(cache.load("npz", "k")[0]["a"], expect)
    assert _temp_names(tmp_path / "pool") == [] and _temp_names(tmp_path / "npz") == []


def test_mmap_versions_damaged_copy_and_legacy_folder(tmp_path):
    cache = Cache(tmp_path)
    cache.save("pool", "k", {"a": np.arange(6)}, mmap=True)
    first = _entry_dir(tmp_path)
    cache.save("pool", "k", {"a": np.arange(7)}, mmap=True)  # new content: a new version, the old one goes
    assert _entry_dir(tmp_path) != first and not first.exists()
    # a damaged copy of the same content is replaced by a re-save, not kept
    f = _entry_dir(tmp_path) / "a.npy"
    f.write_bytes(f.read_bytes()[:-8] + b"\0" * 8)
    cache_mod._verified.clear()
    cache.save("pool", "k", {"a": np.arange(7)}, mmap=True)
    assert sorted(p.name for p in _entry_dir(tmp_path).iterdir()) == ["a.npy"]
    np.testing.assert_array_equal(cache.load("pool", "k", mmap=True)[0]["a"], np.arange(7))
    # the first layout (one <key>.d folder, no "dir" in the manifest) still loads
    legacy = tmp_path / "pool" / "old.d"
    legacy.mkdir()
    np.save(legacy / "a.npy", np.arange(3))
    (tmp_path / "pool" / "old.json").write_text(json.dumps({"files": {"a": cache_mod._sha256(legacy / "a.npy")}, "meta": {}}))
    np.testing.assert_array_equal(cache.load("pool", "old", mmap=True)[0]["a"], np.arange(3))
    assert cache.remove("pool", "old") and not legacy.exists()


def test_the_end_of_run_check_finds_kills_and_names_a_left_process(tmp_path):
    """conftest's leak check: a detached process that carries the run's variable is found, named and
    killed; one without it is left alone."""
    import uuid

    from conftest import RUN_MARK, left_processes, processes_with

    mark = uuid.uuid4().hex
    marked = subprocess.Popen(["sleep", "120"], env={**os.environ, RUN_MARK: mark}, start_new_session=True)
    other = subprocess.Popen(["sleep", "120"], env={k: v for k, v in os.environ.items() if k != RUN_MARK},
                             start_new_session=True)
    try:
        assert processes_with(RUN_MARK, mark) == {marked.pid: "sleep 120"}
        assert left_processes(RUN_MARK, mark, grace=0.5) == {marked.pid: "sleep 120"}
        assert marked.wait(timeout=10) == -9  # killed
        assert other.poll() is None and processes_with(RUN_MARK, mark) == {}
        assert os.environ[RUN_MARK]  # this run's processes carry it
    finally:
        for p in (marked, other):
            p.kill()
            p.wait()


# the benchmark stages run on every preset's default world (the journeys world, its repository in shards)

def _script_module(name: str):
    """The module ``name`` of the repository's ``scripts/`` folder (e.g. ``benches.suite``)."""
    import importlib
    import sys
    from pathlib import Path

    scripts = str(Path(__file__).resolve().parents[1] / "scripts")
    if scripts not in sys.path:
        sys.path.insert(0, scripts)
    return importlib.import_module(name)


def _bench(stage: str):
    return _script_module(f"benches.{stage}")


@pytest.mark.parametrize("preset", _config.PRESET_NAMES)
def test_world_bench_renders_the_default_world_repository_shard_by_shard(preset):
    from selfhelp_env.world import WorldConfig, shard_sizes

    world = _bench("world")
    config = WorldConfig.from_preset(preset)
    n = len(shard_sizes(config))
    labels = [label for label, _, _ in world.scenes(config, ["urban", "college", "citycentre"], 0, None)]
    assert labels == [f"urban/shard-{k}" for k in range(n)] + ["college", "citycentre"]
    assert [label for label, _, _ in world.scenes(config, ["urban"], 0, 1)] == ["urban/shard-0"]
    with pytest.raises(ValueError, match=rf"--shards={n + 1}.*1\.\.{n}"):
        world.scenes(config, ["urban"], 0, n + 1)
    towns = [label for label, _, _ in world.scenes(WorldConfig.from_preset("tiny", layout="towns"), ["urban"], 0, None)]
    assert towns == ["urban"]
    parser = argparse.ArgumentParser()
    world.add_arguments(parser)
    assert "journeys (default)" in parser.format_help().replace("\n", " ")


@pytest.mark.tiny_scenario
def test_vision_bench_runs_on_the_default_world_from_its_shards(request, tiny_cache):
    scn = request.getfixturevalue("tiny_scenario")  # its shards and journey 0 are in tiny_cache
    vision = _bench("vision")
    parser = argparse.ArgumentParser()
    parser.add_argument("--cache-dir")
    vision.add_arguments(parser)
    args = parser.parse_args(["--preset", "tiny", "--cache-dir", str(tiny_cache), "--no-120k", "--no-reference",
                              "--revisit-seeds", "1"])
    out = vision.run(args)
    assert out["layout"] == "journeys" and out["source"] == "world"
    assert out["n_urban"] == 120 and out["n_citycentre"] == len(scn.route.images)
    assert 0.0 <= out["revisit_top1"] <= 1.0 and out["descriptors"] > 0


def test_suite_bench_pairs_tests_by_their_name_within_the_file():
    split_by_shared = _bench("suite").split_by_shared
    suite = ["tests/test_cli.py::test_a", "tests/test_io.py::test_b[x]", "tests/test_io.py::test_new",
             "tests/test_x.py::test_twice", "tests/test_y.py::test_twice", "tests/test_io.py::test_slow[1]"]
    reference = ["tests/test_reliability.py::test_a", "tests/test_reliability.py::test_b[x]",
                 "tests/test_reliability.py::test_b[y]", "tests/test_z.py::test_twice", "tests/test_io.py::test_slow[1]"]
    shared, own, ref = split_by_shared(suite, reference, ["tests/test_io.py::test_slow"])
    assert shared == 2  # test_a moved file, test_b[x] kept its parameter; a name twice on one side never pairs
    assert own == ["tests/test_io.py::test_new", "tests/test_x.py::test_twice", "tests/test_y.py::test_twice",
                   "tests/test_io.py::test_slow[1]"]
    assert ref == ["tests/test_reliability.py::test_b[y]", "tests/test_z.py::test_twice",
                   "tests/test_io.py::test_slow[1]"]


def test_diff_results_finds_every_differing_leaf_and_ignores_named_keys(tmp_path):
    mod = _script_module("diff_results")
    a = {"x": [1.0, {"y": 2}], "t": 3.0, "only": 1, "z": 1}
    b = {"x": [1.0, {"y": 2.0000000000000004}], "t": 9.0, "new": 2, "z": True}
    found = mod.differences(a, b, frozenset({"t"}))
    assert found == {"differ": ["x/1/y", "z"], "only_first": ["only"], "only_second": ["new"], "ignored": ["t"]}
    (tmp_path / "a.json").write_text('{"v": [1, 2], "t": 1}')
    (tmp_path / "b.json").write_text('{"v": [1, 2], "t": 2}')
    assert mod.main([str(tmp_path / "a.json"), str(tmp_path / "b.json"), "--ignore", "t"]) == 0
    assert mod.main([str(tmp_path / "a.json"), str(tmp_path / "b.json")]) == 1
