"""Progress on stderr: a line per stage or point when stderr is not a terminal, --quiet
silences it, stdout (the JSON with --json -) never gets any."""

from __future__ import annotations

import io
import json
import sys
import types
from dataclasses import dataclass

from helpers import in_process
from unicycle_mj.cli import main
from unicycle_mj.progress import Progress
from unicycle_mj.studies import STUDIES, Study


def test_lines_when_not_a_terminal():
    out = io.StringIO()
    with Progress("sweep", stream=out) as p:
        p.stage("3 points")
        for i in range(1, 4):
            p.advance(i, 3)
    assert out.getvalue().splitlines() == [
        "sweep: 3 points", "sweep: 1/3 points done", "sweep: 2/3 points done",
        "sweep: 3/3 points done",
    ]
    quiet = io.StringIO()
    with Progress("sweep", quiet=True, stream=quiet) as p:
        p.stage("x")
        p.advance(1, 1)
    assert quiet.getvalue() == ""


def test_sweep_reports_each_point_on_stderr_only(tmp_path):
    # in this process: its stdout and stderr captured apart, neither a terminal, as a pipe's
    argv = ["sweep", "--speeds", "1,2", "--duration", "0.2", "--jobs", "1", "--out", "",
            "--json", "-"]
    r = in_process(*argv, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["complete"] is True
    lines = r.stderr.splitlines()
    assert "sweep: 2 points on 1 worker(s)" in lines
    assert "sweep: 1/2 points done" in lines and "sweep: 2/2 points done" in lines
    q = in_process(*argv, "--quiet", cwd=tmp_path)
    assert q.returncode == 0, q.stderr
    assert not [x for x in q.stderr.splitlines() if x.startswith("sweep:")]


@dataclass
class _Result:
    stages: list

    def as_dict(self) -> dict:
        return {"stages": self.stages}

    def text(self) -> str:
        return "fake study"


def test_a_study_that_takes_progress_gets_it(monkeypatch, capsys):
    module = types.ModuleType("fake_study_for_progress")

    def run(quick: bool = False, progress=None) -> _Result:
        stages = ["free rolling", "steady turning"]
        for s in stages:
            progress.stage(s)
        return _Result(stages)

    module.run = run
    monkeypatch.setitem(sys.modules, module.__name__, module)
    monkeypatch.setitem(STUDIES, "fake", Study("fake", "a fake", module.__name__))
    assert main(["fake", "--json", "-"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["stages"] == ["free rolling", "steady turning"]
    assert [x for x in cap.err.splitlines() if x.startswith("fake:")] == [
        "fake: running", "fake: free rolling", "fake: steady turning", "fake: done"]
    assert main(["fake", "--json", "-", "--quiet"]) == 0
    assert "fake:" not in capsys.readouterr().err


def test_a_study_without_progress_still_reports_its_start_and_end(capsys, cached_audit):
    assert main(["audit", "--json", "-"]) in (0, 1)
    err = capsys.readouterr().err.splitlines()
    assert "audit: running" in err and "audit: done" in err
