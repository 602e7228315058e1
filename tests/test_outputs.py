"""Outputs: nothing is lost (the .rrd and JSON survive a failing live sink or a failed run), an
unwritable output fails before running, existing files are overwritten only by a command that
runs, and --help says so."""

from __future__ import annotations

import math
import os
import re

import pytest

from helpers import (
    SHARP,
    SLOW,
    check_recording,
    cli,
    free_port,
    in_process,
    one_line_error,
    strict_json,
)
from unicycle_mj.view.readback import read_rrd


def test_sharp_lane_change_compare_keeps_json_and_recording(tmp_path):
    js, rrd = tmp_path / "r.json", tmp_path / "r.rrd"
    r = in_process("compare", *SHARP, "--json", str(js), "--out", str(rrd), cwd=tmp_path)
    one_line_error(r, "too sharp", f"the recording was written to {str(rrd)!r}")
    rep = strict_json(js.read_text())["runs"][0]
    assert rep["models"]["analytic"]["status"] == "left_path"
    data = read_rrd(rrd)
    n = len(data["/custom/analytic/tilt"]["Scalars:scalars"])
    assert n == math.floor(rep["models"]["analytic"]["failure"]["time"] / 0.01 + 1e-9) + 1


# 3. outputs
@pytest.mark.parametrize(
    "flag, target, words",
    [
        ("--out", "no/such/folder/x.rrd", ["folder", "does not exist"]),
        ("--out", "adir", ["is a directory"]),
        ("--json", "no/such/folder/x.json", ["--json", "cannot be written"]),
        ("--json", "adir", ["--json", "cannot be written"]),
    ],
)
def test_unwritable_output_fails_before_running(flag, target, words, tmp_path):
    (tmp_path / "adir").mkdir()
    r = in_process("compare", *SLOW, flag, str(tmp_path / target), cwd=tmp_path)
    one_line_error(r, *words)
    assert r.stdout == ""  # nothing ran
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]


def test_spawn_without_display_keeps_the_recording(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    rrd, js = tmp_path / "s.rrd", tmp_path / "s.json"
    r = cli("compare", *SLOW, "--spawn", "--out", str(rrd), "--json", str(js), env=env)
    one_line_error(r, "no Rerun viewer could start", f"was written to {str(rrd)!r}")
    check_recording(rrd)
    assert strict_json(js.read_text())["runs"][0]["models"]["mujoco"]["status"] == "ok"


def test_connect_to_nothing_keeps_the_recording(tmp_path):
    rrd = tmp_path / "c.rrd"
    url = f"rerun+http://127.0.0.1:{free_port()}/proxy"
    r = cli("compare", *SLOW, "--connect", url, "--out", str(rrd))
    one_line_error(r, "no Rerun viewer listens at", url, f"was written to {str(rrd)!r}")
    check_recording(rrd)


def test_existing_outputs_are_overwritten_and_kept_on_rejection(tmp_path):
    """The policy (documented in --help): --out and --json files are overwritten; a command
    rejected by its checks leaves them as they were."""
    rrd, js = tmp_path / "old.rrd", tmp_path / "old.json"
    rrd.write_bytes(b"old")
    js.write_text("old")
    r = in_process("compare", *SLOW, "--gravity", "-1", "--out", str(rrd), "--json", str(js))
    one_line_error(r, "gravity = -1.0")
    assert rrd.read_bytes() == b"old" and js.read_text() == "old"
    r = in_process("compare", *SLOW, "--out", str(rrd), "--json", str(js))  # the same writers
    assert r.returncode == 0, r.stderr
    check_recording(rrd)
    assert strict_json(js.read_text())["runs"][0]["scenario"]["name"] == "paper-slow"


@pytest.mark.parametrize("command", ["compare", "stability", "convergence", "sweep"])
def test_help_documents_overwriting(command):
    r = in_process(command, "--help")
    text = " ".join(r.stdout.split())
    assert re.search(r"--out OUT .{0,100}?overwritten\)", text), text
    assert "--json FILE|- write the JSON report to FILE (overwritten if it exists)" in text
    if command == "compare":
        assert "a rejected command leaves existing files untouched" in text


def test_top_level_help_states_the_output_policy():
    text = " ".join(in_process("--help").stdout.split())
    assert "Output files (--out, --json, --screenshot) are overwritten if they exist, whole or not" in text
