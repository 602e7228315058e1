"""The recorder process (`unicycle_mj.view.recorder`) and the deferred Rerun calls it replays
(`unicycle_mj.view.calls`): the same recording as the layout logged in process, value by
value and view by view; the console script's comparison never imports Rerun itself; a
recorder that died is replaced by writing in process; errors come back from it; bad input and
a stop leave no file and no process behind."""

from __future__ import annotations

import json
import pickle
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from helpers import children, free_port, in_process, recording_differences
from unicycle_mj.provenance import current
from unicycle_mj.view import calls, sinks
from unicycle_mj.view.layout import _layout, log_comparisons
from unicycle_mj.view.readback import read_rrd
from unicycle_mj.view.recorder import wanted

SHORT = ["compare", "--preset", "paper-fast", "--duration", "1"]
UNTIMED = frozenset({"RecordingInfo:start_time"})  # when the recording began: run to run


def views(path: Path) -> list[str]:
    """The blueprint of a recording, chunk by chunk, its random view ids masked."""
    reader = RrdReader(str(path))
    (store,) = reader.blueprints()
    out = []
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        cols = {n: batch.column(n).to_pylist() for n in batch.schema.names
                if "RowId" not in n and not pa.types.is_timestamp(batch.column(n).type)
                and not pa.types.is_integer(batch.column(n).type)}
        text = re.sub(r"\[(\d+, ){15}\d+\]", "ID", str(sorted(cols.items())))
        out.append(re.sub(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", "ID",
                          text))
    return sorted(out)


@pytest.fixture(scope="module")
def both_ways(tmp_path_factory, preset_runs):
    """Both presets logged in process, and recorded, pickled and replayed (as the recorder
    process does, here without a fork)."""
    runs = [preset_runs[("paper-slow", "continuous")], preset_runs[("paper-fast", "continuous")]]
    folder = tmp_path_factory.mktemp("recorder")
    log_comparisons(runs, folder / "live.rrd")
    write, layout = _layout(runs)
    with calls.recorded():
        script = calls.Script()
        write(script)
        blueprint = layout()
    assert not calls.recording_now()
    script, blueprint = pickle.loads(pickle.dumps((script, blueprint)))
    sinks.send(lambda rec: calls.replay(script, rec), calls.evaluate(blueprint),
               folder / "replayed.rrd", provenance=current())
    log_comparisons(runs, folder / "live-after.rrd")  # no deferred object kept for it
    assert recording_differences(folder / "live.rrd", folder / "live-after.rrd", UNTIMED) == []
    return folder / "live.rrd", folder / "replayed.rrd", script


def test_a_replayed_layout_is_the_recording_logged_in_process(both_ways):
    live, replayed, script = both_ways
    assert len(script.calls) > 100 and {name for name, *_ in script.calls} == {
        "log", "send_columns"}
    assert recording_differences(live, replayed, UNTIMED) == []
    assert views(live) == views(replayed) and len(views(live)) > 50


def test_deferred_calls_are_made_once_each_in_order():
    with calls.recorded():
        column = calls.rr.TimeColumn("time", duration=np.arange(3.0))
        style = calls.rrb.PlotLegend(corner="LeftTop")
        script = calls.Script()
        script.send_columns("a", [column], calls.rr.Scalars.columns(scalars=np.ones(3)))
        script.send_columns("b", [column], calls.rr.Scalars.columns(scalars=np.zeros(3)))
        script.log("c", calls.rr.Scalars(1.0), static=True)
    assert isinstance(column, calls.Deferred) and repr(column) == "rr.TimeColumn(...)"
    assert not isinstance(calls.rr.TimeColumn, calls.Deferred)  # outside: Rerun's own

    made: list[tuple] = []

    class Stream:
        def send_columns(self, entity, index, columns):
            made.append(("send_columns", entity, index[0], columns))

        def log(self, entity, archetype, static=False):
            made.append(("log", entity, archetype, static))

    calls.replay(pickle.loads(pickle.dumps(script)), Stream())
    assert [(m[0], m[1]) for m in made] == [("send_columns", "a"), ("send_columns", "b"),
                                            ("log", "c")]
    assert made[0][2] is made[1][2]  # one time column for both series, as logged in process
    assert made[2][3] is True and type(made[2][2]).__name__ == "Scalars"
    assert type(calls.evaluate(style)).__name__ == "PlotLegend"


@pytest.mark.parametrize("argv, expected", [
    (["compare"], True),
    (["compare", "--preset", "paper-slow", "--out", "x.rrd"], True),
    (["compare", "--out", ""], False),
    (["compare", "--out="], False),
    (["compare", "--serve"], False),
    (["compare", "--connect=rerun+http://h:1/proxy"], False),
    (["compare", "--screenshot", "x.png"], False),
    (["compare", "-h"], False),
    (["sweep", "--out", "x.rrd"], False),
    ([], False),
])
def test_the_recorder_is_started_for_a_comparison_writing_only_a_file(argv, expected):
    assert wanted(argv) is expected


PARENT = """
import os, sys
import unicycle_mj.cli as cli
from unicycle_mj.lifetime import process_defaults
from unicycle_mj.view import recorder
mode, argv = sys.argv[1], sys.argv[2:]
process_defaults()
recorder.start(argv)  # as the console script does for these arguments
if mode == "kill":
    os.kill(recorder._STARTED[0].pid, 9)
    os.waitpid(recorder._STARTED[0].pid, 0)
pid = recorder._STARTED[0].pid if recorder._STARTED else None
real, real_exit = cli.main, os._exit
def state():  # the recorder as the command left it: gone (reaped) or still there
    return "none" if pid is None else "there" if os.path.exists(f"/proc/{pid}") else "gone"
def main():
    code = real(argv)
    print("RERUN_IMPORTED", "rerun" in sys.modules, "AFTER_MAIN", state(), file=sys.stderr)
    return code
def exit_(code):
    print("AT_EXIT", state(), file=sys.stderr)
    real_exit(code)
import atexit  # an exit through SystemExit (a usage error) runs it; os._exit runs exit_
atexit.register(lambda: print("AT_EXIT", state(), file=sys.stderr))
cli.main, os._exit = main, exit_
cli.entry()
"""


def console(mode: str, *argv: str, cwd: Path) -> subprocess.CompletedProcess:
    """`unicycle_mj.cli.entry` on ARGV (``mode`` kill: its recorder killed first), reporting
    whether the command's own process imported Rerun."""
    return subprocess.run([sys.executable, "-c", PARENT, mode, *argv], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("mode", ["recorder", "kill"])
def test_the_console_script_writes_the_file_through_its_recorder(tmp_path, mode):
    """The recording the command writes is the one written in process; its own process never
    imports Rerun (the recorder did), and where the recorder is gone it writes it itself."""
    r = console(mode, *SHORT, "--out", "a.rrd", "--json", "a.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "recording written to a.rrd"
    imported = "True" if mode == "kill" else "False"
    assert f"RERUN_IMPORTED {imported} AFTER_MAIN gone" in r.stderr  # reaped once it answered
    assert in_process(*SHORT, "--out", "b.rrd", "--json", "b.json", cwd=tmp_path).returncode == 0
    assert recording_differences(tmp_path / "a.rrd", tmp_path / "b.rrd", UNTIMED) == []
    assert json.loads((tmp_path / "a.json").read_text()) == json.loads(
        (tmp_path / "b.json").read_text())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "a.rrd", "b.json", "b.rrd"]


@pytest.mark.parametrize("serves", [True, False])
def test_a_recorder_the_command_does_not_use_is_ended(tmp_path, serves):
    """Started for a command line that turns out not to write only a file (an abbreviation
    `wanted` does not read: it serves) or not to run (a usage error): `compare` stops it as
    soon as it knows, the console script at its exit in any case."""
    argv = ["compare", "--preset", "paper-fast", "--duration", "0.2" if serves else "no"]
    if serves:
        argv += ["--out", "x.rrd", "--ser", "--port", str(free_port())]
    proc = subprocess.Popen([sys.executable, "-c", PARENT, "recorder", *argv], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if serves:  # it serves until stopped: stopped once it says so
        assert proc.stdout is not None
        for line in proc.stdout:
            if line.startswith("serving"):
                break
        proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=60)[1]
    assert err.count("AT_EXIT gone") == 1, err
    if serves:
        assert "RERUN_IMPORTED True AFTER_MAIN gone" in err, err
    else:
        assert proc.returncode == 2 and "--duration" in err


def test_a_recording_to_stdout_goes_to_the_commands_stdout(tmp_path):
    r = subprocess.run([sys.executable, "-m", "unicycle_mj", *SHORT, "--out", "/dev/stdout"],
                       cwd=tmp_path, capture_output=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count(sinks.RRD_FOOTER) >= 1 and len(r.stdout) > 100_000
    assert r.stdout.rstrip().endswith(b"recording written to /dev/stdout")
    assert list(tmp_path.iterdir()) == []


ERROR = """
import os, signal, sys, time
from unicycle_mj.view import calls, recorder
if sys.argv[1] == "odd-error":  # an exception that pickles but does not load again
    class TwoArgs(Exception):
        def __init__(self, a, b):
            super().__init__(f"{a} and {b}")
    def failing(script, rec):
        raise TwoArgs("this", "that")
    calls.replay = failing
if sys.argv[1] == "stopped-mid-job":  # the child's replay hangs once its file is open
    def hanging(script, rec, replay=calls.replay):
        replay(script, rec)
        time.sleep(60)
    calls.replay = hanging
    def interrupt(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGALRM, interrupt)
    signal.alarm(3)
recorder.start(["compare"])
if sys.argv[1] == "unused":
    pid = recorder._STARTED[0].pid
    recorder.stop()
    print("stopped" if not os.path.exists(f"/proc/{pid}") else "left running")
    sys.exit()
from unicycle_mj.view import calls
from unicycle_mj.view.recorder import Job, take
with calls.recorded():
    script, blueprint = calls.Script(), calls.rrb.Blueprint()
    script.log("x", calls.rr.Scalars(1.0), static=True)
    if sys.argv[1] == "bad-call":
        script.log("y", calls.rr.NoSuchArchetype(1.0))
try:
    take().record(Job(script, blueprint, sys.argv[2], {"command": ["x"], "versions": {}}))
    print("written")
except Exception as exc:
    print(type(exc).__name__, exc)
except KeyboardInterrupt:
    print("interrupted", sorted(os.listdir(os.path.dirname(sys.argv[2]))))
recorder.stop()
"""


@pytest.mark.parametrize("case, path, expected", [
    ("good", "{tmp}/x.rrd", "written"),
    ("unused", "{tmp}/x.rrd", "stopped"),
    ("odd-error", "{tmp}/x.rrd", "RerunError TwoArgs: this and that"),
    ("stopped-mid-job", "{tmp}/x.rrd", "interrupted []"),  # its temp file removed
    ("good", "{tmp}/no/such/folder/x.rrd", "RerunError"),
    ("bad-call", "{tmp}/x.rrd", "AttributeError module 'rerun' has no attribute"),
])
def test_the_recorders_errors_are_raised_by_the_command(tmp_path, case, path, expected):
    target = path.format(tmp=tmp_path)
    r = subprocess.run([sys.executable, "-c", ERROR, case, target], capture_output=True,
                       text=True, timeout=120)
    assert r.stdout.startswith(expected), r.stdout + r.stderr
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == (["x.rrd"] if expected == "written" else [])  # and no temp file
    if expected == "written":
        assert "/x" in read_rrd(target)


def test_bad_input_leaves_no_file_and_no_recorder(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "unicycle_mj", *SHORT, "--speed", "-1",
                             "--out", "x.rrd"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "-1" in err
    assert list(tmp_path.iterdir()) == []


def test_a_stopped_comparison_leaves_no_file_and_no_recorder(tmp_path):
    from test_lifetime import gone_within, in_the_model_runs

    proc = subprocess.Popen([sys.executable, "-m", "unicycle_mj", "compare", "--preset",
                             "paper-slow", "--duration", "1000", "--out", "x.rrd"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    in_the_model_runs(proc.pid)
    (child,) = children(proc.pid)  # the recorder
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=15)[1]
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.strip().splitlines() == ["unicycle-mj compare: stopped by SIGTERM"]
    assert gone_within({child}, 5)
    assert list(tmp_path.iterdir()) == []
