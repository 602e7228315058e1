"""A written .rrd in the Rerun web viewer, for a browser on another machine (an SSH tunnel away).

The viewer binary shipped with rerun-sdk does the serving::

    rerun --serve-web --bind HOST --port GRPC_PORT --web-viewer-port WEB_PORT

It runs a gRPC server (``rerun+http://HOST:GRPC_PORT/proxy``, which native viewers can connect
to as well) and hosts the web viewer over HTTP (``http://HOST:WEB_PORT``), both bound to HOST,
127.0.0.1 by default. This process then sends the file to the server as the SDK logs, over gRPC:
given the file on its command line instead, the binary (rerun 0.41) keeps a thread at 100 % of
a core for as long as it serves, polling the finished file's channel. The page's ``?url=``
names the gRPC server, so the browser needs both ports: ``ssh -N -L WEB_PORT:127.0.0.1:WEB_PORT -L GRPC_PORT:127.0.0.1:GRPC_PORT``.
(rerun-sdk 0.41's ``rr.serve_web_viewer`` takes no bind address and listens on 0.0.0.0.)

The gRPC server answers browsers only from localhost and rerun.io origins by default; on a
non-loopback HOST the page's own origin (any host name, WEB_PORT) is allowed as well.
"""

from __future__ import annotations

import errno
import getpass
import ipaddress
import os
import signal
import socket
import subprocess
import tempfile
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from time import monotonic, sleep
from typing import IO
from urllib.parse import quote

from unicycle_mj.lifetime import child_setup
from unicycle_mj.view.sinks import RerunError, rerun_executable

DEFAULT_WEB_PORT = 9090
"""HTTP port of the web viewer (Rerun's default)."""
DEFAULT_GRPC_PORT = 9876
"""Port of the gRPC server the web viewer reads the recording from (Rerun's default)."""
DEFAULT_HOST = "127.0.0.1"
START_TIMEOUT = 30.0
"""Seconds the viewer binary gets to listen on both ports [s]."""


@dataclass(frozen=True)
class WebAddress:
    """Where the web viewer listens: ``host`` (an IP address), HTTP and gRPC ports."""

    host: str
    web_port: int
    grpc_port: int

    @property
    def loopback(self) -> bool:
        return ipaddress.ip_address(self.host).is_loopback

    @property
    def local_host(self) -> str:
        """The address that reaches the server from this machine (and from a tunnel's end)."""
        ip = ipaddress.ip_address(self.host)
        if ip.is_unspecified:  # 0.0.0.0 or ::: every interface, loopback among them
            return "127.0.0.1" if ip.version == 4 else "::1"
        return str(ip)

    @property
    def url_host(self) -> str:
        """The host in the URL: the bound address, or this machine's name when bound to every
        interface (``--host 0.0.0.0``: for browsers elsewhere on the network)."""
        if ipaddress.ip_address(self.host).is_unspecified:
            return socket.gethostname()
        return _bracketed(self.local_host)

    @property
    def grpc_url(self) -> str:
        return self._grpc_url(self.url_host)

    @property
    def local_grpc_url(self) -> str:
        """`grpc_url` as this machine reaches it (the address `local_host`)."""
        return self._grpc_url(_bracketed(self.local_host))

    def _grpc_url(self, host: str) -> str:
        return f"rerun+http://{host}:{self.grpc_port}/proxy"

    @property
    def url(self) -> str:
        """The page to open: the web viewer, told where the recording is."""
        return f"http://{self.url_host}:{self.web_port}/?url={quote(self.grpc_url, safe='')}"

    def tunnel(self, user: str | None = None, machine: str | None = None) -> str:
        """The ssh command that makes `url` work in a browser on another machine."""
        user = user or getpass.getuser()
        machine = machine or socket.gethostname()
        target = _bracketed(self.local_host)
        forwards = " ".join(f"-L {p}:{target}:{p}" for p in (self.web_port, self.grpc_port))
        return f"ssh -N {forwards} {user}@{machine}"

    @property
    def warning(self) -> str | None:
        """What to tell the user about a non-loopback ``host``, or None."""
        if self.loopback:
            return None
        return (
            f"warning: --host {self.host} is not a loopback address: the web viewer (port "
            f"{self.web_port}) and the recording (gRPC port {self.grpc_port}) are reachable "
            "from the network"
        )


def _bracketed(host: str) -> str:
    return f"[{host}]" if ":" in host else host


def check_web_address(host: str, web_port: int, grpc_port: int) -> WebAddress:
    """The address to serve on, checked before any work: ``host`` resolves to an address of
    this machine, the ports are valid, distinct and free there. Raises RerunError with one line
    naming the bad value and how to pick another."""
    for flag, port in (("--web-port", web_port), ("--web-grpc-port", grpc_port)):
        if not 1 <= port <= 65535:
            raise RerunError(f"{flag} {port} is not a port; expected 1 to 65535")
    if web_port == grpc_port:
        raise RerunError(
            f"--web-port and --web-grpc-port are both {web_port}; the web viewer and its gRPC "
            "server need two ports"
        )
    family, ip = _resolve(host)
    for flag, port in (("--web-port", web_port), ("--web-grpc-port", grpc_port)):
        _require_free(family, ip, host, flag, port)
    return WebAddress(ip, web_port, grpc_port)


def check_free_port(host: str, port: int, flag: str = "--port") -> None:
    """Refuse, before any work, a ``port`` that cannot be bound on ``host`` (in use, or
    privileged): one line naming the port, the flag and the cause (as `check_web_address`).

    Raises:
        RerunError: naming ``flag``, the port and why.
    """
    _require_free(*_resolve(host), host, flag, port)


def _resolve(host: str) -> tuple[int, str]:
    """(address family, IP) ``host`` binds to, IPv4 first as for localhost."""
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError):
        raise RerunError(
            f"--host {host!r} is not an address; expected an IP address of this machine such as "
            f"{DEFAULT_HOST}"
        ) from None
    infos.sort(key=lambda i: i[0] != socket.AF_INET)
    return infos[0][0], str(infos[0][4][0])


def _require_free(family: int, ip: str, host: str, flag: str, port: int) -> None:
    with socket.socket(family, socket.SOCK_STREAM) as s:
        # As the viewer binary does: a port whose old connections linger in TIME_WAIT is free.
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((ip, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise RerunError(
                    f"port {port} ({flag}) on {ip} is in use by another program; pick a free "
                    f"one with {flag} P"
                ) from None
            if exc.errno == errno.EADDRNOTAVAIL:
                raise RerunError(
                    f"--host {host!r} is not an address of this machine; expected e.g. "
                    f"{DEFAULT_HOST}"
                ) from None
            if exc.errno == errno.EACCES:
                raise RerunError(
                    f"port {port} ({flag}) needs privileges on {ip}; pick one above 1023 with "
                    f"{flag} P"
                ) from None
            raise RerunError(f"cannot bind {ip}:{port} ({flag}): {exc.strerror}") from None


class WebViewer:
    """The viewer binary serving ``rrd`` at ``address``; a context manager (stopped on exit)."""

    def __init__(self, rrd: str | Path, address: WebAddress) -> None:
        self.rrd = Path(rrd)
        self.address = address
        self.process: subprocess.Popen[bytes] | None = None
        self._log: IO[str] | None = None  # the viewer's output, for a failure's message

    def command(self) -> list[str]:
        a = self.address
        cmd = [
            rerun_executable(),
            "--serve-web",
            "--bind",
            a.host,
            "--port",
            str(a.grpc_port),
            "--web-viewer-port",
            str(a.web_port),
        ]
        if not a.loopback:  # the page is then loaded from a non-localhost origin
            cmd += ["--cors-allow-origin", f"http://*:{a.web_port}"]
        return cmd

    def start(self, timeout: float = START_TIMEOUT) -> WebViewer:
        """Start serving; return once both ports accept connections. Raises RerunError."""
        if not self.rrd.is_file():
            raise RerunError(f"recording {str(self.rrd)!r} does not exist")
        self._log = tempfile.TemporaryFile(mode="w+")
        # A session of its own: Ctrl-C reaches this process, which then stops the viewer.
        self.process = subprocess.Popen(
            self.command(),
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            preexec_fn=child_setup(),  # ends with this process, even one killed by SIGKILL
            env={**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "warn")},
        )
        deadline = monotonic() + timeout
        waiting = [self.address.web_port, self.address.grpc_port]
        while waiting:
            if self.process.poll() is not None:
                raise self.failure(f"exited with code {self.process.returncode}")
            if monotonic() > deadline:
                raise self.failure(f"did not listen on port {waiting[0]} within {timeout:g} s")
            if _accepts(self.address.local_host, waiting[0]):
                waiting.pop(0)
            else:
                sleep(0.1)
        try:
            self._send()
        except Exception as exc:  # noqa: BLE001 - any failure to load is the viewer's
            raise self.failure(f"could not be sent the recording ({exc})") from None
        return self

    def _send(self) -> None:
        """The file's recordings to the server, their ids kept, and its blueprint made the
        active one (as the viewer does for a blueprint in a file it opens)."""
        import rerun as rr
        from rerun import bindings
        from rerun.chunk import RrdReader

        reader = RrdReader(self.rrd)
        recordings, blueprints = reader.recordings(), reader.blueprints()
        if not recordings:
            raise RerunError(f"recording {str(self.rrd)!r} holds no recording")
        for entry in recordings:
            rec = rr.RecordingStream(entry.application_id, recording_id=entry.recording_id,
                                     send_properties=False)
            rec.connect_grpc(self.address.local_grpc_url)
            rr.send_chunks(reader.store(store=entry), recording=rec)
            for bp_entry in (b for b in blueprints if b.application_id == entry.application_id):
                # the SDK's own route for a blueprint (rr.send_blueprint builds it from
                # rerun.blueprint objects; this one is read from the file)
                stream = rr.RecordingStream._from_native(bindings.new_blueprint(
                    application_id=bp_entry.application_id, make_default=False,
                    make_thread_default=False))
                storage = stream.memory_recording()
                rr.send_chunks(reader.store(store=bp_entry), recording=stream)
                bindings.send_blueprint(storage.storage, make_active=True, make_default=True,
                                        recording=rec.to_native())
            rec.flush(timeout_sec=START_TIMEOUT)
            rec.disconnect()

    def failure(self, what: str) -> RerunError:
        """A RerunError naming ``what`` happened, with the tail of the viewer's output."""
        tail = ""
        if self._log is not None:
            self._log.seek(0)
            tail = " ".join(self._log.read().split("stack backtrace:")[0].split())[-400:]
        self.stop()
        return RerunError(
            f"the Rerun web viewer for {str(self.rrd)!r} {what}"
            + (f" (viewer output: {tail})" if tail else "")
        )

    def running(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def stop(self, grace: float = 5.0) -> None:
        """Terminate the viewer binary (SIGTERM, then SIGKILL after ``grace`` s)."""
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> WebViewer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _accepts(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.5):
            return True
    except OSError:
        return False


def serve_until_stopped(
    rrd: str | Path, address: WebAddress, say: Callable[[str], None] = print
) -> None:
    """Serve ``rrd`` in the web viewer until SIGINT (Ctrl-C) or SIGTERM, then stop cleanly.

    Prints the URL to open and the ssh line that reaches it from another machine. Raises
    RerunError if the viewer cannot start or stops by itself.
    """
    stop = threading.Event()
    wanted = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in wanted}
    try:
        with WebViewer(rrd, address) as viewer:
            say(
                f"web viewer: {address.url}\n"
                f"  serving {rrd}; gRPC for a native viewer: {address.grpc_url}\n"
                f"  from another machine: {address.tunnel()}\n"
                "  then open the URL there; serving until interrupted (Ctrl-C or SIGTERM)"
            )
            while not stop.wait(0.2):
                if not viewer.running():
                    code = viewer.process.returncode if viewer.process is not None else None
                    raise viewer.failure(f"stopped by itself (code {code})")
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    say("stopped serving")
