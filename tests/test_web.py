"""--web: a written recording in the Rerun web viewer, on loopback, seen by a real browser.

The browser test needs Debian's chromium (which .ci/run installs); without it, it is skipped with
the reason, and fails under CI=true.
"""

from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
from pathlib import Path
from time import monotonic

import psutil
import pytest

from browser import Browser, line_pixels, plots_drawn, wait_for_plots
from helpers import in_process
from unicycle_mj.view.sinks import RerunError
from unicycle_mj.view.web import WebAddress, check_web_address

CLI = [sys.executable, "-m", "unicycle_mj.cli"]
SHORT = ["--preset", "paper-slow", "--duration", "3"]
"""The cheapest comparison that still draws every plot: the lane change starts at 2 s."""
BROWSER_TIMEOUT = 120.0  # [s]; the plots appear after 15-45 s on a software renderer


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def read_url(proc: subprocess.Popen, timeout: float = 150.0) -> tuple[str, list[str]]:
    """The URL of the ``web viewer:`` line, and every line up to the tunnel's."""
    lines: list[str] = []
    deadline = monotonic() + timeout
    while monotonic() < deadline:
        line = proc.stdout.readline()
        if line == "" and proc.poll() is not None:
            raise AssertionError(f"exited {proc.returncode}: {proc.stderr.read()[-2000:]}")
        lines.append(line)
        if "from another machine:" in line:
            found = [m for t in lines if (m := re.match(r"web viewer: (http://\S+)$", t))]
            assert found, lines
            return found[0].group(1), lines
    raise AssertionError(f"no URL printed within {timeout:g} s: {lines[-5:]}")


def listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every listening TCP socket of ``pid`` and its children."""
    procs = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    return {
        (c.laddr.ip, c.laddr.port)
        for p in procs
        for c in p.net_connections("tcp")
        if c.status == psutil.CONN_LISTEN
    }


@pytest.mark.slow
@pytest.mark.needs("chromium")
def test_web_viewer_in_headless_chromium_shows_the_comparison(tmp_path):
    web, grpc = free_port(), free_port()
    rrd = tmp_path / "c.rrd"
    proc = subprocess.Popen(
        [*CLI, "compare", *SHORT, "--out", str(rrd), "--web", "--web-port", str(web)]
        + ["--web-grpc-port", str(grpc)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url, lines = read_url(proc)
        assert url == (
            f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"
        )
        tunnel = f"ssh -N -L {web}:127.0.0.1:{web} -L {grpc}:127.0.0.1:{grpc} "
        assert any(tunnel in t for t in lines), lines
        assert rrd.is_file()  # written before it is served
        assert listening(proc.pid) == {("127.0.0.1", web), ("127.0.0.1", grpc)}

        with Browser() as browser:
            try:
                png, seconds, counts = wait_for_plots(browser, url, timeout=BROWSER_TIMEOUT)
            except TimeoutError as exc:
                shot = tmp_path / "timeout.png"
                shot.write_bytes(browser.screenshot())
                raise AssertionError(f"{exc}; last screenshot: {shot}") from None
        (tmp_path / "web.png").write_bytes(png)
        print(f"plots drawn {seconds:.1f} s after opening the page: {counts}")
        assert plots_drawn(counts)

        assert proc.poll() is None, "the server must stay up while browsers read"
        viewers = psutil.Process(proc.pid).children(recursive=True)
        assert viewers, "the viewer binary serves the recording"
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err[-2000:]
    assert "Traceback" not in err
    assert "stopped serving" in out
    gone, alive = psutil.wait_procs(viewers, timeout=5)
    assert not alive, f"the viewer outlived the server: {alive}"


def test_line_pixels_of_a_blank_page_are_none():
    """The check that the plots are drawn cannot pass on a page without them."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (1600, 900), (250, 250, 250)).save(buf, format="PNG")
    counts = line_pixels(buf.getvalue())
    assert set(counts.values()) == {0} and not plots_drawn(counts)


def one_line_error(r: subprocess.CompletedProcess, *words: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.mark.parametrize("flag", ["--web-port", "--web-grpc-port"])
def test_busy_port_fails_before_the_run(flag, tmp_path):
    rrd = tmp_path / "x.rrd"
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        other = "--web-grpc-port" if flag == "--web-port" else "--web-port"
        # an error path: in this process (the check before any run needs no process of its own)
        r = in_process("compare", *SHORT, "--out", str(rrd), "--web", flag, str(busy),
                       other, str(free_port()))
    one_line_error(r, f"port {busy}", "in use", f"{flag} P")
    assert not rrd.exists()  # checked before the run


@pytest.mark.parametrize(
    "args, words",
    [
        (["--serve"], ["--serve and --web"]),
        (["--out", ""], ["--web needs a recording"]),
        (["--host", "203.0.113.7"], ["--host '203.0.113.7'", "not an address of this machine"]),
        (["--web-port", "70000"], ["--web-port 70000", "1 to 65535"]),
        (["--web-port", "9000", "--web-grpc-port", "9000"], ["both 9000"]),
    ],
)
def test_bad_web_options_fail_in_one_line(args, words):
    r = in_process("compare", *SHORT, "--web", *args)
    one_line_error(r, *words)


def test_non_loopback_host_is_allowed_with_a_warning():
    address = check_web_address("0.0.0.0", free_port(), free_port())
    assert not address.loopback
    assert "reachable from the network" in address.warning
    assert address.url.startswith(f"http://{socket.gethostname()}:")  # for the network
    assert f":127.0.0.1:{address.web_port} " in address.tunnel()  # and through a tunnel
    assert check_web_address("localhost", free_port(), free_port()).warning is None


def test_url_and_tunnel():
    a = WebAddress("127.0.0.1", 9090, 9876)
    assert a.url == "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy"
    assert a.grpc_url == "rerun+http://127.0.0.1:9876/proxy"
    assert a.tunnel("ana", "lab") == "ssh -N -L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876 ana@lab"
    # bound to every interface: browsers elsewhere get the host name, this process loopback
    everywhere, v6 = WebAddress("0.0.0.0", 9090, 9876), WebAddress("::", 9090, 9876)
    assert everywhere.local_grpc_url == "rerun+http://127.0.0.1:9876/proxy"
    assert v6.local_grpc_url == "rerun+http://[::1]:9876/proxy"
    assert everywhere.grpc_url == f"rerun+http://{socket.gethostname()}:9876/proxy"


def test_missing_recording_fails_clearly(tmp_path):
    from unicycle_mj.view.web import WebViewer

    with pytest.raises(RerunError, match="does not exist"):
        WebViewer(tmp_path / "none.rrd", WebAddress("127.0.0.1", free_port(), free_port())).start()


def test_docs_screenshot_is_small():
    png = Path(__file__).resolve().parent.parent / "docs" / "images" / "web.png"
    assert png.is_file() and png.stat().st_size < 500_000


def test_the_viewer_idles_while_it_serves(tmp_path):
    """The viewer binary serving a recording sent to it uses no CPU between requests (given the
    file on its command line, rerun 0.41 keeps a thread at 100 % of a core)."""
    import rerun as rr
    import rerun.blueprint as rrb

    from unicycle_mj.view.web import WebViewer

    rrd = tmp_path / "small.rrd"
    rec = rr.RecordingStream("unicycle-mj-test", recording_id="idle")
    rec.save(rrd, default_blueprint=rrb.Blueprint(rrb.TimeSeriesView(origin="/x")))
    for i in range(50):
        rec.set_time("time", duration=i * 0.01)
        rec.log("x", rr.Scalars([float(i)]))
    rec.flush()
    rec.disconnect()
    with WebViewer(rrd, WebAddress("127.0.0.1", free_port(), free_port())) as viewer:
        server = psutil.Process(viewer.process.pid)
        before = server.cpu_times()
        sleep = 2.0
        psutil.wait_procs([server], timeout=sleep)
        after = server.cpu_times()
        assert viewer.running()
    busy = (after.user + after.system) - (before.user + before.system)
    print(f"the viewer used {busy:.2f} s of CPU in {sleep:g} s of serving")
    assert busy < 0.2 * sleep, f"the server used {busy:.2f} s of CPU in {sleep:g} s of idling"
