"""The recorder process of ``unicycle-mj compare``: Rerun imported and the recording written in
a child forked at the command's start, on the other core.

Importing Rerun costs ~0.4 s of CPU, a third of a comparison's; in the command's own process it
competes with the start (imports, parsing) and the models' runs for the GIL and the cores.
`start`, called by the console script before anything heavy is imported, forks a child that
imports Rerun and the sinks only (`unicycle_mj.view.calls`, `unicycle_mj.view.sinks`) and
waits. The command, once its models have flown, runs the layout with deferred calls
(`unicycle_mj.view.layout.record_comparisons`) and hands the child one `Job`: the calls, the
blueprint, the file and the provenance block, pickled through a pipe. The child writes the
file as every recording is written (`unicycle_mj.view.sinks.send`: a temp file renamed whole)
and answers None or the exception it raised, which the command raises in turn.

A child is started only for a command line that looks like a comparison writing a file
(`wanted`); the parser decides what runs: ``compare`` stops a child it does not take (a
viewer, a screenshot, standard output as the file, an abbreviated flag) as soon as it knows,
the console script at its exit in any case (`stop`), so a wrong guess costs the child's CPU,
never a result. A child given no job is killed at once (it has nothing to clean up); one
given a job gets SIGTERM and unwinds, so its temp file goes. The child dies with its parent
(`unicycle_mj.lifetime.die_with_parent`) and ignores Ctrl-C, which the command handles. Linux
only (a fork before any thread or library starts); elsewhere every recording is written in
the command's process.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from analytic.errors import UnicycleError

IN_PROCESS = ("--serve", "--spawn", "--connect", "--live", "--screenshot", "--help", "-h")
"""Flags after which a comparison logs in its own process (to a viewer, or for a screenshot)
or prints help only."""

STOP_GRACE_S = 2.0
"""How long a stopped child may take to remove its temp file before it is killed [s]."""


@dataclass(frozen=True)
class Job:
    """What the child writes: ``script`` (`unicycle_mj.view.calls.Script`) replayed after the
    ``blueprint`` (a deferred `rerun.blueprint.Blueprint`) to the .rrd ``path``, whose
    recording properties carry ``provenance`` (`unicycle_mj.provenance.current`)."""

    script: Any
    blueprint: Any
    path: str
    provenance: dict[str, Any]


class RecorderGone(UnicycleError):
    """The child ended without an answer (killed, or it crashed): the caller writes in process."""


class Recorder:
    """The parent's end of one child: `record` one `Job`, or `stop` it unused."""

    def __init__(self, pid: int, jobs: int, answers: int) -> None:
        self.pid = pid
        self._fds = {"jobs": jobs, "answers": answers}  # each closed once, then dropped
        self._ended = False
        self._given = False  # a job was handed over: the child may be writing its temp file
        self.taken = False

    def record(self, job: Job) -> None:
        """Hand ``job`` to the child and wait until the file is written.

        Raises:
            unicycle_mj.view.sinks.RerunError: as `unicycle_mj.view.sinks.send` raises it,
                from the child (any other error there arrives as a RerunError naming it).
            RecorderGone: the child ended without a readable answer; nothing was renamed into
                place by it.
        """
        import pickle

        self._given = True
        try:
            with os.fdopen(self._fds.pop("jobs"), "wb") as out:
                pickle.dump(job, out, protocol=pickle.HIGHEST_PROTOCOL)
            with os.fdopen(self._fds.pop("answers"), "rb") as answers:
                answer = pickle.load(answers)
        except Exception as exc:  # noqa: BLE001 - a broken pipe, an answer cut short
            self.stop()
            raise RecorderGone(f"the recorder process ended without an answer ({exc})") from None
        except BaseException:
            self.stop()  # Ctrl-C or SIGTERM while it writes: it removes its temp file first
            raise
        self._reap()
        if answer is not None:
            raise answer

    def stop(self) -> None:
        """End the child unless it has ended: one given a job gets SIGTERM and `STOP_GRACE_S`
        to unwind (its temp file removed), then SIGKILL; one without a job has nothing to
        clean up and gets SIGKILL at once."""
        if self._ended:
            return
        for name in list(self._fds):
            try:
                os.close(self._fds.pop(name))
            except OSError:
                pass
        if self._given:
            _signal(self.pid, signal.SIGTERM)
            deadline = time.monotonic() + STOP_GRACE_S
            while time.monotonic() < deadline:
                try:
                    ended = os.waitpid(self.pid, os.WNOHANG)[0] != 0
                except ChildProcessError:  # reaped already
                    ended = True
                if ended:
                    self._ended = True
                    return
                time.sleep(0.002)
        _signal(self.pid, signal.SIGKILL)
        self._reap()

    def _reap(self) -> None:
        try:
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass
        self._ended = True


def _signal(pid: int, sig: int) -> None:
    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        pass


_STARTED: list[Recorder] = []


def wanted(argv: Sequence[str]) -> bool:
    """Whether ``argv`` looks like a comparison that writes only a recording (a guess made
    before the parser exists: ``compare`` first, no `IN_PROCESS` flag, no empty ``--out``)."""
    if not argv or argv[0] != "compare" or not sys.platform.startswith("linux"):
        return False
    for i, arg in enumerate(argv):
        flag, eq, value = arg.partition("=")
        if flag in IN_PROCESS:
            return False
        if flag == "--out" and ((eq and not value) or (not eq and argv[i + 1 : i + 2] == [""])):
            return False
    return True


def start(argv: Sequence[str]) -> None:
    """Fork the child if `wanted` (before any thread or heavy import: the console script)."""
    if _STARTED or not wanted(argv):
        return
    job_read, job_write = os.pipe()
    answer_read, answer_write = os.pipe()
    parent = os.getpid()
    try:
        pid = os.fork()
    except OSError:
        for fd in (job_read, job_write, answer_read, answer_write):
            os.close(fd)
        return
    if pid == 0:
        os.close(job_write)
        os.close(answer_read)
        _child(parent, job_read, answer_write)
    os.close(job_read)
    os.close(answer_write)
    _STARTED.append(Recorder(pid, job_write, answer_read))


def take() -> Recorder | None:
    """The child `start` forked, for one `Recorder.record` (None where none was started or it
    was taken already); `stop` ends it at exit all the same."""
    free = [r for r in _STARTED if not r.taken]
    if not free:
        return None
    free[0].taken = True
    return free[0]


def stop() -> None:
    """End every child `start` forked that has not ended (at the command's exit)."""
    while _STARTED:
        _STARTED.pop().stop()


def _child(parent: int, jobs: int, answers: int) -> None:
    """The child's whole life: import Rerun, wait for one job, write it, answer, exit."""
    code = 0
    try:
        # the command handles Ctrl-C and stops the child: one line, from the command alone
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        quiet = os.open(os.devnull, os.O_RDWR)  # the command alone reads and prints
        os.dup2(quiet, 0)
        os.dup2(quiet, 1)
        os.close(quiet)
        from unicycle_mj.lifetime import (
            STOP_SIGNALS,
            die_with_parent,
            imports_uncollected,
            stop_signals_raise,
        )

        die_with_parent(parent)
        with stop_signals_raise():
            import pickle

            with imports_uncollected():
                import numpy as np

                from unicycle_mj.view import calls, sinks

                # a stop in the warm-up's recording would have Rerun warn of the data dropped
                signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
                try:
                    sinks.warm_rerun()
                finally:
                    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
            with os.fdopen(jobs, "rb") as incoming:
                try:
                    job = pickle.load(incoming)
                except EOFError:  # the command ended or did not need it
                    return
            answer: BaseException | None = None
            try:
                blueprint = calls.evaluate(job.blueprint)
                with np.errstate(all="ignore"):  # as the command's own logging (quiet_numpy)
                    sinks.send(lambda rec: calls.replay(job.script, rec), blueprint,
                               Path(job.path), provenance=job.provenance)
            except Exception as exc:  # noqa: BLE001 - the command raises it
                answer = exc
            with os.fdopen(answers, "wb") as out:
                out.write(_answer_bytes(answer, sinks.RerunError))
    except BaseException:  # noqa: BLE001 - stopped, or the parent is gone: nothing to say
        code = 1
    finally:
        os._exit(code)


def _answer_bytes(answer: BaseException | None, error: type[Exception]) -> bytes:
    """``answer`` pickled, checked to load again (an exception whose constructor takes other
    arguments than its message does not); else a RerunError naming it."""
    import pickle

    try:
        data = pickle.dumps(answer)
        pickle.loads(data)
        return data
    except Exception:  # noqa: BLE001 - any failure to round-trip: its name and message instead
        return pickle.dumps(error(f"{type(answer).__name__}: {answer}"))
