"""Errors: no traceback for any input, a closed pipe exits quietly, absurd results are flagged,
another model file's changes are reported, a server reachable from the network is warned of."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analytic.presets import preset
from analytic.state import PathState, State
from analytic.trajectory import Trajectory
from helpers import in_process
from unicycle_mj.sim.model import DEFAULT_MJCF
from unicycle_mj.simulators import flag_implausible, force_bound

CLI = [sys.executable, "-m", "unicycle_mj"]


def cli(*argv: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *argv], capture_output=True, text=True, timeout=timeout,
                          cwd=cwd)


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["gains", "--speed", "1e300"], "--speed 1e300"),
        (["gains", "--speed=-1e-310"], "--speed -1e-310"),
        (["simulate", "--speed", "1e-300", "--offset", "1", "--length", "12"], "--speed 1e-300"),
        (["simulate", "--preset", "paper-slow", "--gravity", "1e300"], "--gravity 1e300"),
    ],
)
def test_overflow_is_one_line_naming_the_input(tmp_path, argv, flag):
    r = in_process(*argv, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr
    (line,) = r.stderr.strip().splitlines()
    assert flag in line and "out of physical scale" in line


def test_absurd_speed_runs_say_they_diverged(tmp_path):
    r = cli("compare", "--speed", "1e300", "--offset", "1", "--length", "12", "--duration",
            "0.1", "--out", "", "--json", "-", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr
    models = json.loads(r.stdout)["runs"][0]["models"]
    assert {m["status"] for m in models.values()} == {"diverged"}
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT after MuJoCo's warnings


def test_closed_pipe_exits_quietly(tmp_path):
    proc = subprocess.Popen([*CLI, "gains", "--speed", "1", "--json", "-"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # the reader is gone before the first byte
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 128 + signal.SIGPIPE
    assert err.startswith("gains at v = 1 m/s")  # the table (stderr with --json -), then nothing
    assert "Traceback" not in err and "Error" not in err and "Exception" not in err


def test_compare_into_head(tmp_path):
    r = subprocess.run(
        f"{sys.executable} -m unicycle_mj compare --json - --out '' | head -1",
        shell=True, capture_output=True, text=True, cwd=tmp_path, timeout=300,
    )
    assert r.stdout == "{\n"
    assert "Traceback" not in r.stderr and "Exception" not in r.stderr


def test_absurd_force_is_flagged_not_ok():
    sc = preset("paper-slow")
    n = 5
    traj = Trajectory("mujoco", np.arange(n) * 0.01, State(*np.zeros((10, n))),
                      PathState(*np.zeros((3, n))), np.array([1.0, 2.0, 1e17, 3.0, 1e17]),
                      np.zeros((n, 2)))
    flagged = flag_implausible(traj, sc)
    assert flagged.status.kind == "diverged" and flagged.status.time == pytest.approx(0.02)
    assert "1e+17 N" in flagged.warnings[0] and "not a physical result" in flagged.warnings[0]
    assert force_bound(sc) == pytest.approx(1000 * 15 * 9.81)


def test_absurd_force_in_a_run_is_flagged(tmp_path):
    # an axle long enough for the point mass to go on until the force is absurd (on the 0.3 m
    # one the run ends at its end first, status slider_limit at 3.39 s); the end of this one,
    # at 6.02 s, comes after the absurd force at 4.6 s, which is the run's failure
    r = in_process("simulate", "--preset", "paper-slow", "--point-mass", "1e8", "--set",
                   "params.axle_half_length=1e6", "--json", "-", cwd=tmp_path)
    rep = json.loads(r.stdout)
    assert rep["status"] == "diverged" and rep["failure"]["time"] == pytest.approx(4.6)
    assert any("not a physical result" in w for w in rep["warnings"])


def test_model_file_changing_actuator_and_ground_is_reported(tmp_path):
    xml = DEFAULT_MJCF.read_text()
    xml = xml.replace('gear="1" ctrllimited="false"', 'gear="2" ctrllimited="true" '
                      'ctrlrange="-1 1"')
    ground = '<geom name="ground" class="contact" type="plane"'
    xml = xml.replace(ground, f'{ground} pos="0 0 -0.01"')
    assert 'ctrlrange="-1 1"' in xml and 'pos="0 0 -0.01"' in xml  # both edits took
    (tmp_path / "geared.xml").write_text(xml)
    # in this process: what is checked is the report (MuJoCo's log would land in cwd here too)
    r = in_process("simulate", "--model", "mujoco", "--preset", "paper-slow", "--duration", "4",
                   "--mjcf", "geared.xml", "--json", "-", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    text = "\n".join(rep["warnings"])
    assert "actuator 'u' gear: 2 (shipped model: 1)" in text
    assert "actuator 'u' ctrlrange: -1, 1" in text
    assert "geom 'ground' pos" in text
    assert rep["u_max"] == pytest.approx(2.0)  # the applied force: gear 2 x the clamped 1
    plain = json.loads(in_process("simulate", "--model", "mujoco", "--preset", "paper-slow",
                                  "--duration", "4", "--json", "-", cwd=tmp_path).stdout)
    assert plain["warnings"] == [] and plain["u_max"] > 2.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["geared.xml"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serving_beyond_loopback_is_allowed_with_a_warning(tmp_path):
    proc = subprocess.Popen(
        [*CLI, "compare", "--preset", "paper-slow", "--duration", "0.3", "--out", "",
         "--serve", "--host", "0.0.0.0", "--port", str(_free_port())],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    for line in proc.stdout:
        if line.startswith("serving"):
            break
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "--host 0.0.0.0 is not a loopback address: the server is reachable from the " \
           "network" in err


def test_serving_on_a_host_name_is_refused_before_running(tmp_path, capsys):
    from unicycle_mj.cli import main

    assert main(["compare", "--preset", "paper-slow", "--out", "", "--serve", "--host",
                 "localhost"]) == 2
    err = capsys.readouterr().err
    assert "--host 'localhost' is a name" in err and "127.0.0.1" in err
