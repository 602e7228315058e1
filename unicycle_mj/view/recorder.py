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
(`wanted`); the parser decides what runs, and a command that does not take the child
(`take`) ends it at exit (`stop`): a wrong guess costs the child's CPU, never a result. The
child dies with its parent (`unicycle_mj.lifetime.die_with_parent`), ignores Ctrl-C (the
command handles it and stops the child) and unwinds on SIGTERM, so no temp file stays behind.
Linux only (a fork before any thread or library starts); elsewhere every recording is written
in the command's process.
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
        self.pid, self._jobs, self._answers = pid, jobs, answers
        self._ended = False
        self.taken = False

    def record(self, job: Job) -> None:
        """Hand ``job`` to the child and wait until the file is written.

        Raises:
            unicycle_mj.view.sinks.RerunError: as `unicycle_mj.view.sinks.send` raises it,
                from the child.
            RecorderGone: the child ended without answering; nothing was renamed into place.
        """
        import pickle

        try:
            with os.fdopen(self._jobs, "wb", closefd=True) as out:
                pickle.dump(job, out, protocol=pickle.HIGHEST_PROTOCOL)
            with os.fdopen(self._answers, "rb", closefd=True) as answers:
                answer = pickle.load(answers)
        except (OSError, EOFError, pickle.UnpicklingError) as exc:
            self.stop()
            raise RecorderGone(f"the recorder process ended without an answer ({exc})") from None
        except BaseException:
            self.stop()  # Ctrl-C or SIGTERM while it writes: it removes its temp file first
            raise
        self._reap()
        if answer is not None:
            raise answer

    def stop(self) -> None:
        """End the child unless it has ended: SIGTERM, `STOP_GRACE_S` to unwind, then SIGKILL."""
        if self._ended:
            return
        for fd in (self._jobs, self._answers):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            os.kill(self.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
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
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self._reap()

    def _reap(self) -> None:
        try:
            os.waitpid(self.pid, 0)
        except ChildProcessError:
            pass
        self._ended = True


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
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        quiet = os.open(os.devnull, os.O_RDWR)  # the command alone reads and prints
        os.dup2(quiet, 0)
        os.dup2(quiet, 1)
        os.close(quiet)
        from unicycle_mj.lifetime import die_with_parent, imports_uncollected, stop_signals_raise

        die_with_parent(parent)
        with stop_signals_raise():
            import pickle

            with imports_uncollected():
                from unicycle_mj.view import calls, sinks

                sinks.warm_rerun()
            with os.fdopen(jobs, "rb") as incoming:
                try:
                    job = pickle.load(incoming)
                except EOFError:  # the command ended or did not need it
                    return
            answer: BaseException | None = None
            try:
                blueprint = calls.evaluate(job.blueprint)
                sinks.send(lambda rec: calls.replay(job.script, rec), blueprint, Path(job.path),
                           provenance=job.provenance)
            except Exception as exc:  # noqa: BLE001 - the command raises it
                answer = exc
            with os.fdopen(answers, "wb") as out:
                try:
                    pickle.dump(answer, out)
                except (pickle.PicklingError, TypeError, AttributeError):
                    pickle.dump(sinks.RerunError(f"{type(answer).__name__}: {answer}"), out)
    except BaseException:  # noqa: BLE001 - stopped, or the parent is gone: nothing to say
        code = 1
    finally:
        os._exit(code)
