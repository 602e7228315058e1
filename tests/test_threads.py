"""Runs in threads: the compiled loops are re-entrant (no process-wide run lock), MuJoCo's
process-wide callbacks are held for all the runs of a process at once, and what several threads
fly is the same to the bit as what one thread flies, on every loop, mixed."""

from __future__ import annotations

import copy
import dataclasses
import json
import threading
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
import pytest

from analytic.controllers import ActuatorLimit, PolePlacement
from analytic.presets import preset
from analytic.scenario import ControlMode
from analytic.simulate import simulate as simulate_analytic
from unicycle_mj.comparison import concurrently, run_models
from unicycle_mj.sim import compiled
from unicycle_mj.sim import simulate as simulate_module
from unicycle_mj.sim.model import load_model
from unicycle_mj.sim.simulate import simulate
from unicycle_mj.studies.sweep import grid, run_sweep

SC = dataclasses.replace(preset("paper-fast"), duration=1.5)
HELD = dataclasses.replace(SC, control=ControlMode("held", 0.01))
MODEL = load_model(SC.params)
CTRL = PolePlacement.design(SC.speed, SC.params)


def _values(tr) -> list[np.ndarray]:
    return [*tr.state, *tr.path, tr.force, *tr.reaction, tr.contact_point[0], tr.time]


def _same(a, b) -> None:
    assert a.status == b.status and a.loop == b.loop
    for u, v in zip(_values(a), _values(b), strict=True):
        np.testing.assert_array_equal(u, v)


RUNS = {
    "compiled continuous": lambda: simulate(SC, CTRL, model=MODEL, loop="compiled"),
    "compiled held": lambda: simulate(HELD, CTRL, model=MODEL, loop="compiled"),
    # a Python controller: the Python loop, its own mjcb_control (held alone)
    "python continuous": lambda: simulate(SC, ActuatorLimit(CTRL, 30.0), model=MODEL),
    "python held": lambda: simulate(HELD, CTRL, model=MODEL, loop="python"),
    "analytic compiled": lambda: simulate_analytic(SC, CTRL),
}


def test_runs_in_threads_are_the_runs_of_one_thread():
    """Every kind of run, several of each, over three threads at once: each trajectory equals
    the one flown alone, to the bit."""
    alone = {name: run() for name, run in RUNS.items()}
    assert alone["python continuous"].loop == "python"
    order = [name for name in RUNS for _ in range(2)]
    with ThreadPoolExecutor(3) as ex:
        together = list(ex.map(lambda name: (name, RUNS[name]()), order))
    for name, tr in together:
        _same(alone[name], tr)


def test_two_compiled_runs_step_at_once():
    """No run lock: two compiled runs are inside their loops at the same time. The global
    projection of each run's first sample (a call from C back into the path) waits until the
    other run has reached its own; runs one at a time would never meet (the barrier breaks)."""
    meet = threading.Barrier(2, timeout=30)

    def run() -> object:
        path = copy.deepcopy(SC.path)
        locate = path.locate_scalar
        first = [True]

        def waiting(px: float, py: float, hint: float | None):
            if first[0]:
                first[0] = False
                meet.wait()
            return locate(px, py, hint)

        object.__setattr__(path, "locate_scalar", waiting)
        assert compiled.path_table(path) is not None  # still the compiled loop's path
        return simulate(dataclasses.replace(SC, path=path), CTRL, model=MODEL, loop="compiled")

    with ThreadPoolExecutor(2) as ex:
        a, b = ex.map(lambda _: run(), range(2))
    _same(a, b)
    _same(a, RUNS["compiled continuous"]())


def test_a_python_control_callback_waits_for_the_compiled_runs():
    """mjcb_control is process-wide: the compiled runs share the compiled library's, and a
    Python loop's callback is installed only once none of them steps (and theirs only once it
    is done), set back to what was there when the last run ends."""
    assert compiled.load() is not None
    neutral = simulate_module.neutral_control()
    slot = simulate_module._slot("mjcb_control")
    before = slot.value
    holding, release, installed = threading.Event(), threading.Event(), threading.Event()

    def compiled_run() -> None:
        with simulate_module.control_callback_held(neutral):
            holding.set()
            release.wait(30)
            assert slot.value == neutral

    def python_run() -> None:
        with simulate_module.control_callback_held(lambda m, d: None):
            installed.set()

    first = threading.Thread(target=compiled_run)
    first.start()
    assert holding.wait(30)
    second = threading.Thread(target=python_run)
    second.start()
    assert not installed.wait(0.3)  # it waits while the compiled run steps
    with simulate_module.control_callback_held(neutral):  # another compiled run shares
        assert slot.value == neutral
    release.set()
    first.join(30)
    second.join(30)
    assert installed.is_set()
    assert slot.value == before and mujoco.get_mjcb_control() is None


def test_run_models_in_threads_is_run_models():
    a = run_models(SC)
    b = run_models(SC, threads=True)
    assert a.models == b.models
    for name in a.models:
        _same(a.runs[name], b.runs[name])
    assert a.report() == b.report()


def test_a_sweep_on_threads_is_the_sweep_in_one_process():
    points = grid(None, {"speed": [2.0, 3.0], "path.length": [10.0]})
    assert run_sweep(points, jobs=2, threads=True) == run_sweep(points, jobs=1)


def test_the_sweep_command_on_threads(tmp_path, capsys):
    """``sweep --threads``: the same JSON as one worker, its stage line saying threads."""
    from unicycle_mj.cli import main

    out = {}
    for flags in (["--jobs", "1"], ["--threads"]):
        path = tmp_path / f"{flags[-1]}.json"
        argv = ["sweep", "--speeds", "2,3", "--lengths", "10", "--json", str(path),
                "--out", str(tmp_path / "map.rrd"), *flags]
        assert main(argv) == 0
        report = json.loads(path.read_text())
        report.pop("provenance")  # its command line differs
        out[flags[-1]] = report
    assert out["--threads"] == out["1"] and len(out["1"]["runs"]) == 2
    assert "on 2 thread(s)" in capsys.readouterr().err


def test_concurrently_runs_the_calls_at_once_and_keeps_their_order():
    """`concurrently`: each call in its own thread (a barrier of three is met), the results in
    the calls' order; of two failures the first in order raises, once the calls before it
    ended and without waiting for those after it."""
    meet = threading.Barrier(3, timeout=30)
    ended: list[int] = []
    first, last = threading.Event(), threading.Event()

    def call(i: int, fail: bool = False, wait: threading.Event | None = None) -> int:
        meet.wait()
        if wait is not None:
            wait.wait(timeout=30)
        ended.append(i)
        if fail:
            raise ValueError(f"call {i}")
        return 10 * i

    assert concurrently([lambda i=i: call(i) for i in range(3)]) == [0, 10, 20]
    ended.clear()
    calls = [lambda: call(0, wait=first), lambda: call(1, fail=True),
             lambda: call(2, fail=True, wait=last)]
    threading.Timer(0.3, first.set).start()
    with pytest.raises(ValueError, match="call 1"):
        concurrently(calls)
    assert sorted(ended) == [0, 1]  # call 0 ended before the raise; call 2 still waits
    last.set()
    assert concurrently([lambda: call_alone()]) == ["alone"]
    assert concurrently([call_alone, call_alone], workers=1) == ["alone", "alone"]


def call_alone() -> str:
    assert threading.current_thread() is threading.main_thread()  # one call: no thread
    return "alone"


def test_compare_flies_its_comparisons_at_once_as_one_after_another(tmp_path):
    """``compare`` flies both presets' models at once; its JSON equals the comparisons run one
    after another in one thread."""
    from unicycle_mj.cli import main

    path = tmp_path / "c.json"
    assert main(["compare", "--json", str(path), "--duration", "1.5"]) == 0
    report = json.loads(path.read_text())
    alone = [run_models(dataclasses.replace(preset(name), duration=1.5)).report()
             for name in ("paper-slow", "paper-fast")]
    assert [r["deviation"] for r in report["runs"]] == [r["deviation"] for r in alone]
    assert [r["models"] for r in report["runs"]] == json.loads(json.dumps(
        [r["models"] for r in alone]))


def test_a_comparison_whose_first_run_fails_ends_the_command_at_once(tmp_path):
    """A disc of 1e-30 kg: MuJoCo refuses the model in the first comparison while the second
    (the analytic model on such a disc) would fly for minutes; the command says why in one
    line, exit 2, without waiting for it (the 60 s timeout guards a hang, it times nothing)."""
    from helpers import cli

    r = cli("compare", "--disc-mass", "1e-30", "--duration", "0.5", "--out", "x.rrd",
            cwd=tmp_path, timeout=60)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == [r.stderr.strip()] and "mjMINVAL" in r.stderr
    assert list(tmp_path.iterdir()) == []
