"""No process outlives the command: pool workers and viewers die with their parent (even one
killed by SIGKILL), SIGHUP ends a command as SIGTERM does, and either is one line and exit
128 + the signal after every child is ended. Signals and child processes are the point here,
so these run real processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers import alive, children, deadline
from unicycle_mj.lifetime import Stopped, stop_signals_raise, worker_pool

CLI = [sys.executable, "-m", "unicycle_mj"]


def gone_within(pids: set[int], seconds: float) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if not [p for p in pids if alive(p)]:
            return True
        time.sleep(0.05)
    return False


def start_sweep(tmp_path: Path) -> tuple[subprocess.Popen, set[int]]:
    """A 12-point sweep on 2 workers, once its first point is done; the process and workers."""
    proc = subprocess.Popen(
        [*CLI, "sweep", "--speeds", "1:3:12", "--offsets", "1", "--lengths", "12", "--jobs", "2",
         "--json", str(tmp_path / "s.json"), "--out", ""],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    for line in proc.stderr:
        if "/12 points done" in line:
            break
    workers = children(proc.pid)
    assert workers
    return proc, workers


def end_leftovers(pids: set[int]) -> None:
    """SIGKILL the test's own workers still alive (so a failing test does not hang)."""
    for p in pids:
        if alive(p):
            os.kill(p, signal.SIGKILL)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_sweep_workers_die_with_a_parent_killed_by_sigkill(tmp_path):
    proc, workers = start_sweep(tmp_path)
    try:
        proc.kill()
        proc.wait(timeout=60)
        assert gone_within(workers, 10), [w for w in workers if alive(w)]
    finally:
        end_leftovers(workers)


def test_sighup_stops_a_sweep_as_sigterm_does(tmp_path):
    proc, workers = start_sweep(tmp_path)
    try:
        proc.send_signal(signal.SIGHUP)
        code = proc.wait(timeout=60)
        assert gone_within(workers, 10)
    finally:
        end_leftovers(workers)
    rest = proc.stderr.read()
    assert code == 128 + signal.SIGHUP, rest
    assert "Traceback" not in rest


def _sleep(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def test_a_pool_left_by_an_exception_ends_its_workers_at_once():
    with deadline(30), pytest.raises(Stopped):  # not the 60 s of its queued tasks
        with stop_signals_raise(), worker_pool(2) as ex:
            pids = set()
            futures = [ex.submit(_sleep, 10.0) for _ in range(6)]
            time.sleep(0.5)
            pids = {p.pid for p in ex._processes.values()}
            os.kill(os.getpid(), signal.SIGTERM)
            [f.result() for f in futures]
    assert pids and gone_within(pids, 10)


def caught(pid: int) -> set[int]:
    """The signals process ``pid`` has handlers for (SigCgt of /proc/PID/status)."""
    with open(f"/proc/{pid}/status") as f:
        mask = int(next(ln for ln in f if ln.startswith("SigCgt:")).split()[1], 16)
    return {s for s in range(1, 65) if mask >> (s - 1) & 1}


def in_the_model_runs(pid: int, limit: float = 4.0) -> None:
    """Until the command's stop handlers are set and two more threads run (compare's model
    threads: then it is in the runs), then 0.3 s more; or ``limit`` s at most (the import takes
    about 1 s), instead of sleeping that long every time."""
    if not os.path.isdir("/proc/self/task"):  # no procfs (not Linux): the fixed wait
        time.sleep(limit)
        return
    end, base = time.monotonic() + limit, None
    while time.monotonic() < end:
        threads = len(os.listdir(f"/proc/{pid}/task"))
        if base is None and {signal.SIGTERM, signal.SIGHUP} <= caught(pid):
            base = threads
        if base is not None and threads >= base + 2:
            time.sleep(0.3)
            return
        time.sleep(0.02)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_stop_signal_is_one_line_and_128_plus_its_number(tmp_path, sig):
    proc = subprocess.Popen(
        [*CLI, "compare", "--preset", "paper-slow", "--duration", "1000", "--out", ""],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    in_the_model_runs(proc.pid)
    proc.send_signal(sig)
    # at once, not when the model runs under way end (~20 s more of a 1000 s run)
    err = proc.communicate(timeout=15)[1]
    assert proc.returncode == 128 + sig, err
    assert err.strip().splitlines() == [f"unicycle-mj compare: stopped by {sig.name}"]


def descendants(pid: int) -> set[int]:
    out, todo = set(), [pid]
    while todo:
        for c in children(todo.pop()):
            out.add(c)
            todo.append(c)
    return out


@pytest.mark.parametrize("kill", [signal.SIGTERM, signal.SIGKILL])
def test_the_headless_viewer_of_a_screenshot_ends_with_the_command(tmp_path, kill):
    proc = subprocess.Popen(
        [*CLI, "compare", "--preset", "paper-slow", "--duration", "0.3", "--out",
         str(tmp_path / "x.rrd"), "--screenshot", str(tmp_path / "x.png")],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    viewers: set[int] = set()
    try:
        end = time.monotonic() + 60
        while not viewers and proc.poll() is None and time.monotonic() < end:
            viewers = descendants(proc.pid)
            time.sleep(0.05)
        assert viewers, "no viewer started"
        proc.send_signal(kill)
        code = proc.wait(timeout=60)
        assert gone_within(viewers, 10), [v for v in viewers if alive(v)]
    finally:
        end_leftovers(viewers)
    err = proc.stderr.read()
    if kill == signal.SIGTERM:
        assert code == 128 + kill, err
        # the last line (Rerun's own WARN lines about the blueprint may come before it)
        assert err.strip().splitlines()[-1] == "unicycle-mj compare: stopped by SIGTERM"
        assert "Traceback" not in err
    else:
        assert code == -kill
    assert not (tmp_path / "x.png").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_web_viewer_dies_with_a_parent_killed_by_sigkill(tmp_path):
    """What `compare --web` starts after its run (`WebViewer`), from a parent that then gets
    SIGKILL: the viewer ends with it and both ports are free again."""
    import socket

    import rerun as rr

    from helpers import free_port

    rrd = tmp_path / "x.rrd"
    rec = rr.RecordingStream("unicycle-test")
    rec.save(str(rrd))
    rec.log("p", rr.Points2D([[0.0, 0.0]]))
    rec.flush()
    rec.disconnect()
    web, grpc = free_port(), free_port()
    parent = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time\n"
         "from unicycle_mj.view.web import WebViewer, check_web_address\n"
         f"v = WebViewer({str(rrd)!r}, check_web_address('127.0.0.1', {web}, {grpc})).start()\n"
         "print(v.process.pid, flush=True)\n"
         "time.sleep(600)\n"],
        stdout=subprocess.PIPE, text=True,
    )
    viewer: set[int] = set()
    try:
        with deadline(60):
            viewer = {int(parent.stdout.readline())}
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=30)
        assert gone_within(viewer, 10), "the viewer outlived its parent"

        def free(port: int) -> bool:
            with socket.socket() as s:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                try:
                    s.bind(("127.0.0.1", port))
                except OSError:
                    return False
                return True

        # nothing holds the ports once the viewer's last threads have exited (its leader can
        # be a zombie a moment before)
        end = time.monotonic() + 10
        while not (free(web) and free(grpc)) and time.monotonic() < end:
            time.sleep(0.1)
        assert free(web) and free(grpc)
    finally:
        end_leftovers(viewer | {parent.pid})
