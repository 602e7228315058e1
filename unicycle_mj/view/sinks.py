"""Where a recording goes: an .rrd file first, then checked live sinks (connect, spawn, serve).

A failing live sink never costs the file: it is written first, and the error names it.
Rerun itself (~0.3 s to import) is imported where a recording is made, so that importing this
module for `RerunError` or `check_writable` (the CLI's parser and checks do) costs nothing.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from time import monotonic, sleep
from typing import TYPE_CHECKING, Any

from analytic.errors import UnicycleError
from unicycle_mj.files import check_output, commit, temp_path_beside

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

APPLICATION_ID = "unicycle-mj"
VIEWER_PORT = 9876
"""The port of a viewer started with ``spawn`` (Rerun's default)."""

Writer = Callable[["rr.RecordingStream"], None]
"""Logs the data (not the blueprint) to a recording stream."""


class RerunError(UnicycleError):
    """Logging to Rerun or running the Rerun viewer failed; the message says what and why."""


FLUSH_TIMEOUT_S = 600.0
"""The longest wait for Rerun to flush [s]. Finite on purpose: rerun-sdk 0.41's default (1e38 s)
waits forever when its file-writer thread has died (a full disk), where a finite one raises."""
FLUSH_STALL_S = 30.0
"""How long a file recording's close may go without its file growing [s] before it is given up
(`close_file_recording`); 2 s where the disk has no space left. A full disk can leave rerun-sdk
0.41 waiting for good: once one file sink of a process has died on ENOSPC, the next one's flush
waits out its whole timeout and its ``disconnect`` (which has none) joins a writer that never
ends. The close then runs in a thread of its own and is abandoned when the file stalls."""
FULL_DISK_STALL_S = 2.0

RRD_FOOTER = b"RRF2FOOT"
"""The magic of the footer that closes every .rrd file rerun-sdk 0.41 writes (followed by a
4-byte version): a file without it at its end was cut short."""


def require_complete_rrd(temp: Path, target: str | Path) -> None:
    """Raise RerunError unless the .rrd ``temp`` ends with its footer (`RRD_FOOTER`): Rerun's
    file sink reports a failed write (a full disk) only in its log, so the file is read back
    before it may replace ``target``."""
    size = temp.stat().st_size
    with open(temp, "rb") as f:
        f.seek(max(0, size - len(RRD_FOOTER) - 4))
        tail = f.read()
    if tail[: len(RRD_FOOTER)] != RRD_FOOTER:
        raise RerunError(
            f"the recording for {str(target)!r} was cut short ({size} bytes, no footer: is the "
            "disk full?); what was there is kept"
        )


@dataclass
class Logged:
    """What `send` made: the last stream (keep it alive while serving) and the server URI."""

    recording: rr.RecordingStream
    serve_uri: str | None = None


def send(
    write: Writer,
    blueprint: rrb.Blueprint,
    path: str | Path | None = None,
    *,
    recording: rr.RecordingStream | None = None,
    spawn: bool = False,
    connect_url: str | None = None,
    serve: bool = False,
    host: str = "127.0.0.1",
    port: int = VIEWER_PORT,
    provenance: dict[str, Any] | None = None,
) -> Logged:
    """Log with ``write`` and ``blueprint`` to an .rrd file and/or viewers.

    Sinks, any combination, served in this order so that a failing live sink never costs the
    file: ``path`` (an .rrd file, overwritten if it exists; its folder must exist), then
    ``connect_url`` (a running viewer, e.g. ``rerun+http://127.0.0.1:9876/proxy``; checked to
    accept connections first), ``spawn`` (start a viewer on the written file, or on port
    9876 when there is none; checked to stay up), ``serve`` (a gRPC server on ``host``:``port``,
    127.0.0.1 by default; keep the returned recording alive while viewers read).
    With no sink, ``recording`` must be given and keeps its own sinks. ``provenance``: the
    block the recording's properties carry (`send_provenance`; default: this command's).

    Raises:
        RerunError: an unwritable file, a dead ``connect_url``, a viewer that cannot start, a
            port that cannot be bound (the message names the kept file).
    """
    import rerun as rr

    if spawn and serve and port == VIEWER_PORT:
        raise RerunError(f"spawn and serve both want port {port}; serve on another port")
    if path is not None:
        check_writable(path)
    if not (path or spawn or connect_url or serve):
        if recording is None:
            raise RerunError(
                "nothing to log to: give a path, spawn, connect_url, serve or recording"
            )
        recording.send_blueprint(blueprint)
        write(recording)
        recording.flush(timeout_sec=FLUSH_TIMEOUT_S)
        return Logged(recording)
    written = f"; the recording was written to {str(path)!r}" if path is not None else ""
    last = recording or rr.RecordingStream(APPLICATION_ID)
    if path is not None:
        # Written to a temp file beside the target, renamed once Rerun has finished it: a kill
        # at any moment leaves the old recording or the whole new one.
        temp = temp_path_beside(path)
        try:
            try:
                _send_to(last, [rr.FileSink(str(temp))], write, blueprint, file=temp,
                         provenance=provenance)
            except RerunError as exc:
                raise RerunError(f"the recording for {str(path)!r} was not written whole ({exc}; "
                                 "is the disk full?); what was there is kept") from None
            require_complete_rrd(temp, path)
            commit(temp, path)
        finally:
            temp.unlink(missing_ok=True)
    if connect_url is not None:
        _require_listening(connect_url, written)
        last = rr.RecordingStream(APPLICATION_ID)
        _send_to(last, [rr.GrpcSink(connect_url)], write, blueprint, provenance=provenance)
    if spawn:
        if path is not None:
            start_viewer([str(path)], written)
        else:
            start_viewer(["--port", str(VIEWER_PORT)], written)
            last = rr.RecordingStream(APPLICATION_ID)
            sink = rr.GrpcSink(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy")
            _send_to(last, [sink], write, blueprint, provenance=provenance)
    serve_uri = None
    if serve:
        last = rr.RecordingStream(APPLICATION_ID)
        try:
            bind = f"[{host}]" if ":" in host and not host.startswith("[") else host  # IPv6
            server = rr.GrpcServerSink(bind_ip=bind, port=port)
        except (OSError, RuntimeError, ValueError) as exc:
            raise RerunError(
                f"cannot serve on {host}:{port}: {' '.join(str(exc).split())}{written}"
            ) from None
        serve_uri = server.uri
        _send_to(last, [server], write, blueprint, close=False, provenance=provenance)
    return Logged(last, serve_uri)


def live_recording(spawn: bool = False, connect_url: str | None = None) -> rr.RecordingStream:
    """A recording stream to a viewer, open before the work: ``connect_url`` (a running viewer,
    checked to accept connections) or, with ``spawn``, a viewer started on port 9876 (checked
    to stay up). Disconnect it when done.

    Raises:
        RerunError: a dead ``connect_url`` or a viewer that cannot start.
    """
    import rerun as rr

    if connect_url is not None:
        _require_listening(connect_url, "")
        url = connect_url
    elif spawn:
        start_viewer(["--port", str(VIEWER_PORT)], "")
        url = f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
    else:
        raise RerunError("a live stream needs a viewer: spawn or connect_url")
    rec = rr.RecordingStream(APPLICATION_ID)
    try:
        rec.set_sinks(rr.GrpcSink(url))
    except (OSError, RuntimeError, ValueError) as exc:
        rec.disconnect()
        raise RerunError(f"cannot stream to {url!r}: {' '.join(str(exc).split())}") from None
    return rec


def check_writable(path: str | Path) -> None:
    """Raise RerunError unless ``path`` can be (over)written (`unicycle_mj.files.check_output`:
    its folder exists and is writable, or it is a writable device or FIFO)."""
    try:
        check_output(path, "output")
    except UnicycleError as exc:
        raise RerunError(str(exc)) from None


def warm_rerun() -> None:
    """Read now what a process's first recording reads once: numpy.ma, which Rerun's axis
    ranges convert through (~18 ms), and Rerun's start of its first recording (its encoders,
    ~12 ms: one row logged to a recording in memory, dropped)."""
    import numpy.ma  # noqa: F401
    import rerun as rr

    warm = rr.RecordingStream("unicycle-mj-warm-up")
    memory = warm.memory_recording()
    warm.log("warm-up", rr.Scalars(0.0))
    warm.flush()
    memory.drain_as_bytes()
    warm.disconnect()


PROVENANCE_PROPERTY = "provenance"
"""The recording property that carries the provenance block (`unicycle_mj.provenance`)."""


def send_provenance(rec: rr.RecordingStream, block: dict[str, Any] | None = None) -> None:
    """The running command's provenance (``block``; default `unicycle_mj.provenance.current`,
    the block its JSON carries) as the recording's properties: the recording name (the command
    line) and the property `PROVENANCE_PROPERTY` with the whole block as JSON text, the
    command, the package versions and the maneuvers' names, which the viewer shows in the
    recording's properties."""
    import rerun as rr

    from unicycle_mj.provenance import current
    from unicycle_mj.report import dumps

    if block is None:
        block = current()
    rec.send_recording_name(" ".join(block["command"]))
    rec.send_property(PROVENANCE_PROPERTY, rr.AnyValues(
        command=block["command"],
        versions=[f"{n} {v}" for n, v in block["versions"].items() if v is not None],
        maneuvers=[m["name"] for m in block.get("maneuvers", [])] or None,
        json=dumps(block),
    ))


def _send_to(
    rec: rr.RecordingStream,
    sinks: list,
    write: Writer,
    blueprint: rrb.Blueprint,
    close: bool = True,
    file: Path | None = None,
    provenance: dict[str, Any] | None = None,
) -> None:
    """Send everything to ``sinks``; ``close`` finishes them (an .rrd gets its footer). A file
    sink writing ``file`` is closed by `close_file_recording` (bounded: its writer may stall)."""
    closing = False
    try:
        rec.set_sinks(*sinks, default_blueprint=blueprint)
        send_provenance(rec, provenance)
        write(rec)
        if file is not None:
            closing = True
            close_file_recording(rec, file)
            return
        rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        if close:
            rec.disconnect()
    except (OSError, RuntimeError, ValueError) as exc:
        # its sinks closed now: a stream left with a dead file writer hangs in rerun-sdk's
        # clean-up of orphaned recordings when it is collected
        if file is None:
            rec.disconnect()
        elif not closing:
            try:
                close_file_recording(rec, file)
            except (OSError, RuntimeError):
                pass
        raise RerunError(f"logging to Rerun failed: {' '.join(str(exc).split())}") from None


def _require_listening(url: str, written: str, timeout: float = 2.0) -> None:
    """Raise RerunError unless something accepts TCP connections at the host:port of ``url``."""
    from urllib.parse import urlsplit

    parts = urlsplit(url.replace("rerun+", "", 1))
    if parts.hostname is None or parts.port is None:
        raise RerunError(
            f"--connect {url!r} is not a URL such as rerun+http://127.0.0.1:9876/proxy"
        )
    try:
        with socket.create_connection((parts.hostname, parts.port), timeout=timeout):
            pass
    except OSError as exc:
        raise RerunError(
            f"no Rerun viewer listens at {url!r} ({exc.strerror or exc}){written}"
        ) from None


def start_viewer(args: list[str], written: str, grace: float = 3.0) -> subprocess.Popen:
    """Start the Rerun viewer with ``args``; raise RerunError if it exits within ``grace`` s."""
    log = tempfile.TemporaryFile(mode="w+")
    proc = subprocess.Popen(
        [rerun_executable(), *args], stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    deadline = monotonic() + grace
    while monotonic() < deadline:
        if proc.poll() is not None:
            log.seek(0)
            tail = " ".join(log.read().split("stack backtrace:")[0].split())[-300:]
            raise RerunError(
                f"no Rerun viewer could start (exit code {proc.returncode}: {tail}){written}"
            )
        sleep(0.1)
    return proc


def rerun_executable() -> str:
    """Path of the Rerun viewer binary shipped with rerun-sdk (the ``rerun_cli`` package)."""
    import rerun_cli

    exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform == "win32" else "rerun")
    if not exe.is_file():
        raise RerunError(f"the Rerun viewer binary {str(exe)!r} is missing; reinstall rerun-sdk")
    return str(exe)


@contextmanager
def file_recording(path: str | Path, application_id: str = APPLICATION_ID):
    """A recording stream writing to the .rrd ``path`` (checked first); finished on exit.

    The stream writes to a temp file beside ``path``, renamed onto it once finished (flushed and
    disconnected): an error or a kill leaves the old file untouched."""
    import rerun as rr

    check_writable(path)
    rec = rr.RecordingStream(application_id)
    temp = temp_path_beside(path)
    closed = False
    try:
        rec.set_sinks(rr.FileSink(str(temp)))
        send_provenance(rec)
        yield rec
        closed = True  # closed once: a close that fails is not tried again
        close_file_recording(rec, temp)
        require_complete_rrd(temp, path)
        commit(temp, path)
    except (OSError, RuntimeError) as exc:
        raise RerunError(f"logging to {str(path)!r} failed: {' '.join(str(exc).split())}") from None
    finally:
        if not closed:  # an error while logging: bounded too, its writer may be stuck
            try:
                close_file_recording(rec, temp)
            except (OSError, RuntimeError):
                pass
        temp.unlink(missing_ok=True)


def close_file_recording(rec: rr.RecordingStream, temp: Path) -> None:
    """Flush and disconnect ``rec``, whose file sink writes ``temp``, in a thread of its own:
    given up once ``temp`` has not grown for `FLUSH_STALL_S` (`FULL_DISK_STALL_S` on a full
    disk) or after `FLUSH_TIMEOUT_S` in all (module doc of those).

    Raises:
        OSError: the close stalled (ENOSPC where the disk is full, else ETIMEDOUT).
        RuntimeError: what Rerun's flush raised.
    """
    import errno
    import threading

    failed: list[BaseException] = []

    def close() -> None:
        try:
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except BaseException as exc:  # noqa: BLE001  (handed to the caller)
            failed.append(exc)
        rec.disconnect()

    worker = threading.Thread(target=close, name="rrd-close", daemon=True)
    worker.start()
    start = last_change = monotonic()
    size = _size(temp)
    while worker.is_alive():
        worker.join(0.1)
        now, grown = monotonic(), _size(temp)
        if grown != size:
            size, last_change = grown, now
        full = _disk_full(temp)
        if now - last_change > (FULL_DISK_STALL_S if full else FLUSH_STALL_S) or (
                now - start > FLUSH_TIMEOUT_S):
            _abandon()
            if full:
                raise OSError(errno.ENOSPC, "no space left on device: Rerun's file writer stopped")
            raise OSError(errno.ETIMEDOUT, f"Rerun's file writer made no progress in "
                          f"{now - last_change:.0f} s")
    if failed:
        raise failed[0]


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return -1


def _disk_full(path: Path) -> bool:
    import os

    try:
        st = os.statvfs(path.parent)
    except OSError:
        return False
    return st.f_bavail == 0


def _abandon() -> None:
    """A close left running in its thread: Rerun's shutdown at exit would wait on it too, so
    the process skips it (every other recording has been flushed and closed explicitly)."""
    import rerun as rr

    rr.unregister_shutdown()
