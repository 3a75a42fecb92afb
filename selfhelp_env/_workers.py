"""Independent tasks run in parallel: in spawned worker processes, or as Ray tasks.

:func:`run_tasks` calls ``fn(*args)`` for every ``args`` of ``tasks`` and returns the results in
task order; a task that raises does not stop the others, and :class:`TasksFailed` then names every
failed task (index and error) after the others finished. The function must be importable by name
(a module-level function of the package), because the workers are fresh interpreters: MuJoCo's GL
context must never cross a ``fork``.

- ``workers=1`` runs the tasks in this process, in order.
- Otherwise ``workers`` processes are started with the ``spawn`` method. Each uses ``cpus //
  workers`` BLAS, OpenMP, numba, OpenCV and faiss threads, and watches its parent: when the parent
  dies (even by ``kill -9``), the worker exits within a second instead of living on. Workers
  ignore ``SIGINT`` (a Ctrl-C reaches the whole process group): the caller gets the
  ``KeyboardInterrupt`` and stops them (or any other exception that leaves ``run_tasks``) at once,
  without waiting for their tasks.
- ``ray=True`` (or a cluster ``address``) submits the tasks to Ray instead: a local instance with
  ``workers`` CPUs by default, or the cluster at ``address`` (``ray start --head`` there, workers
  joined with ``ray start --address``); each task asks for one CPU and runs with one BLAS, OpenMP,
  OpenCV and faiss thread (Ray sets the first two, the task the others). An instance this call
  starts is shut down at the end; several calls share one inside :func:`ray_instance`. Without an
  ``address``, ``$RAY_ADDRESS`` (Ray's own convention) names the cluster if set. A local instance
  has no dashboard, and a reaper process ends its daemons and agents when this process dies (even
  by ``kill -9``: Ray's agents would otherwise linger for minutes retrying the dead GCS).
  :func:`check_ray_address` refuses an address where nothing answers, before any work.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

log = logging.getLogger(__name__)

#: Thread-count variables a spawned worker inherits (set only when the caller has not set them).
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")

__all__ = ["THREAD_VARS", "TasksFailed", "check_ray_address", "ray_instance", "run_tasks"]

#: seconds :func:`check_ray_address` waits for a TCP connection to a cluster address
CONNECT_TIMEOUT_S = 5.0


class TasksFailed(RuntimeError):
    """Some tasks raised; ``failures`` maps each failed task's index to its exception and
    ``results`` holds the other tasks' results (``None`` for the failed ones)."""

    def __init__(self, failures: dict[int, BaseException], results: list[Any]) -> None:
        self.failures, self.results = failures, results
        first = failures[min(failures)]
        super().__init__(f"{len(failures)} of {len(results)} tasks failed (tasks {sorted(failures)}); "
                         f"first error: {type(first).__name__}: {first}")


def peak_rss_mb(children: bool = False) -> float:
    """The peak resident set so far, in MiB (Linux reports KiB): of this process, or with
    ``children`` of the largest of its finished child processes (e.g. spawned workers)."""
    who = resource.RUSAGE_CHILDREN if children else resource.RUSAGE_SELF
    return resource.getrusage(who).ru_maxrss / 1024.0


def _watch_parent(parent: int) -> None:
    while True:
        if os.getppid() != parent:  # re-parented: the parent died
            os._exit(1)
        time.sleep(0.5)


def _worker_init(threads: int, parent: int) -> None:
    """Thread counts of a spawned worker and the watchdog that ends it with its parent; the
    parent alone handles Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="parent-watch").start()
    _library_threads(threads)


def _ray_task(fn: Callable[..., Any], *args: Any) -> Any:
    """A Ray task: ``fn(*args)`` with one OpenCV and faiss thread (the task's one CPU)."""
    _library_threads(1)
    return fn(*args)


def _library_threads(threads: int) -> None:
    """OpenCV's and faiss' thread counts (they keep their own pools; loaded here if installed)."""
    try:
        import cv2

        cv2.setNumThreads(threads)
    except ImportError:
        pass
    try:
        import faiss

        faiss.omp_set_num_threads(threads)
    except ImportError:
        pass


def _progress_bar(total: int, desc: str | None):
    if desc is None:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="task")


def run_tasks(fn: Callable[..., Any], tasks: Sequence[tuple], workers: int = 1, *, ray: bool = False,
              address: str | None = None, desc: str | None = None) -> list[Any]:
    """``[fn(*args) for args in tasks]``, ``workers`` at a time (see the module docstring); ``desc``
    shows a progress bar with that label. Raises :class:`TasksFailed` if any task raised."""
    tasks = [tuple(t) for t in tasks]
    if not tasks:  # (no Ray instance or worker started for nothing)
        return []
    results: list[Any] = [None] * len(tasks)
    failures: dict[int, BaseException] = {}
    bar = _progress_bar(len(tasks), desc)
    try:
        if ray or address:
            _run_ray(fn, tasks, workers, address, results, failures, bar)
        elif workers <= 1 or len(tasks) <= 1:
            for i, args in enumerate(tasks):
                try:
                    results[i] = fn(*args)
                except Exception as exc:  # keep going; every failure is reported at the end
                    failures[i] = exc
                    log.error("task %d of %s failed: %s: %s", i, fn.__name__, type(exc).__name__, exc)
                if bar is not None:
                    bar.update(1)
        else:
            _run_spawned(fn, tasks, workers, results, failures, bar)
    finally:
        if bar is not None:
            bar.close()
    if failures:
        raise TasksFailed(failures, results)
    return results


def _run_spawned(fn, tasks, workers, results, failures, bar) -> None:
    n = min(workers, len(tasks))
    threads = max(1, (os.cpu_count() or 1) // n)
    saved = {v: os.environ.get(v) for v in THREAD_VARS}
    for v in THREAD_VARS:
        os.environ.setdefault(v, str(threads))
    try:
        ex = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_init,
                                 initargs=(threads, os.getpid()))
        try:
            with _sigint_held():  # the workers start on the first submits; they inherit it
                futures = {ex.submit(fn, *args): i for i, args in enumerate(tasks)}
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    results[i] = fut.result()
                except Exception as exc:
                    failures[i] = exc
                    log.error("task %d of %s failed: %s: %s", i, fn.__name__, type(exc).__name__, exc)
                if bar is not None:
                    bar.update(1)
        except BaseException:  # an interrupt (or a failure of this loop): stop the workers now
            _stop(ex)
            raise
        ex.shutdown(wait=True)
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old


@contextlib.contextmanager
def _sigint_held():
    """``SIGINT`` blocked in this thread meanwhile: processes started meanwhile inherit the mask,
    so a Ctrl-C while a worker starts does not interrupt its start-up (the worker then ignores
    it), and a Ctrl-C that arrives meanwhile stays pending and interrupts this process when the
    block ends instead of being lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _stop(ex: ProcessPoolExecutor) -> None:
    """Terminate the executor's workers and drop its queued tasks, without waiting for them."""
    terminate = getattr(ex, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for proc in list((getattr(ex, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.terminate()
    ex.shutdown(wait=False, cancel_futures=True)


def check_ray_address(arg: str, address: str, timeout: float = CONNECT_TIMEOUT_S) -> str:
    """``address`` (``HOST:PORT`` or ``ray://HOST:PORT``) if something accepts a TCP connection
    there within ``timeout`` seconds, else ``ValueError`` naming ``arg`` and the address (Ray
    itself would retry for minutes). ``"auto"`` and ``"local"`` (Ray's words for the cluster this
    machine runs, or a new one) are not probed."""
    text = str(address).strip()
    if text in ("auto", "local"):
        return text
    host, sep, port = text.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ValueError(f"{arg}={address!r} is not a cluster address; allowed: HOST:PORT (or ray://HOST:PORT) of a "
                         f"running Ray head node, e.g. 10.0.0.5:6379")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        why = f"no answer within {timeout:g} s" if isinstance(exc, socket.timeout) else (exc.strerror or str(exc))
        raise ValueError(f"{arg}={address!r}: nothing answers at {host}:{port} ({why}); allowed: the address of a "
                         f"running Ray head node (`ray start --head` there prints it)") from None
    return text


#: the environment variable that marks the processes a local Ray instance starts (they inherit it)
REAPER_MARK_VARIABLE = "SELFHELP_RAY_OWNER"

#: the reaper of a local Ray instance: while the process ``argv[1]`` lives it waits; when that
#: process is gone it kills, until none is left, every process whose environment holds the entry
#: ``argv[2]`` (``REAPER_MARK_VARIABLE=mark``) or which holds a file of the Ray session that
#: process started (Ray names the session's folder after its driver's pid; an agent that renames
#: itself overwrites its environment but keeps its logs open), and every child of those. So all
#: of Ray's daemons, agents and workers are found, however late they started and whoever their
#: parent is now (the raylet ends with its driver and leaves its agents to init).
_REAPER = r"""
import os, re, signal, sys, time
parent, mark = int(sys.argv[1]), sys.argv[2].encode()
session = re.compile(rf"/session_[0-9_-]+_{parent}(/|$)")

def owned(pid):
    with open(f"/proc/{pid}/environ", "rb") as f:
        if mark in f.read().split(b"\0"):
            return True
    folder = f"/proc/{pid}/fd"
    links = [os.path.join(folder, fd) for fd in os.listdir(folder)] + [f"/proc/{pid}/cwd"]
    for link in links:
        try:
            if session.search(os.readlink(link)):
                return True
        except OSError:
            pass
    return False

def owned_and_below():
    parents, found = {}, set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        pid = int(entry)
        try:
            with open(f"/proc/{pid}/stat", "rb") as f:
                fields = f.read().rsplit(b")", 1)[1].split()
            if fields[0] == b"Z":
                continue
            parents[pid] = int(fields[1])
            if owned(pid):
                found.add(pid)
        except (OSError, IndexError, ValueError):
            pass
    todo = list(found)
    while todo:
        p = todo.pop()
        below = [pid for pid, ppid in parents.items() if ppid == p and pid not in found]
        found.update(below)
        todo.extend(below)
    return found

while True:
    try:
        os.kill(parent, 0)
        if os.getppid() != parent:
            break
    except OSError:
        break
    time.sleep(0.2)
for _ in range(50):
    found = owned_and_below()
    if not found:
        break
    for pid in found:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    time.sleep(0.1)
"""


def _start_reaper() -> tuple[subprocess.Popen, str] | None:
    """The reaper (:data:`_REAPER`) of the processes this process starts while
    :data:`REAPER_MARK_VARIABLE` holds the returned mark, as a child of this process in a session
    of its own (a Ctrl-C to this process group does not end it first); ``None`` where ``/proc`` is
    missing."""
    if not os.path.isdir("/proc"):
        return None
    mark = f"{os.getpid()}-{os.urandom(8).hex()}"
    reaper = subprocess.Popen([sys.executable, "-c", _REAPER, str(os.getpid()),
                               f"{REAPER_MARK_VARIABLE}={mark}"], stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    return reaper, mark


@contextlib.contextmanager
def ray_instance(workers: int = 1, address: str | None = None, enabled: bool = True):
    """Ray connected for the block (when ``enabled``): the cluster at ``address`` (default
    ``$RAY_ADDRESS`` if set), else a local instance with ``workers`` CPUs, no dashboard and a
    reaper that ends it if this process dies; an instance this call starts is shut down at the
    end, so the :func:`run_tasks` calls inside share it instead of starting one each."""
    if not enabled:
        yield
        return
    import ray

    address = address or os.environ.get("RAY_ADDRESS") or None
    started = not ray.is_initialized()
    reaper = None
    if started:
        if address:
            log.info("connecting to the Ray cluster at %s", address)
            ray.init(address=address, log_to_driver=False)
        else:
            reaper = _start_reaper()
            if reaper is not None:
                os.environ[REAPER_MARK_VARIABLE] = reaper[1]
            try:
                ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False)
            except BaseException:
                _stop_reaper(reaper)
                raise
    try:
        yield
    finally:
        if started:
            ray.shutdown()
            _stop_reaper(reaper)


def _stop_reaper(reaper: tuple[subprocess.Popen, str] | None) -> None:
    if reaper is not None:
        if os.environ.get(REAPER_MARK_VARIABLE) == reaper[1]:
            del os.environ[REAPER_MARK_VARIABLE]
        reaper[0].kill()
        reaper[0].wait()


def _run_ray(fn, tasks, workers, address, results, failures, bar) -> None:
    import ray

    with ray_instance(workers, address):
        remote = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
        refs = {remote.remote(fn, *args): i for i, args in enumerate(tasks)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            i = refs[done[0]]
            try:
                results[i] = ray.get(done[0])
            except Exception as exc:
                cause = getattr(exc, "cause", None) or exc
                failures[i] = cause
                log.error("task %d of %s failed: %s: %s", i, fn.__name__, type(cause).__name__, cause)
            if bar is not None:
                bar.update(1)
