"""selfhelp_env.cli: the help text, one-line argument errors, and every command driven with bad
arguments in a child interpreter (one for all commands, so that no world is ever rendered in the
test process). Each case must exit with status 2 within a second, print exactly one line naming
the argument, and create no file or folder."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from selfhelp_env import cli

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
