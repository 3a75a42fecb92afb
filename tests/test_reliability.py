"""Reliability: arguments and locations are checked before any work, bad values are
refused with a message that names them, numeric config fields hold real numbers.

Every CLI command is driven with bad arguments in a child interpreter (one per command, so
that no world is ever rendered in the test process). Each case must exit with status 2 within a
second, print exactly one line naming the argument, and create no file or folder.

Then what a new user meets beyond bad arguments: bounded seed specs, shared caches (the umask,
the manifest's checksum), a full output disk, Ctrl-C and a killed parent, a saved best constant,
finite rewards, writes through ``_io``, routes without loop closures, image folders as they are
downloaded, and the wheel installed outside the checkout."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from selfhelp_env import _config, cli

# ----------------------------------------------------------------------------------------------
# _config: exact conversion or refusal


@pytest.mark.parametrize("value", ["0.7", b"0.7", True, np.bool_(False), None, [0.5], object()])
def test_check_float_refuses_non_numbers_naming_the_field(value):
    with pytest.raises(ValueError, match=r"^p=.*a number .*is required"):
        _config.check_float("p", value, 0.0, 1.0)


@pytest.mark.parametrize("value", ["3", 2.0, 1.5, np.float64(2.0), True, None])
def test_check_int_refuses_strings_bools_and_floats(value):
    with pytest.raises(ValueError, match=r"^idx=.*integer"):
        _config.check_int("idx", value, 0)


@pytest.mark.parametrize("value, expected", [(np.float32(0.25), 0.25), (np.int64(1), 1.0), (np.array(0.5), 0.5), (1, 1.0)])
def test_check_float_accepts_numpy_scalars_and_returns_a_python_float(value, expected):
    got = _config.check_prob("p", value)
    assert type(got) is float and got == expected


@pytest.mark.parametrize("value", [np.int64(3), np.uint8(3), np.array(3), 3])
def test_check_int_accepts_numpy_integers_and_returns_a_python_int(value):
    got = _config.check_int("n", value, 0, 5)
    assert type(got) is int and got == 3


def test_huge_int_is_not_a_finite_float():
    with pytest.raises(ValueError, match="finite"):
        _config.check_float("x", 10**400)


def test_stage_configs_refuse_strings():
    from selfhelp_env.evolution import EvolutionConfig
    from selfhelp_env.fabmap import FabmapConfig

    with pytest.raises(ValueError, match="p_z_given_e='0.7'.*a number"):
        FabmapConfig(p_z_given_e="0.7")
    with pytest.raises(ValueError, match="temperature='2'.*a number"):
        EvolutionConfig.from_preset("tiny", temperature="2")


def _config_classes():
    from selfhelp_env.evolution import EvolutionConfig
    from selfhelp_env.fabmap.config import FabmapConfig
    from selfhelp_env.topics.config import TopicConfig
    from selfhelp_env.vision.config import VisionConfig
    from selfhelp_env.world.config import WorldConfig

    return [WorldConfig, VisionConfig, TopicConfig, FabmapConfig, EvolutionConfig]


def _numeric_fields(cls):
    base = cls.from_preset("tiny")
    for f in dataclasses.fields(cls):
        v = getattr(base, f.name)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            yield base, f.name, v


@pytest.mark.parametrize("cls", _config_classes(), ids=lambda c: c.__name__)
def test_config_numeric_fields_refuse_strings_naming_the_field(cls):
    fields = list(_numeric_fields(cls))
    assert fields, f"{cls.__name__} has no numeric field in its tiny preset?"
    for base, name, v in fields:
        with pytest.raises(ValueError, match=f"{name}="):
            dataclasses.replace(base, **{name: str(v)})


@pytest.mark.parametrize("cls", _config_classes(), ids=lambda c: c.__name__)
def test_config_numeric_fields_store_plain_numbers(cls):
    """A numpy scalar is accepted and stored as a Python int / float (so the cache key and the
    arithmetic downstream do not depend on how the value was given)."""
    for base, name, v in _numeric_fields(cls):
        given = np.int64(v) if isinstance(v, int) else np.float32(v)
        got = getattr(dataclasses.replace(base, **{name: given}), name)
        assert type(got) is type(v), f"{cls.__name__}.{name} stores {type(got).__name__}, not {type(v).__name__}"


# ----------------------------------------------------------------------------------------------
# locations


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_check_output_dir(tmp_path):
    (tmp_path / "file").write_text("x")
    before = _tree(tmp_path)
    assert _config.check_output_dir("--out", tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert _config.check_output_dir("--out", str(tmp_path)) == tmp_path
    for bad, why in [("", "empty"), (None, "empty"), (tmp_path / "file", "existing file"),
                     (tmp_path / "file" / "sub", "is a file"), ("/proc/x", "not writable"), (3, "directory path")]:
        with pytest.raises(ValueError, match=f"^--out=.*{why}"):
            _config.check_output_dir("--out", bad)
    assert _tree(tmp_path) == before  # the probe leaves nothing behind


def test_check_output_dir_refuses_an_unwritable_place(tmp_path, monkeypatch):
    """Also as root (where chmod does not stop writes): the probe's failure is what counts."""
    import errno
    import tempfile

    def refuse(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(ValueError, match="--cache-dir=.*not writable.*Read-only"):
        _config.check_cache_dir("--cache-dir", tmp_path / "c")


def test_check_output_file(tmp_path):
    assert _config.check_output_file("--out", tmp_path / "a" / "s.PNG", (".png", ".jpg")) == tmp_path / "a" / "s.PNG"
    for bad, why in [("", "empty"), (tmp_path / "x.txt", "extension '.txt'; allowed: .png, .jpg"),
                     (tmp_path, "no extension"), ("/proc/x.png", "not writable")]:
        with pytest.raises(ValueError, match=why):
            _config.check_output_file("--out", bad, (".png", ".jpg"))
    (tmp_path / "d.png").mkdir()
    with pytest.raises(ValueError, match="existing directory"):
        _config.check_output_file("--out", tmp_path / "d.png", (".png",))
    assert not (tmp_path / "a").exists()


def test_check_cache_dir_default_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("SELFHELP_CACHE", str(tmp_path / "c"))
    assert _config.check_cache_dir("--cache-dir", None) == tmp_path / "c"
    monkeypatch.setenv("SELFHELP_CACHE", "/proc/c")
    with pytest.raises(ValueError, match=r"^--cache-dir is not given and its default, \$SELFHELP_CACHE='/proc/c' is not "
                                         r"writable.*allowed: give --cache-dir a writable folder") as exc:
        _config.check_cache_dir("--cache-dir", None)
    assert "(default" not in str(exc.value) and str(exc.value).count("/proc/c") == 1


# ----------------------------------------------------------------------------------------------
# seed specs: bounded, refused at once, naming the argument


@pytest.mark.parametrize("spec, why", [
    ("0-999999999999", "at most 10,000 seeds"),
    (range(10**12), "at most 10,000 seeds"),
    (",".join(["7"] * 20_000), "at most 10,000 seeds"),
    ("1" * 5000, "not a seed spec"),
    ("\u00b2", "not a seed spec"),
    ("3-1", "ends before it starts"),
    ("4294967296-4294967297", "seed 4294967297 above the largest scenario seed 4294967295"),
    ("4294967295-4294967299", "seed 4294967299 above the largest"),
    ([0, 2**32], "seed 4294967296 above the largest scenario seed 4294967295"),
], ids=["range-text", "range", "commas", "digits", "superscript", "backwards", "above-32-bits", "across-32-bits",
        "list-above-32-bits"])
def test_resolve_seeds_refuses_at_once_naming_the_argument(spec, why):
    import time

    from selfhelp_env.scenario import resolve_seeds
    from selfhelp_env.scenario.seeds import MAX_SEEDS

    t = time.perf_counter()
    with pytest.raises(ValueError, match=f"^--pool=.*{why}") as exc:
        resolve_seeds(spec, "--pool")
    assert time.perf_counter() - t < 0.5 and len(str(exc.value)) < 400
    assert len(resolve_seeds(f"5-{5 + MAX_SEEDS - 1}")) == MAX_SEEDS  # the limit itself is allowed
    assert resolve_seeds("4294967294-4294967295") == (2**32 - 2, 2**32 - 1)  # the largest seed too


# ----------------------------------------------------------------------------------------------
# the CLI: every command checks everything before any work


def test_help_description_is_whole_sentences(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert cli.DESCRIPTION in out and cli.DESCRIPTION.endswith(".")


def test_argument_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["nope"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "invalid choice: 'nope'" in err


# Bad arguments per command: (extra argv, a regex the one-line message must match, ignoring case). {F} is an
# existing file (not JSON), {J} a JSON file of two keys, {D} an existing directory, {B} the base directory.
# {LONG} is a folder path of about 4,019 characters (names of 200) that can be created, too long for the
# files written below it; {NAME} a folder name longer than a file system allows.
_LOCATIONS = [
    (["--cache-dir", "/proc/selfhelp"], "--cache-dir"),
    (["--cache-dir", "{F}"], "--cache-dir"),
    (["--cache-dir", "{LONG}"], "--cache-dir=.*bytes long as an absolute path.*PC_PATH_MAX"),
    (["--cache-dir", "{NAME}"], "--cache-dir=.*name of 300 bytes.*PC_NAME_MAX"),
]
_OUT_DIR = [
    (["--out", ""], "--out"),
    (["--out", "{F}"], "--out"),
    (["--out", "/proc/selfhelp"], "--out"),
    (["--out", "{LONG}"], "--out=.*bytes long as an absolute path.*PC_PATH_MAX"),
    (["--out", "{NAME}"], "--out=.*name of 300 bytes.*PC_NAME_MAX"),
]
_ENV = [
    (["--n-cycles", "0"], "n.cycles"),
    (["--budget", "0"], "budget"),
    (["--sample-cost", "nan"], "sample.cost"),
    (["--sample-cost", "-1"], "sample.cost"),
    (["--sample-cost", "1e308"], "sample.cost.*in \\[0.0, 1.0\\]"),  # -inf rewards, -Infinity in baseline.json
    (["--episodes", "0"], "--episodes"),
]
CASES: dict[str, tuple[list[str], list[tuple[list[str], str]]]] = {
    # command: (valid base argv, bad cases)
    "sheet": (["--preset", "tiny", "--out", "{B}/sheet.png"], [
        (["--out", "{B}/sheet.txt"], "--out"),
        (["--out", ""], "--out"),
        (["--out", "/proc/selfhelp.png"], "--out"),
        (["--out", "{D}"], "--out"),
        (["--world", "nowhere"], "--world"),
        (["--preset", "huge"], "--preset"),
        (["--seed", "-1"], "seed"),
        *_LOCATIONS,
    ]),
    "words": (["--preset", "tiny", "--world", "citycentre"], [
        (["--world", "nowhere"], "--world"),
        (["--vocab-world", "nowhere"], "vocab"),
        (["--preset", "huge"], "preset"),
        (["--detector", "surf"], "detector"),
        (["--vocab-size", "0"], "vocab.size"),
        (["--seed", "-1"], "seed"),
        *_LOCATIONS,
    ]),
    "reproduce": (["--preset", "tiny", "--no-figures", "--no-progress", "--out", "{B}/out"], [
        (["--seeds", "0"], "--seeds"),
        (["--seeds", "0-999999999999"], "--seeds=.*at most 10,000 seeds"),  # refused before a list is made
        (["--seeds", "0-2000000"], "--seeds=.*at most 10,000 seeds"),
        (["--seeds", "10001"], "--seeds=.*10000"),  # a count
        (["--seeds", "\u00b2"], "--seeds"),  # a digit int() does not read
        (["--seed", "-1"], "seed"),
        (["--random-repeats", "0"], "random"),
        (["--random-repeats", "1000000000"], "random"),
        (["--temperature", "nan"], "temperature"),
        (["--temperature", "-1"], "temperature"),
        (["--temperature", "1e308"], "temperature"),
        (["--max-random-repeats", "0"], "max.random.repeats"),
        (["--seeds", "x-y"], "--seeds="),
        (["--repository", "{B}/nowhere", "--route", "{D}"], "--repository"),
        (["--repository", "{D}", "--route", "{F}"], "--route|--repository"),  # an empty folder, a file
        (["--route", "{D}"], "--repository"),  # a route folder needs a repository folder
        (["--repository", "{D}", "--route", "{D}/"], "--route=.*same folder as --repository"),  # a trailing slash
        (["--repository", "{D}", "--route", "{L}"], "--route=.*same folder as --repository"),  # a symlink to it
        *_OUT_DIR,
        *_LOCATIONS,
    ]),
    "baseline": (["--preset", "tiny", "--out", "{B}/out"], [
        *_ENV,
        (["--k", "-1"], r"--k\b|\bk="),
        (["--n", "-1"], r"--n\b|\bn="),
        (["--n", "1000"], r"--n\b|\bn="),
        (["--scenario-seed", "-1"], "seed"),
        *_OUT_DIR,
        *_LOCATIONS,
    ]),
    "compare": (["--env", "v1", "--preset", "tiny", "--out", "{B}/out", "--pool", "1000"], [
        (["--pool", "x-y"], "pool"),
        (["--pool", "0-2000000"], "--pool.*at most 10,000 seeds"),
        (["--pool", "0-3", "--train-pool", "0-3"], "pool"),  # held-out seeds must be unseen
        (["--episodes", "0"], "--episodes"),
        (["--random-runs", "0"], "random.runs"),
        (["--reps", "0"], "reps"),
        (["--env-arg", "bogus=1"], "bogus"),
        (["--constant", "{F}"], "--constant=.*afile.*not valid JSON"),  # checked whole before --out exists
        (["--constant", "{J}"], "--constant=.*missing keys .*train_seeds"),
        (["--constant", "{D}"], "--constant=.*not a file"),
        *_OUT_DIR,
        *_LOCATIONS,
    ]),
    "build": (["--preset", "tiny", "--seeds", "0"], [
        (["--seeds", "x-y"], "--seeds="),
        (["--seeds", "4294967296-4294967297"], "--seeds=.*4294967295"),  # a seed the workers cannot use
        (["--seeds", "5-2"], "--seeds="),
        (["--seeds", "0-3000000"], "--seeds=.*at most 10,000 seeds"),
        (["--workers", "0"], "workers"),
        (["--preset", "huge"], "preset"),
        *_LOCATIONS,
    ]),
    "sweep": (["build", "--preset", "tiny", "--seeds", "0", "--out", "{B}/out"], [
        (["--seeds", "x-y"], "--seeds="),
        (["--seeds", "0-3000000"], "--seeds=.*at most 10,000 seeds"),
        (["--num-cpus", "0"], "num.cpus"),
        (["--cpus-per-task", "0"], "cpus.per.task"),
        *_OUT_DIR,
        *_LOCATIONS,
    ]),
}

_CHILD = textwrap.dedent(
    r"""
    import contextlib, importlib, io, json, os, signal, sys, time
    from pathlib import Path
    from selfhelp_env import cli

    def alarm(*_):
        raise TimeoutError("still working after 30 s")

    signal.signal(signal.SIGALRM, alarm)

    def attempt(command, base, argv):
        tree = lambda: sorted(str(p.relative_to(base)) for p in base.rglob("*"))  # noqa: E731
        before, err = tree(), io.StringIO()
        t = time.perf_counter()
        signal.alarm(30)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                rc = cli.main([command, *argv])
        except SystemExit as exc:
            rc = exc.code
        except BaseException as exc:
            rc = f"raised {type(exc).__name__}: {exc}"
        signal.alarm(0)
        return {"rc": rc, "s": time.perf_counter() - t, "err": err.getvalue(),
                "created": sorted(set(tree()) - set(before))}

    out = {}
    for command, (base, cases) in json.loads(sys.argv[1]).items():
        base = Path(base)
        importlib.import_module(cli.COMMANDS[command][0])  # start-up is not the work being timed
        os.chdir(base)
        os.environ["SELFHELP_CACHE"] = str(base / "default-cache")
        # a first, untimed call pays for the imports run() makes lazily (start-up, not work)
        warm = attempt(command, base, cases[0])
        results = [attempt(command, base, argv) for argv in cases]
        results[0]["created"] = sorted(set(results[0]["created"]) | set(warm["created"]))
        out[command] = results
    print("RESULTS" + json.dumps(out))
    """
)


@pytest.fixture(scope="module")
def cli_results(tmp_path_factory):
    """Run every case of every command in COMMANDS, in one child interpreter (each command in its
    own directory and default cache)."""
    jobs, expected = {}, {}
    for command, (base_argv, cases) in CASES.items():
        if command not in cli.COMMANDS:
            continue
        base = tmp_path_factory.mktemp(f"cli-{command}")
        (base / "afile").write_text("not a directory")
        (base / "adir").mkdir()
        (base / "partial.json").write_text('{"k": 5, "n": 2}')
        (base / "alink").symlink_to(base / "adir")
        long = str(base / "/".join(["d" * 199] * ((4019 - len(str(base))) // 200)))
        long += "/" + "e" * (4018 - len(long))
        assert len(long) == 4019 and max(map(len, Path(long).parts)) < 255
        fill = {"{B}": str(base), "{F}": str(base / "afile"), "{D}": str(base / "adir"), "{J}": str(base / "partial.json"),
                "{L}": str(base / "alink"), "{LONG}": long, "{NAME}": str(base / ("n" * 300))}

        def expand(args):
            out = []
            for a in args:
                for k, v in fill.items():  # noqa: B023  (expand is called in this iteration only)
                    a = a.replace(k, v)
                out.append(a)
            return out

        argvs = []
        for extra, _ in cases:
            # the bad option replaces the same option of the valid base argv
            keep, skip = [], False
            names = {a for a in extra if a.startswith("--")}
            for a in base_argv:
                if skip:
                    skip = False
                    continue
                if a in names:
                    skip = True
                    continue
                keep.append(a)
            argvs.append(expand(keep + extra))
        jobs[command] = (str(base), argvs)
        expected[command] = [c[1] for c in cases]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(jobs)], capture_output=True, text=True,
                          timeout=900, env=env)
    line = next((x for x in proc.stdout.splitlines() if x.startswith("RESULTS")), None)
    assert line is not None, f"the child died: {proc.stderr[-2000:]}"
    got = json.loads(line[len("RESULTS"):])
    return {command: list(zip(argvs, expected[command], got[command], strict=True)) for command, (_, argvs) in jobs.items()}


def _case_ids():
    return [f"{cmd}:{' '.join(extra)}" for cmd, (_, cases) in CASES.items() for extra, _ in cases]


@pytest.mark.xdist_group("cli_results")  # one worker runs the children of cli_results
@pytest.mark.parametrize("case", _case_ids())
def test_bad_argument_fails_at_once_in_one_line_creating_nothing(cli_results, case):
    command, _, extra = case.partition(":")
    if command not in cli.COMMANDS:
        pytest.skip(f"selfhelp {command} is not a command (yet): not in cli.COMMANDS")
    cases = CASES[command][1]
    index = [" ".join(e) for e, _ in cases].index(extra)
    argv, name, r = cli_results[command][index]
    where = f"selfhelp {command} {' '.join(argv)}"
    lines = r["err"].strip().splitlines()
    assert r["rc"] == 2, f"{where}: exit status {r['rc']!r}, not 2; stderr: {r['err'][-600:]}"
    assert len(lines) == 1, f"{where}: {len(lines)} lines on stderr, not one: {r['err'][-600:]}"
    assert re.search(name, lines[0], re.IGNORECASE), f"{where}: the message does not name {name!r}: {lines[0]}"
    assert r["s"] < 1.0, f"{where}: failed only after {r['s']:.1f} s (checks must come before the work)"
    assert r["created"] == [], f"{where}: created {r['created']}"


# ----------------------------------------------------------------------------------------------
# the environments: every bad keyword is refused at make time, naming it (synthetic source: no
# rendering); huge retrieval exponents give valid draws or a refusal, never a wrong result


ENV_IDS = ("SelfHelp/SamplingSet-v0", "SelfHelp/SamplingSet-v1")
BAD_ENV_KWARGS = [
    ("temperature", "2"),
    ("temperature", 1e308),
    ("temperature", float("nan")),
    ("temperature", -1.0),
    ("sample_cost", float("nan")),
    ("sample_cost", "0.1"),
    ("sample_cost", 1e308),
    ("sample_cost", 1.5),
    ("n_cycles", 0),
    ("n_cycles", 1.5),
    ("budget", 0),
    ("budget", 2.5),
    ("reward", "nope"),
    ("action_mode", "nope"),
    ("max_samples", -1),
]


def _make(env_id, **kw):
    import warnings

    import gymnasium as gym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # v0 is out of date, on purpose
        return gym.make(env_id, preset="tiny", source="synthetic", **kw)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("name, value", BAD_ENV_KWARGS, ids=[f"{n}={v!r}" for n, v in BAD_ENV_KWARGS])
def test_env_refuses_bad_keyword_naming_it(env_id, name, value):
    with pytest.raises(ValueError, match=f"{name}="):
        env = _make(env_id, **{name: value})
        env.reset(seed=0)  # (a check deferred to reset would still be before any step)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("initial", [[1.5], [-1], [10**6], ["3"], [np.float64(2.0)]])
def test_env_reset_refuses_a_non_index_initial_sampling_set(env_id, initial):
    env = _make(env_id)
    with pytest.raises(ValueError, match="initial_sampling_set"):
        env.reset(seed=0, options={"initial_sampling_set": initial})


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("options", ["x", ["scenario_seed"], 3])
def test_env_reset_refuses_options_that_are_not_a_dict(env_id, options):
    env = _make(env_id)
    with pytest.raises(ValueError, match=r"^options=.*must be a dict"):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_huge_but_finite_exponent_draws_valid_images(env_id):
    """A retrieval exponent of 1e300 per word (products finite) makes the multinomial a
    near-delta; every draw must still be a valid repository index, counted once."""
    env = _make(env_id, temperature=1e300, per_word=True)
    obs, info = env.reset(seed=0)
    size = info["sampling_set_size"]
    obs, r, term, trunc, info = env.step(env.unwrapped.paper_action(None, None))
    added = np.asarray(info["added"], dtype=np.int64)
    removed = np.asarray(info["removed"], dtype=np.int64)
    assert np.isfinite(r) and added.size > 0 and (added >= 0).all()
    assert len(set(added.tolist())) == added.size
    assert info["sampling_set_size"] == size + added.size - removed.size  # each image counted once


@pytest.mark.parametrize("kwargs, name", [
    ({"scenario_seeds": "x-y", "source": "synthetic"}, "scenario_seeds"),
    ({"scenario_seeds": "0-2000000", "source": "synthetic"}, "scenario_seeds=.*at most 10,000"),
    ({"source": "folder"}, "repository"),
    ({"source": "folder", "repository": "/nonexistent/selfhelp", "route": "/nonexistent/selfhelp"}, "repository"),
    ({"source": "nope"}, "source"),
], ids=["seeds", "many-seeds", "folder-missing", "folder-nonexistent", "source"])
def test_env_v1_pool_and_folder_arguments_are_named(kwargs, name):
    import warnings

    import gymnasium as gym

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        with pytest.raises(ValueError, match=name):
            gym.make("SelfHelp/SamplingSet-v1", preset="tiny", **kwargs).reset(seed=0)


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
# a full output disk: results first and atomically, figures after; one line naming the file; no
# partial file; no results.json beside another run's files


@pytest.fixture
def filling_disk(monkeypatch):
    """``fill(folder, fails)``: files opened for writing under ``folder`` whose name ``fails(name)``
    accepts hit ENOSPC half-way through their first write (the bytes before it land, as on a
    real disk); every other file is written normally."""
    import builtins
    import errno

    real_open = builtins.open

    class Filling:
        def __init__(self, f):
            self._f = f

        def write(self, data):
            self._f.write(data[: len(data) // 2])
            self._f.flush()
            raise OSError(errno.ENOSPC, "No space left on device")

        def __getattr__(self, name):
            return getattr(self._f, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self._f.close()

    def fill(folder, fails):
        def fake_open(file, mode="r", *args, **kwargs):
            f = real_open(file, mode, *args, **kwargs)
            path = Path(os.fspath(file)) if isinstance(file, (str, os.PathLike)) else None
            if path is not None and any(c in mode for c in "wxa") and str(path).startswith(str(folder)) \
                    and fails(path.name):
                return Filling(f)
            return f

        monkeypatch.setattr(builtins, "open", fake_open)

    return fill


def _earlier_run(out: Path) -> dict[str, bytes]:
    """An earlier run's files in ``out``: its results.json lists its figures."""
    out.mkdir(parents=True)
    files = {"results.json": json.dumps({"command": "earlier", "figures": ["fig_old.png", "fig8_pr_curves.png"]}).encode(),
             "report.md": b"# earlier\n", "fig_old.png": b"old png", "fig8_pr_curves.png": b"old png 8"}
    for name, data in files.items():
        (out / name).write_bytes(data)
    return files


_TINY_RUN = ["reproduce", "--preset", "tiny", "--seeds", "1", "--no-secondary", "--no-progress",
             "--random-repeats", "2", "--max-random-repeats", "2"]


@pytest.mark.tiny_scenario
@pytest.mark.parametrize("full_from", ["results", "figures", "fig8"])
def test_a_full_output_disk_names_the_file_and_leaves_no_mixed_folder(full_from, request, tiny_cache, tmp_path,
                                                                      filling_disk, capsys, caplog):
    request.getfixturevalue("tiny_scenario")  # the scenario is in tiny_cache: the run only loads it
    out = tmp_path / "out"
    earlier = _earlier_run(out)
    if full_from == "results":  # nothing fits
        filling_disk(out, lambda name: True)
    elif full_from == "figures":  # results.json and report.md fit, the figures do not
        filling_disk(out, lambda name: ".png" in name)
    else:  # one figure does not fit (a file-size limit: the biggest), the others do
        filling_disk(out, lambda name: "fig8" in name)
    with caplog.at_level("WARNING"):
        rc = cli.main([*_TINY_RUN, "--out", str(out), "--cache-dir", str(tiny_cache)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 1 and len(err) == 1, err
    assert not [r for r in caplog.records if r.levelname in ("ERROR", "CRITICAL")], caplog.text
    files = {p.name: p.read_bytes() for p in out.iterdir()}
    assert not [n for n in files if n.startswith(".")], files.keys()  # no temporary left
    if full_from == "results":
        assert "No space left" in err[0] and str(out / "results.json") in err[0] and "nothing of this run" in err[0]
        assert files == earlier  # the earlier run is untouched
    else:  # results.json and report.md list only the figures written, and say which were not
        res, report = json.loads(files["results.json"]), files["report.md"].decode()
        missing = res["figures_not_written"]
        assert res["command"].startswith("selfhelp reproduce") and set(missing.values()) == {"No space left on device"}
        assert sorted(files) == sorted(["report.md", "results.json", *res["figures"]])  # no partial PNG, no earlier one
        if full_from == "figures":
            assert res["figures"] == [] and len(missing) >= 5 and "![" not in report
        else:
            assert list(missing) == ["fig8_pr_curves.png"] and len(res["figures"]) >= 4
            assert all(f"![{n}]({n})" in report for n in res["figures"]) and "![fig8" not in report
        assert all(f"- `{n}`: No space left" in report for n in missing)
        first = next(iter(missing))
        assert str(out / first) in err[0] and f"{len(missing)} figures not written" in err[0], err
        assert "list them as not written" in err[0], err


def test_reproduce_refuses_a_nearly_full_disk_before_any_work(tmp_path, capsys, monkeypatch):
    """The writability probe creates an empty file, which a full disk allows; the free space is checked too."""
    import shutil

    from selfhelp_env.scenario import Scenario

    monkeypatch.setattr(Scenario, "build", lambda *a, **k: pytest.fail("work started before the checks"))
    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(100 * 2**30, 100 * 2**30, 2**20))
    out = tmp_path / "out"
    assert cli.main([*_TINY_RUN, "--out", str(out), "--cache-dir", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out=" in err[0] and "1.0 MiB free" in err[0] and "16 MiB" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------------------
# interrupts and a killed parent: one line and exit 130; no worker or resource tracker outlives
# its parent


def _live_processes() -> dict[int, tuple[int, str]]:
    """``{pid: (parent pid, command line)}`` of the live processes (from ``/proc``)."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if fields[0] != "Z":
            out[int(d.name)] = (int(fields[1]), cmd)
    return out


def _children(pid: int) -> dict[int, str]:
    """``{pid: command line}`` of the live child processes of ``pid``."""
    return {p: cmd for p, (ppid, cmd) in _live_processes().items() if ppid == pid}


def _alive(pids) -> list[int]:
    alive = []
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text()
        except OSError:
            continue
        if state[state.rindex(")") + 2] != "Z":
            alive.append(p)
    return alive


def _build_with_workers(tmp_path):
    """``selfhelp build --workers 2`` on tiny into an empty cache, in its own process group, once
    both spawned workers exist: ``(process, {pid: command line} of its children)``."""
    import time

    root = str(Path(__file__).resolve().parents[1])  # this checkout's package, whatever the working directory
    env = {**os.environ, "SELFHELP_CACHE": str(tmp_path / "cache"), "MUJOCO_GL": "egl",
           "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    import signal

    # SIGINT at its default in the build, as in a terminal, even when the suite itself runs as a
    # background job (whose shell starts it with SIGINT ignored, which Python keeps ignored)
    proc = subprocess.Popen([sys.executable, "-m", "selfhelp_env.cli", "build", "--preset", "tiny", "--seeds", "0",
                             "--workers", "2", "--cache-dir", str(tmp_path / "cache")], env=env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        kids = _children(proc.pid)
        if sum("spawn_main" in c for c in kids.values()) >= 2:
            time.sleep(0.3)  # the workers are still starting (importing the package)
            return proc, _children(proc.pid)
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    proc.kill()
    pytest.fail(f"no two spawned workers appeared: rc {proc.poll()}, {proc.communicate()[1][-2000:]}")


def _gone_within(pids, seconds: float) -> list[int]:
    import time

    deadline = time.monotonic() + seconds
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    return _alive(pids)


def test_kill_9_of_the_parent_ends_its_workers_and_resource_tracker(tmp_path):
    import signal

    proc, kids = _build_with_workers(tmp_path)
    assert any("resource_tracker" in c for c in kids.values()), kids
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    left = _gone_within(kids, 5.0)
    for p in left:  # do not leave them behind on failure
        os.kill(p, signal.SIGKILL)
    assert not left, {p: kids[p] for p in left}


def test_ctrl_c_prints_one_line_and_exits_130(tmp_path):
    import signal

    proc, kids = _build_with_workers(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole process group
    try:
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    left = _gone_within(kids, 5.0)
    for p in left:
        os.kill(p, signal.SIGKILL)
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip()]
    assert proc.returncode == 130, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert [ln for ln in lines if "interrupted" in ln] == [lines[-1]] and lines[-1].startswith("selfhelp build: "), lines
    assert not left, {p: kids[p] for p in left}


# ----------------------------------------------------------------------------------------------
# compare --constant FILE: the file is checked whole, naming the flag and the file


def _constant_file(path: Path, **changes) -> Path:
    from selfhelp_env.agents.policies import ConstantChoice

    d = ConstantChoice(5, 2, "SelfHelp/SamplingSet-v1", {"preset": "tiny"}, (0, 1), 2).to_dict()
    d.update(changes)
    for k in [k for k, v in changes.items() if v is None]:
        del d[k]
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize("changes, why", [
    ({}, None),
    ({"k": "5"}, "k='5'"),
    ({"train_seeds": None}, "missing keys train_seeds"),
    ({"seeds": [0]}, "unknown keys seeds"),
    ({"train_seeds": [1000]}, r"tuned on held-out scenarios \[1000\]"),
    ({"n": 10_000}, "n=10000 exceeds"),
    ({"grid_return": {"1,1": "x"}}, "grid_return"),
    ({"env_id": "SelfHelp/SamplingSet-v2"}, "tuned for SelfHelp/SamplingSet-v2; allowed: a constant tuned for "
                                            "SelfHelp/SamplingSet-v1"),
    ({"env_kwargs": {"preset": "small"}}, r"tuned with preset='small' \(here 'tiny'\)"),
    ({"env_kwargs": {"preset": "tiny", "budget": 7}}, r"tuned with budget=7 \(here 50\)"),
    ({"env_kwargs": {"preset": "tiny", "action_mode": "select", "cache_dir": "/elsewhere"}}, "action_mode='select'"),
], ids=["valid", "k-string", "missing", "unknown", "held-out", "n-too-large", "grid", "other-env", "other-preset",
        "other-budget", "other-mode"])
def test_constant_file_is_checked_whole(tmp_path, changes, why):
    from selfhelp_env.agents._cli import check_constant_file

    path = _constant_file(tmp_path / "c.json", **changes)
    kw = {"preset": "tiny", "source": "synthetic", "action_mode": "counts", "cache_dir": None}
    if why is None:
        assert check_constant_file("--constant", path, [1000, 1001], kw).train_seeds == (0, 1)
        return
    with pytest.raises(ValueError, match=f"^--constant='{re.escape(str(path))}'.*{why}"):
        check_constant_file("--constant", path, [1000, 1001], kw)


# ----------------------------------------------------------------------------------------------
# every JSON, text and image file the package writes goes through _io (atomic, strict JSON)

#: modules with a write of their own: the cache (its own commit protocol), _io itself, and a
#: module whose record is still written with Path.write_text (to move to _io.write_json_atomic)
_OWN_WRITES = {"selfhelp_env/_io.py", "selfhelp_env/cache.py"}


def test_package_files_are_written_through_io():
    import ast

    root = Path(__file__).resolve().parents[1]
    found = []
    for path in sorted((root / "selfhelp_env").rglob("*.py")):
        rel = str(path.relative_to(root))
        if rel in _OWN_WRITES:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                f = node.func
                direct = f.attr in ("write_text", "write_bytes", "imwrite")
                dump = f.attr == "dump" and isinstance(f.value, ast.Name) and f.value.id == "json"
                figure = f.attr == "savefig" and not (  # drawing into an in-memory buffer is not a write
                    node.args and isinstance(node.args[0], ast.Name) and node.args[0].id == "buf")
                if direct or dump or figure:
                    found.append(f"{rel}:{node.lineno} {f.attr}")
    assert not found, "writes that bypass selfhelp_env._io: " + ", ".join(found)


# ----------------------------------------------------------------------------------------------
# no meaningless success: a route without a ground-truth loop closure is refused, one with few
# is warned about, wherever a scenario is built


def _image_folder(path: Path, n: int = 12, mask=None, poses=None) -> Path:
    """A folder of ``n`` synthetic JPEG images, with an optional GroundTruth mask or poses.csv rows
    ``(x, y, yaw)``."""
    import cv2

    from selfhelp_env.vision import synthetic_images

    path.mkdir(parents=True)
    for k, im in enumerate(synthetic_images(n, 48, 64, seed=1)):
        cv2.imwrite(str(path / f"{k:03d}.jpg"), im[:, :, ::-1])
    if mask is not None:
        np.savetxt(path / "CityGroundTruth.txt", mask, fmt="%g")
    if poses is not None:
        (path / "poses.csv").write_text("file,x,y,yaw\n" + "".join(
            f"{k:03d}.jpg,{x},{y},{yaw}\n" for k, (x, y, yaw) in enumerate(poses)))
    return path


def _straight_drive(n: int = 12, spacing: float = 20.0):
    return [(k * spacing, 0.0, 0.0) for k in range(n)]


@pytest.mark.parametrize("route, names", [
    ("mask", r"CityGroundTruth\.txt: no ground-truth loop closure: the mask's entries equal to 1"),
    ("poses", r"poses\.csv: no ground-truth loop closure: pairs of cameras closer than gt_radius=3 m"),
])
def test_reproduce_refuses_a_route_without_loop_closures(route, names, tmp_path, capsys):
    repo = _image_folder(tmp_path / "repo")
    kw = {"mask": np.zeros((12, 12))} if route == "mask" else {"poses": _straight_drive()}  # 20 m apart: none within 3 m
    bad = _image_folder(tmp_path / "route", **kw)
    out = tmp_path / "out"
    rc = cli.main(["reproduce", "--preset", "tiny", "--repository", str(repo), "--route", str(bad), "--out", str(out),
                   "--no-figures", "--no-secondary", "--no-progress", "--cache-dir", str(tmp_path / "cache")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert re.search(f"route: .*{names}.*every precision and recall would be 0 %", err[0]), err[0]
    assert not out.exists()


def test_a_route_with_few_loop_closures_is_scored_with_a_warning(tmp_path, caplog):
    from selfhelp_env.world import WorldConfig, load_collections
    from selfhelp_env.world.groundtruth import FEW_LOOP_CLOSURES

    poses = _straight_drive()
    poses[9] = (poses[2][0] + 1.0, 0.0, 0.0)  # image 9 revisits image 2: 1 m away, same heading
    sets = load_collections(WorldConfig.from_preset("tiny", layout="towns"), _image_folder(tmp_path / "repo"),
                            _image_folder(tmp_path / "route", poses=poses))
    assert sets["route"].gt_pairs.tolist() == [[9, 2]]
    assert "only 1 ground-truth loop closures" in caplog.text and f"fewer than {FEW_LOOP_CLOSURES}" in caplog.text


@pytest.mark.tiny_scenario
@pytest.mark.parametrize("pairs, why", [([], "no ground-truth loop closure more than exclude_window=3"),
                                        ([[5, 4], [9, 7]], r"no ground-truth .* \(2 pairs, all within the window\)")],
                         ids=["none", "within-the-window"])
def test_scenarios_refuse_a_route_without_loop_closures(request, pairs, why, monkeypatch):
    """Scenario.from_images (any image sets) and build_journey (the journeys world) check the route."""
    import dataclasses

    from selfhelp_env import vision
    from selfhelp_env.scenario import Scenario, journey
    from selfhelp_env.scenario.repository import repository_key

    scn = request.getfixturevalue("tiny_scenario")
    route = dataclasses.replace(scn.route, gt_pairs=np.asarray(pairs, np.int64).reshape(-1, 2))
    monkeypatch.setattr(vision, "build_vocabulary", lambda *a, **k: pytest.fail("work started before the check"))
    with pytest.raises(ValueError, match=f"^route 'citycentre': {why}"):
        Scenario.from_images(scn.config, scn.repository, route)
    monkeypatch.setattr(journey, "render_world", lambda *a, **k: route)
    monkeypatch.setattr(vision, "build_bags", lambda *a, **k: pytest.fail("work started before the check"))
    repository = type("Repository", (), {"key": repository_key(scn.config)})()
    with pytest.raises(ValueError, match=f"^journey 0: {why}.*gt_radius=3 m"):
        journey.build_journey(scn.config, repository)


def test_a_mask_beside_poses_says_which_gives_the_ground_truth(tmp_path, caplog):
    from selfhelp_env.world import ImageSet

    mask = np.zeros((12, 12))
    mask[8, 2] = 1
    d = _image_folder(tmp_path / "route", mask=mask, poses=_straight_drive())
    s = ImageSet.from_folder(d, size=(64, 48), require_ground_truth=True)
    assert s.gt_pairs.tolist() == [[8, 2]] and s.positions[3, 0] == 60.0  # the mask's pairs, the poses' positions
    assert re.search(r"both the mask .*CityGroundTruth\.txt and poses\.csv: the ground truth comes from the mask",
                     caplog.text), caplog.text


# ----------------------------------------------------------------------------------------------
# image folders as the Oxford pages and spreadsheets give them; messages a CLI user can act on


def test_a_table_in_both_formats_is_read_once_when_they_agree(tmp_path):
    import scipy.io

    from selfhelp_env.world import ImageSet

    mask = np.zeros((12, 12))
    mask[8, 2] = mask[10, 3] = 1
    xy = np.column_stack([np.arange(12) * 1.5, np.arange(12) * -0.25])
    d = _image_folder(tmp_path / "CityCentre", mask=mask)
    scipy.io.savemat(d / "CityGroundTruth.mat", {"truth": mask})
    np.savetxt(d / "ImageCollectionCoordinates.txt", xy, fmt="%.6f")
    scipy.io.savemat(d / "ImageCollectionCoordinates.mat", {"gps": xy.T})  # 2 x N, as a .mat may hold it
    s = ImageSet.from_folder(d, size=(64, 48))
    assert s.gt_pairs.tolist() == [[8, 2], [10, 3]] and np.allclose(s.positions[:, :2], xy)
    np.savetxt(d / "CityGroundTruth.txt", np.eye(12), fmt="%g")  # now they disagree
    with pytest.raises(ValueError, match=r"GroundTruth files CityGroundTruth\.mat \(12, 12\) and CityGroundTruth\.txt "
                                         r"\(12, 12\) disagree"):
        ImageSet.from_folder(d, size=(64, 48))


def test_a_poses_csv_with_a_byte_order_mark_is_read(tmp_path):
    from selfhelp_env.world import ImageSet

    poses = _straight_drive()
    poses[9] = (poses[2][0] + 1.0, 0.0, 0.0)
    d = _image_folder(tmp_path / "route", poses=poses)
    (d / "poses.csv").write_text("\ufeff" + (d / "poses.csv").read_text(), encoding="utf-8")
    assert ImageSet.from_folder(d, size=(64, 48)).gt_pairs.tolist() == [[9, 2]]


def test_a_broken_symlink_image_is_reported_before_decoding(tmp_path, monkeypatch):
    from selfhelp_env.world import ImageSet
    from selfhelp_env.world import folder as fd

    d = _image_folder(tmp_path / "repo")
    (d / "012.jpg").symlink_to(tmp_path / "gone.jpg")
    monkeypatch.setattr(fd, "decode_images", lambda *a, **k: pytest.fail("decoding started before the check"))
    with pytest.raises(ValueError, match=r"012\.jpg: a broken symbolic link \(to '.*gone\.jpg'\)"):
        ImageSet.from_folder(d, size=(64, 48))


def test_the_same_folder_as_repository_and_route_is_warned_about(tmp_path, caplog):
    from selfhelp_env.world import WorldConfig, load_collections

    mask = np.zeros((12, 12))
    mask[8, 2] = 1
    d = _image_folder(tmp_path / "both", mask=mask)
    load_collections(WorldConfig.from_preset("tiny", layout="towns"), d, tmp_path / "both" / ".." / "both")
    assert re.search(r"repository and route are the same folder .*both: its images play both roles", caplog.text)


@pytest.mark.parametrize("case, expected", [
    ("empty topics set", r"^--topics-set: .*no images found"),
    ("one-image repository", r"^--repository: .*repo: 1 image; allowed: at least 2 images$"),
    ("route without ground truth", r"^--route: .*no ground truth.*allowed: one of them in the folder \(from Python: "),
    ("two image sub-folders", r"^--repository: .*several sub-folders with images .*allowed: images at the top or in "
                              r"one sub-folder \(from Python: "),
])
def test_folder_errors_name_the_flag_and_suggest_what_the_cli_can_do(case, expected, tmp_path, capsys):
    mask = np.zeros((12, 12))
    mask[8, 2] = 1
    repo, route, topics = tmp_path / "repo", tmp_path / "route", tmp_path / "topics"
    _image_folder(repo, n=1 if case == "one-image repository" else 12)
    _image_folder(route, mask=None if case == "route without ground truth" else mask)
    topics.mkdir()
    if case != "empty topics set":
        _image_folder(topics / "a")
    if case == "two image sub-folders":
        for k in ("a", "b"):
            (repo / k).mkdir()
            for p in sorted(repo.glob("*.jpg")):
                (repo / k / p.name).write_bytes(p.read_bytes())
        for p in repo.glob("*.jpg"):
            p.unlink()
    rc = cli.main(["reproduce", "--preset", "tiny", "--repository", str(repo), "--route", str(route), "--topics-set",
                   str(topics), "--out", str(tmp_path / "out"), "--no-progress", "--cache-dir", str(tmp_path / "c")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    message = err[0].removeprefix("selfhelp reproduce: error: ")
    assert re.search(expected, message), message
    assert "college" not in message
    # a Python keyword is only ever suggested as such
    assert not re.search(r"\b(ground_truth|images|poses|coordinates|coordinate_columns|n_sections)=",
                         message.split("from Python")[0]), message


@pytest.mark.parametrize("path", [123, 1.5, ["a"]])
def test_prepare_folder_names_a_path_that_is_not_one(path):
    from selfhelp_env.world.folder import prepare_folder

    with pytest.raises(ValueError, match=r"^path=.* must be a folder path \(str or os\.PathLike\)"):
        prepare_folder(path)


# ----------------------------------------------------------------------------------------------
# the wheel: it ships the assets, and an installed copy runs from anywhere


@pytest.mark.tiny_scenario
def test_the_wheel_installs_and_runs_reproduce_outside_the_checkout(request, tiny_cache, tmp_path):
    """Build the wheel of this checkout's tracked files (no isolated build environment, nothing
    downloaded), install it alone into a folder, and run its ``selfhelp reproduce --preset tiny``
    from a folder outside the checkout, with only the installed copy of the package importable
    (dependencies from this environment) and the tiny scenario in the cache."""
    import shutil
    import zipfile

    request.getfixturevalue("tiny_scenario")
    root = Path(__file__).resolve().parents[1]
    tracked = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True, text=True, check=True)
    source = tmp_path / "source"
    for name in tracked.stdout.split("\0"):
        if name.split("/")[0] in ("selfhelp_env", "assets", "pyproject.toml", "setup.py", "README.md"):
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(root / name, source / name)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index", str(source), "-w",
                    str(tmp_path / "wheel")], check=True, capture_output=True, cwd=tmp_path)
    (wheel,) = (tmp_path / "wheel").glob("selfhelp_env-*.whl")
    listed = set(zipfile.ZipFile(wheel).namelist())
    expected = {n for n in tracked.stdout.split("\0") if n.startswith("selfhelp_env/") and n.endswith(".py")}
    expected |= {"selfhelp_env/" + n for n in tracked.stdout.split("\0") if n.startswith("assets/")}
    assert {"selfhelp_env/assets/districts.json", "selfhelp_env/assets/modules/bench.xml"} <= expected
    assert expected <= listed, sorted(expected - listed)
    assert {n.split("/")[0] for n in listed if not n.startswith("selfhelp_env-")} == {"selfhelp_env"}  # no agents/ etc.

    site = tmp_path / "site"
    subprocess.run([*pip, "install", "--no-deps", "--no-index", "--no-compile", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, cwd=tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("SELFHELP_ASSETS", "PYTHONPATH")}
    env.update(PYTHONPATH=str(site), MUJOCO_GL="egl", MPLBACKEND="Agg")
    where = subprocess.run([sys.executable, "-c", "import selfhelp_env; from selfhelp_env.world.styles import assets_dir; "
                            "print(selfhelp_env.__file__); print(assets_dir())"],
                           capture_output=True, text=True, cwd=elsewhere, env=env, check=True).stdout.split()
    assert all(Path(p).is_relative_to(site) for p in where), where  # the installed copy, not the checkout
    run = subprocess.run([str(site / "bin" / "selfhelp"), "reproduce", "--preset", "tiny", "--seeds", "1",
                          "--out", "out", "--cache-dir", str(tiny_cache), "--no-figures", "--no-secondary",
                          "--no-progress", "--random-repeats", "2", "--max-random-repeats", "2"],
                         capture_output=True, text=True, cwd=elsewhere, env=env, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    results = json.loads((elsewhere / "out" / "results.json").read_text())
    assert results["seeds"] == [0] and results["per_seed"][0]["n_gt_pairs"] > 0


def test_a_topics_set_sharing_a_folder_is_said_in_results_and_report(tmp_path):
    from selfhelp_env.experiment import reproduce

    (tmp_path / "repo").mkdir()
    (tmp_path / "route").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "repo")
    folders = reproduce.check_folders({"repository": str(tmp_path / "repo"), "route": str(tmp_path / "route"),
                                       "topics_set": str(tmp_path / "link")})
    assert reproduce.shared_folders(folders) == [["repository", "topics_set"]]
    assert reproduce.shared_folders({"repository": str(tmp_path / "repo"), "route": str(tmp_path / "route")}) == []
    with pytest.raises(ValueError, match="^--route=.*same folder as --repository="):
        reproduce.check_folders({"repository": str(tmp_path / "repo"), "route": str(tmp_path / "link") + "/"})


# ----------------------------------------------------------------------------------------------
# Ray: an address where nothing answers is refused at once, naming it; $RAY_ADDRESS is Ray's
# convention; a killed parent leaves no Ray daemon or agent behind

_RAY = importlib.util.find_spec("ray") is not None


def _selfhelp(args, env_extra=None, cwd=None, timeout=60):
    import time

    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "MUJOCO_GL": "egl", **(env_extra or {}),
           "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "selfhelp_env.cli", *args], env=env, cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)
    return proc, time.perf_counter() - t


@pytest.mark.skipif(not _RAY, reason="ray (the [dist] extra) is not installed")
@pytest.mark.parametrize("how", ["--ray ADDRESS", "RAY_ADDRESS"])
def test_a_ray_address_where_nothing_answers_fails_at_once_naming_it(how, tmp_path, ray_tmpdir):
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"127.0.0.1:{port}"
    args = ["build", "--preset", "tiny", "--seeds", "0", "--cache-dir", str(tmp_path / "cache"), "--ray"]
    if how == "RAY_ADDRESS":
        proc, took = _selfhelp(args, {"RAY_ADDRESS": address}, cwd=tmp_path)
    else:
        proc, took = _selfhelp([*args, address], cwd=tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr[-2000:]
    assert f"{address!r}: nothing answers at {address}" in lines[0] and "Connection refused" in lines[0], lines
    assert ("RAY_ADDRESS" in lines[0]) == (how == "RAY_ADDRESS") and "num_cpus" not in lines[0]
    assert took < 30 and sorted(p.name for p in tmp_path.iterdir()) == [], took


def test_check_ray_address_accepts_a_listener_and_refuses_what_is_not_an_address():
    import socket

    from selfhelp_env._workers import check_ray_address

    with socket.create_server(("127.0.0.1", 0)) as server:
        address = f"127.0.0.1:{server.getsockname()[1]}"
        assert check_ray_address("--ray", address) == address
        assert check_ray_address("--ray", f"ray://{address}") == f"ray://{address}"
    assert check_ray_address("--ray", "auto") == "auto"
    for bad in ("nohost", "host:", ":6379", "host:0", "host:70000", "host:x"):
        with pytest.raises(ValueError, match=f"^--ray={bad!r} is not a cluster address"):
            check_ray_address("--ray", bad)


def _descendants(pid: int) -> dict[int, str]:
    out, todo = {}, [pid]
    while todo:
        kids = _children(todo.pop())
        out.update(kids)
        todo.extend(kids)
    return out


def _ray_session_processes(driver: int) -> dict[int, str]:
    """``{pid: command line}`` of the live processes of the Ray session that ``driver`` started:
    those naming its folder (Ray names it after its driver's pid) in their command line or an open
    file (an agent renames itself but keeps its logs open)."""
    import re

    pattern = re.compile(rf"session_[0-9_-]+_{driver}\b")

    def in_session(pid: int, cmd: str) -> bool:
        try:
            files = [os.readlink(f) for f in Path(f"/proc/{pid}/fd").iterdir()]
        except OSError:
            files = []
        return any(pattern.search(text) for text in [cmd, *files])

    return {p: c for p, (_, c) in _live_processes().items() if in_session(p, c)}


@pytest.mark.skipif(not _RAY, reason="ray (the [dist] extra) is not installed")
@pytest.mark.parametrize("when", ["agents up", "raylet just started"])
def test_kill_9_of_a_local_ray_builds_parent_ends_every_ray_process(when, tmp_path, ray_tmpdir):
    import signal
    import time

    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "MUJOCO_GL": "egl",
           "PYTHONPATH": os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])}
    proc = subprocess.Popen([sys.executable, "-m", "selfhelp_env.cli", "build", "--preset", "tiny", "--seeds", "0",
                             "--ray", "--workers", "1", "--cache-dir", str(tmp_path / "cache")], env=env, cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    wanted = ("raylet",) if when == "raylet just started" else ("raylet", "gcs_server", "DashboardAgent",
                                                                "RuntimeEnvAgent")
    try:  # kill at once when they appear: processes started a moment before the kill are ended too
        deadline, kids = time.monotonic() + 120, {}
        while time.monotonic() < deadline and proc.poll() is None:
            kids = _descendants(proc.pid)
            text = " ".join(kids.values())
            if all(name in text for name in wanted):
                break
            time.sleep(0.02)
        else:
            pytest.fail(f"Ray's processes did not all appear: rc {proc.poll()}, {sorted(kids.values())}")
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # the parent alone, as the OOM killer does
        proc.wait(timeout=10)
    left = _gone_within(kids, 10.0)
    late = _ray_session_processes(proc.pid)  # also those started after the last look
    for p in {*left, *late}:
        os.kill(p, signal.SIGKILL)
    assert not left and not late, ({p: kids[p] for p in left}, late)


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
