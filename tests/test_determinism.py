"""Determinism: the same command gives bit-identical JSON and recordings (studies apart from
their top-level timing), also with failing runs and any number of sweep workers. (Compare-JSON
determinism is in test_compare.py.)"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from analytic.presets import preset
from analytic.simulate import simulate as simulate_analytic
from analytic.state import State
from helpers import (
    SHARP,
    cli,
    in_process,
    strict_json,
)
from unicycle_mj.cli import split_timing
from unicycle_mj.report import dumps
from unicycle_mj.sim.simulate import simulate as simulate_mujoco
from unicycle_mj.view.readback import read_rrd


# 5. determinism
def test_simulate_mujoco_json_is_bit_identical(tmp_path):
    outs = []
    for run in (in_process, cli):  # this process, then a fresh one
        js = tmp_path / f"m{run.__name__}.json"
        r = run("simulate", "--model", "mujoco", *SHARP, "--json", str(js))
        assert r.returncode == 0, r.stderr
        outs.append(js.read_bytes())
    assert outs[0] == outs[1]
    rep = strict_json(outs[0])
    assert rep["status"] == "slider_limit" and rep["warnings"] == []  # the axle's end first


def test_sweep_json_and_map_are_bit_identical(tmp_path):
    outs, maps = [], []
    for k, jobs in enumerate(("2", "2", "1")):
        js, rrd = tmp_path / f"s{k}.json", tmp_path / f"s{k}.rrd"
        # two fresh processes on 2 workers each, then one worker in this process
        r = (cli if jobs == "2" else in_process)(
            "sweep",
            "--speeds",
            "1,5",
            "--lengths",
            "1.7,12",
            "--jobs",
            jobs,
            "--no-progress",
            "--json",
            str(js),
            "--out",
            str(rrd),
        )
        assert r.returncode == 0, r.stderr
        outs.append(js.read_bytes())
        maps.append(read_rrd(rrd))
    assert outs[0] == outs[1] == outs[2]  # also independent of the number of workers
    rep = strict_json(outs[0])
    assert rep["summary"]["n_points"] == 4 and "ok" in rep["summary"]["outcomes"]
    assert any(r["models"]["analytic"]["status"] != "ok" for r in rep["runs"])
    for entity, cols in maps[0].items():
        assert cols.keys() == maps[1][entity].keys(), entity
        for name, v in cols.items():
            if name.startswith("RecordingInfo:"):  # the recording's start time
                continue
            assert np.array_equal(np.asarray(v), np.asarray(maps[1][entity][name])), name


def test_failing_trajectories_are_deterministic():
    sc = preset("paper-slow")
    sc = replace(sc, initial=State(w2=sc.speed / sc.params.radius, tilt=0.6, w1=1.0))
    for sim in (simulate_analytic, simulate_mujoco):
        x, y = sim(sc), sim(sc)
        assert x.status == y.status and x.warnings == y.warnings
        xs, ys = (*x.state, *x.path, x.force, x.time), (*y.state, *y.path, y.force, y.time)
        for f, g in zip(xs, ys, strict=True):
            assert np.array_equal(f, g, equal_nan=True)


TIMING_WORDS = ("runtime", "wall", "elapsed", "timing")


def keys_anywhere(obj, where=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield f"{where}/{k}", k
            yield from keys_anywhere(v, f"{where}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from keys_anywhere(v, f"{where}/{i}")


@pytest.mark.parametrize(
    "argv", [["stability", "--no-mujoco", "--out", "x.rrd"], ["fidelity", "--quick"]]
)
def test_study_json_is_bit_identical_apart_from_top_level_timing(argv, tmp_path):
    reps = []
    for k, run in enumerate((in_process, cli)):  # this process, then a fresh one
        js = tmp_path / f"r{k}.json"
        r = run(*argv, "--json", str(js), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        reps.append(strict_json(js.read_text()))
    timing = [rep.pop("timing") for rep in reps]
    assert "/runtime_s" in timing[0] and timing[0].keys() == timing[1].keys()
    assert dumps(reps[0]) == dumps(reps[1])
    stray = [p for p, k in keys_anywhere(reps[0]) if any(w in k for w in TIMING_WORDS)]
    assert stray == []


def test_split_timing_moves_every_wall_clock_key():
    rep = {
        "a": 1,
        "runtime_s": 2.0,
        "rows": [{"x": 1, "wall_time_s": 0.1}, {"x": 2, "runtime_s": 0.2}],
        "nested": {"sweeps": {"tied": {"rows": [{"runtime_s": 0.3, "y": None}]}}},
    }
    out = split_timing(rep)
    assert out == {
        "a": 1,
        "rows": [{"x": 1}, {"x": 2}],
        "nested": {"sweeps": {"tied": {"rows": [{"y": None}]}}},
        "timing": {
            "/runtime_s": 2.0,
            "/rows/0/wall_time_s": 0.1,
            "/rows/1/runtime_s": 0.2,
            "/nested/sweeps/tied/rows/0/runtime_s": 0.3,
        },
    }
    assert rep["runtime_s"] == 2.0  # the formatter's report is not changed
    assert split_timing({"a": 1}) == {"a": 1}


# every command's quick form in two processes with different hash seeds
SEEDED_CLI = [sys.executable, "-m", "unicycle_mj"]


COMMANDS = [
    ["gains", "--speed", "2"],
    ["simulate", "--model", "mujoco", "--preset", "paper-fast", "--duration", "1"],
    ["compare", "--preset", "paper-slow", "--duration", "1", "--out", ""],
    ["sweep", "--speeds", "1,2,3", "--duration", "0.5", "--jobs", "2", "--out", "", "--quiet"],
    ["stability", "--no-mujoco", "--out", ""],
    ["fidelity", "--quick"],
]
"""The quick forms of the commands (crossval --quick and convergence --quick take a minute
each and are left to their own tests; the audit is compared with this session's, below)."""


def other_seed() -> str:
    """A hash seed other than this session's: 4242, or 0 (no randomisation) in a session of 4242."""
    return "0" if os.environ.get("PYTHONHASHSEED") == "4242" else "4242"


def run_seeded(argv: list[str], seed: str | None, cwd) -> dict:
    """The command's JSON in a fresh process of hash seed ``seed``, or (None) in this process."""
    if seed is None:
        r = in_process(*argv, "--json", "-", cwd=cwd)
    else:
        env = {**os.environ, "PYTHONHASHSEED": seed}
        r = subprocess.run([*SEEDED_CLI, *argv, "--json", "-"], capture_output=True, text=True,
                           env=env, cwd=cwd, timeout=600)
    assert r.returncode in (0, 1), r.stderr  # 1: a study whose checks did not all pass
    rep = json.loads(r.stdout)
    rep.pop("timing", None)
    return rep


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda a: a[0])
def test_json_identical_across_hash_seeds(tmp_path, argv):
    """This session's hash seed (in process) against another's (a fresh process); the sweep's
    2 workers are forked from a fresh process of each seed (not from the test session)."""
    if argv[0] == "sweep":
        first = run_seeded(argv, "0", tmp_path)
    else:
        first = run_seeded(argv, None, tmp_path)
    second = run_seeded(argv, "4242" if argv[0] == "sweep" else other_seed(), tmp_path)
    assert json.dumps(first) == json.dumps(second)
    assert first["provenance"]["command"][:2] == ["unicycle-mj", argv[0]]


@pytest.mark.slow
def test_audit_json_identical_across_hash_seeds(tmp_path, audit_result):
    """The audit's CLI in a process of another hash seed against this session's audit (one
    symbolic derivation in a subprocess, not two)."""
    rep = run_seeded(["audit"], other_seed(), tmp_path)
    assert rep.pop("provenance")["command"][:2] == ["unicycle-mj", "audit"]
    assert json.dumps(rep) == json.dumps(json.loads(dumps(split_timing(audit_result.as_dict()))))
