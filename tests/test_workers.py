"""selfhelp_env._workers: Ctrl-C and a killed parent (one line and exit 130; no worker or resource
tracker outlives its parent), Ray addresses checked at once, and the local Ray session reaped when
its parent is killed."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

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
