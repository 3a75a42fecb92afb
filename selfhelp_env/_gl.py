"""The OpenGL backend choice and the fork guard: the one place that decides how MuJoCo renders.

:func:`configure` (called on ``import selfhelp_env``, before anything imports mujoco) sets
``MUJOCO_GL=egl`` (off-screen CPU rendering with Mesa llvmpipe) unless the user chose a backend;
an empty ``MUJOCO_GL=""`` counts as unset. With EGL it also sets ``PYOPENGL_PLATFORM=egl``.

:func:`check_fork` raises instead of hanging: Mesa deadlocks when a forked child of a process that
had created a GL context (anyone's: this package's renderer or the user's ``mujoco.Renderer``)
creates or uses one. Two signs are read, neither needs the parent's cooperation:

- an ``os.register_at_fork`` hook notes in the child whether a Mesa driver was mapped at the fork
  (works when this module was imported before the fork, e.g. by ``import selfhelp_env``);
- a Mesa driver (``*_dri.so``, ``libgallium``, ``libOSMesa``) is mapped in this process but its
  llvmpipe worker threads are gone: threads do not survive ``fork``, the mapped driver does.

Not detectable: a hardware (non-llvmpipe) driver in a parent that imported neither this package
nor this module before forking; ``LP_NUM_THREADS=0`` disables the thread sign.
"""

from __future__ import annotations

import glob
import os

BACKENDS = ("egl", "osmesa", "glfw")
_DRIVER_MARKS = ("/dri/", "libgallium", "libOSMesa")

_IMPORT_PID = os.getpid()
_FORKED_WITH_GL = False  # set in a forked child whose parent had a GL driver mapped


def configure() -> str:
    """Choose the MuJoCo GL backend (``egl`` unless ``MUJOCO_GL`` names one; ``""`` = unset)."""
    backend = os.environ.get("MUJOCO_GL", "").strip()
    if not backend:
        backend = "egl"
        os.environ["MUJOCO_GL"] = backend
    if backend == "egl" and not os.environ.get("PYOPENGL_PLATFORM", "").strip():
        os.environ["PYOPENGL_PLATFORM"] = "egl"
    return backend


def _driver_mapped() -> bool:
    try:
        with open("/proc/self/maps") as f:
            return any(mark in line for line in f for mark in _DRIVER_MARKS)
    except OSError:  # not Linux: nothing to read
        return False


def _llvmpipe_threads() -> int:
    n = 0
    for comm in glob.glob("/proc/self/task/*/comm"):
        try:
            with open(comm) as f:
                n += f.read().startswith("llvmpipe")
        except OSError:
            continue
    return n


def _after_fork_in_child() -> None:
    global _FORKED_WITH_GL
    _FORKED_WITH_GL = _FORKED_WITH_GL or _driver_mapped()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def inherited_context() -> str | None:
    """Why this process must not render (a forked child of a process with a GL context), or
    ``None`` if nothing says so."""
    if _FORKED_WITH_GL:
        return (f"this process (pid {os.getpid()}) was forked from a process that had created an OpenGL context "
                "(a Mesa driver was loaded at the fork)")
    if os.environ.get("LP_NUM_THREADS", "").strip() != "0" and _driver_mapped() and _llvmpipe_threads() == 0:
        return (f"this process (pid {os.getpid()}) has a Mesa GL driver loaded but none of its llvmpipe threads: "
                "it was forked from a process that had created an OpenGL context")
    return None


_CHECKED_PID: int | None = None  # the process whose check passed (a per-frame check stays cheap)


def check_fork() -> None:
    """Raise ``RuntimeError`` if rendering here would hang Mesa (see the module docstring). The
    answer is remembered per process id, so a forked child checks again."""
    global _CHECKED_PID
    if _CHECKED_PID == os.getpid():
        return
    why = inherited_context()
    if why is not None:
        raise RuntimeError(
            f"selfhelp_env: {why}; rendering here would hang Mesa forever. Start rendering workers with the "
            "'spawn' or 'forkserver' start method, e.g. multiprocessing.get_context('spawn').Pool(...) or "
            "concurrent.futures.ProcessPoolExecutor(mp_context=multiprocessing.get_context('spawn')). "
            "(Not detectable: a hardware GL driver in a parent that forked before importing selfhelp_env.)")
    _CHECKED_PID = os.getpid()
