"""No process outlives the command: children tied to their parent, SIGHUP handled as SIGTERM.

A child (a pool worker, a headless viewer) asks the kernel for SIGTERM when its parent dies
(Linux ``prctl(PR_SET_PDEATHSIG)``), so even a parent killed by SIGKILL, which runs no cleanup,
leaves none behind; elsewhere (no prctl) the parent's own cleanup is all there is. A command
stopped by SIGTERM or SIGHUP (how an ssh session ends) unwinds as an exception, `Stopped`, so
that every ``finally`` that ends a child runs, then exits 128 + the signal's number.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # imported where a pool is made: a command that makes none (compare) does
    # not pay multiprocessing's and the process pool's imports (~20 ms)
    import multiprocessing.context
    from concurrent.futures import Executor, ProcessPoolExecutor

PR_SET_PDEATHSIG = 1
"""prctl option: the signal the calling process gets when its parent thread dies (linux/prctl.h)."""

STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)
"""Signals that end a command the way SIGTERM does (SIGINT is Ctrl-C: KeyboardInterrupt)."""


def _prctl() -> Callable[..., int] | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


_PRCTL = _prctl()  # looked up before any fork: a preexec function only calls it


def die_with_parent(parent: int, sig: int = signal.SIGTERM) -> None:
    """In a child of process ``parent``: receive ``sig`` when the parent dies; if it died
    already (before this call), ``sig`` now. A no-op where prctl is missing."""
    if _PRCTL is None:
        return
    _PRCTL(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if os.getppid() != parent:
        os.kill(os.getpid(), sig)


def child_setup() -> Callable[[], None] | None:
    """A ``preexec_fn`` for `subprocess.Popen` that ties the child to this process (None where
    it cannot: then nothing runs between fork and exec)."""
    if _PRCTL is None:
        return None
    parent = os.getpid()
    return lambda: die_with_parent(parent)


class Stopped(BaseException):
    """SIGTERM or SIGHUP reached the command: unwinds like KeyboardInterrupt (not an Exception,
    so no ``except Exception`` swallows it)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.name = signal.Signals(signum).name
        super().__init__(f"stopped by {self.name}")


@contextmanager
def handling(signals: tuple[int, ...], handler: Callable[[int, Any], None]) -> Iterator[None]:
    """While inside, ``handler`` for each of ``signals``, the previous handlers back after; a
    no-op outside the main thread (only the main thread may set signal handlers)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextmanager
def stop_signals_raise() -> Iterator[None]:
    """While inside, SIGTERM and SIGHUP raise `Stopped` in the main thread (the previous
    handlers come back after; a no-op outside the main thread)."""

    def handler(signum: int, _frame: object) -> None:
        raise Stopped(signum)

    with handling(STOP_SIGNALS, handler):
        yield


def worker_init(parent: int) -> None:
    """A local pool worker's initializer: SIGINT left to the parent (Ctrl-C reaches the whole
    process group; the parent ends the pool), SIGTERM and SIGHUP at their defaults (a forked
    worker would otherwise inherit the parent's handlers), and death with process ``parent``.
    The pool must start its workers from the parent's main thread, which outlives them
    (PR_SET_PDEATHSIG follows the thread that forked)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_DFL)
    die_with_parent(parent)


def end_workers(ex: Executor) -> None:
    """Terminate the worker processes of a local pool that is being abandoned (a stopped
    command must not wait for, or leave behind, the tasks still running)."""
    terminate = getattr(ex, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for proc in list((getattr(ex, "_processes", None) or {}).values()):
        proc.terminate()
    for proc in list((getattr(ex, "_processes", None) or {}).values()):
        proc.join(5)


@contextmanager
def worker_pool(workers: int, **kwargs: Any) -> Iterator[ProcessPoolExecutor]:
    """A local process pool of ``workers`` (`worker_init`'s workers); left by an exception
    (Ctrl-C, `Stopped`), its workers are ended rather than waited for, and no future is
    cancelled first (Python 3.11's pool manager raises InvalidStateError in its thread for a
    cancelled future once its workers are gone)."""
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(workers, initializer=worker_init, initargs=(os.getpid(),), **kwargs)
    try:
        yield ex
    except BaseException:
        end_workers(ex)
        ex.shutdown(wait=True)
        raise
    ex.shutdown(wait=True)


def pool_context() -> multiprocessing.context.BaseContext | None:
    """How a local pool starts its workers: forked on Linux from a process running one thread
    (the workers start with this process's imports), else the platform's default (a fork of a
    multi-threaded process may deadlock). Workers from a fork server (Python 3.14's default on
    Linux) or spawned import the package again, each: ``python benchmarks/sweep_parts.py
    --start-methods`` measures the sweep by start method."""
    import multiprocessing

    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    return None


_OWN_COLLECTOR = [False]


PROCESS_DEFAULTS = {
    "MUJOCO_GL": "disable",
    "OPENBLAS_NUM_THREADS": "1",
}
"""The environment a process of the project's starts with where the user has not set it
(`process_defaults`).

``MUJOCO_GL``: no command renders with MuJoCo (pictures come from the Rerun viewer), and
``import mujoco`` then skips loading GLFW (~0.06-0.1 s of every start).
``OPENBLAS_NUM_THREADS``: the project's matrices are at most 10 x 10 (gains, linearisations),
which a second BLAS thread never speeds up, while the threads that numpy's and scipy's two
OpenBLAS copies start on import spin on the other cores: ~0.15-0.2 s of CPU of every process,
taken from the physics and the imports that run beside it. Worker processes inherit one
thread each, so a pool never oversubscribes the cores."""


def process_defaults() -> None:
    """`PROCESS_DEFAULTS` into ``os.environ`` where unset: call before numpy or mujoco is
    imported (each reads its variable once, on load)."""
    for name, value in PROCESS_DEFAULTS.items():
        os.environ.setdefault(name, value)


def own_collector() -> None:
    """This process runs one command and ends (the console script): its imports may pause the
    cyclic garbage collector (`imports_uncollected`). A library caller's collector is left alone."""
    _OWN_COLLECTOR[0] = True


@contextmanager
def imports_uncollected() -> Iterator[None]:
    """Within, in a process that `own_collector` marked, the cyclic garbage collector is off;
    after, every object then alive is frozen (`gc.freeze`: no later collection scans it) and
    the collector is on again, as it was.

    Imports make ~10^6 objects that live as long as the process (modules, classes, functions,
    Rerun's and numpy's tables); collecting while they are made frees none of them, and its
    full collections scanned them again and again: ~0.07 s of the ~1.1 s of CPU of a
    ``compare`` (benchmarks/run.py's ``compare_s``). Elsewhere a no-op."""
    import gc

    if not _OWN_COLLECTOR[0] or not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.freeze()
        gc.enable()
