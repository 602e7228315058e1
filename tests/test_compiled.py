"""The compiled MuJoCo loop against the Python loop: the same trajectory, every path type, both
control modes, falls included; its build from a fresh cache and an installed package; the
Python loop where the compiled one cannot run, said once."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import shutil
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path
from unittest import mock

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, note, settings
from hypothesis import strategies as st

from analytic.controllers import ActuatorLimit, PolePlacement
from analytic.paths import (
    PATH_TYPES,
    Circle,
    CurvatureProfile,
    DoubleLaneChange,
    LaneChange,
    StraightLine,
)
from analytic.presets import preset
from analytic.scenario import ControlMode, Scenario
from analytic.state import State
from helpers import without_compiler
from unicycle_mj.sim import compiled
from unicycle_mj.sim import simulate as simulate_module
from unicycle_mj.sim.contact import ContactReader
from unicycle_mj.sim.model import DEFAULT_SETTINGS, INTEGRATORS, MujocoSettings, load_model
from unicycle_mj.sim.open_loop import simulate_open_loop
from unicycle_mj.sim.simulate import simulate, split_step
from unicycle_mj.sim.state import write_state

REPO = Path(__file__).resolve().parent.parent
PARITY = 1e-9
"""|compiled - Python| allowed on every recorded value (they do the same operations: 0 seen)."""


def test_the_library_builds_here():
    """This machine (and CI's) has a C compiler: the compiled loop must be available."""
    assert compiled.available(), compiled.unavailable()


# ----------------------------------------------------------------------------- the path
PATHS = {
    "straight": StraightLine(heading=-2.0, origin=(3.0, 4.0)),
    "circle": Circle(-3.0, heading=0.7, origin=(1.0, -2.0)),
    "lane_change": LaneChange(offset=3.5, length=30.0),
    "double_lane_change": DoubleLaneChange(),
    "curvature_profile": CurvatureProfile(
        [(0, 0.1), (2, 0.1), (5, -0.4), (6.5, -0.4), (8, 0), (9, 0), (12, 0.25)]
    ),
    # a nearly circular clothoid: integrated by quadrature, not by Fresnel integrals
    "quadrature": CurvatureProfile([(0, 0.5), (3, 0.5001), (6, 0.0)]),
}


def test_every_path_type_is_covered():
    assert {type(p).type_name for p in PATHS.values()} == set(PATH_TYPES)
    assert any(seg._nodes is not None for seg in PATHS["quadrature"]._pieces)
    for name, path in PATHS.items():
        assert compiled.path_table(path) is not None, name


@pytest.mark.parametrize("name", sorted(PATHS))
@settings(max_examples=60, deadline=None)
@given(s=st.floats(-20.0, 80.0), e=st.floats(-0.3, 0.3), dh=st.floats(-0.5, 0.5))
def test_path_evaluation_is_python_s(name, s, e, dh):
    """Frame and projection (Newton from a hint, and the global search) bit for bit."""
    path = PATHS[name]
    c = compiled.CompiledPath(path)
    assert c.frame(s) == path.frame_scalar(s)
    x, y, psi, _ = path.frame_scalar(s)
    px, py = x - e * math.sin(psi), y + e * math.cos(psi)
    for hint in (s + dh, None):
        assert c.locate(px, py, hint) == tuple(path.locate_scalar(px, py, hint))


# ----------------------------------------------------------------------------- the loop
def _paths(draw) -> object:
    kind = draw(st.sampled_from(sorted(PATHS) + ["random_lane_change"]))
    if kind != "random_lane_change":
        return PATHS[kind]
    offset = draw(st.floats(0.2, 2.0))
    length = draw(st.floats(offset / LaneChange.max_offset(1.0) * 1.01, 20.0))
    return LaneChange(offset, length, draw(st.floats(0.0, 2.0)))


@st.composite
def cases(draw) -> tuple[Scenario, PolePlacement]:
    path = _paths(draw)
    speed = draw(st.floats(0.5, 8.0))
    pole = draw(st.floats(-12.0, -2.0))
    period = draw(st.sampled_from([None, 1, 2, 3, 7]))
    control = ControlMode() if period is None else ControlMode("held", period * 1e-3)
    tilt0 = draw(st.sampled_from([0.0, 0.0, 0.2, 0.6]))  # tilted starts fall
    sc = Scenario(
        path,
        speed,
        duration=draw(st.floats(0.3, 2.0)),
        initial=State(w2=speed / 0.3, tilt=tilt0),
        tilt_limit=draw(st.sampled_from([1.0, 0.3])),
        control=control,
    )
    return sc, PolePlacement.design(speed, sc.params, (pole,) * 6)


def _same(a, b) -> None:
    assert len(a) == len(b)
    for u, v in zip((*a.state, *a.path, a.force, a.contact_point.ravel()),
                    (*b.state, *b.path, b.force, b.contact_point.ravel()), strict=True):
        np.testing.assert_allclose(u, v, rtol=0, atol=PARITY)
    assert a.status.kind == b.status.kind and a.status.time == b.status.time
    if a.status.state:
        for k, v in a.status.state.items():
            w = b.status.state[k]
            assert (v is None and w is None) or abs(v - w) <= PARITY, k
    assert a.warnings == b.warnings
    _same_reaction(a.reaction, b.reaction)


def _same_reaction(a, b) -> None:
    """The contact force each loop reads in its run (C and `ContactReader.reaction`): the same
    MuJoCo calls and float operations in the same order, so the same bits."""
    for u, v in zip(a, b, strict=True):
        np.testing.assert_array_equal(u, v)


MODEL = load_model(preset("paper-slow").params, settings=DEFAULT_SETTINGS)


# a run that diverges: MuJoCo warns, resets its state and time, and the law is evaluated on
# (the hint's history must not follow time backwards in one loop only)
DIVERGING = (
    Scenario(Circle(-3.0, heading=0.7, origin=(1.0, -2.0)), 0.5, duration=1.0,
             initial=State(w2=0.5 / 0.3)),
    PolePlacement.design(0.5, preset("paper-slow").params, (-9.1875,) * 6),
)
# the slider reaches the axle's end at t = 0.02 s and MuJoCo warns a few steps later: the
# compiled loop stops at the sample the caller ends the run at, as the Python loop does
SLIDER_END = (
    Scenario(Circle(-3.0, heading=0.7, origin=(1.0, -2.0)), 1.0, duration=1.0,
             control=ControlMode("held", 0.001), initial=State(w2=1.0 / 0.3)),
    PolePlacement.design(1.0, poles=(-12.0,) * 6),
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=cases())
@example(case=DIVERGING)
@example(case=SLIDER_END)
def test_compiled_loop_is_the_python_loop(case):
    """The compiled loop, the Python loop (its observation in C: `compiled.CompiledObserver`)
    and the Python loop all in Python fly the same trajectory."""
    sc, ctrl = case
    note(f"{sc.path!r} v={sc.speed} control={sc.control} initial tilt={sc.initial.tilt}")
    a = simulate(sc, ctrl, model=MODEL, loop="python")
    b = simulate(sc, ctrl, model=MODEL, loop="compiled")
    event(f"status {a.status.kind}, {sc.control.mode}")
    _same(a, b)
    _same(a, _all_python(sc, ctrl))


def _all_python(sc: Scenario, ctrl) -> object:
    """The Python loop with the state map and the projection in Python too."""
    with mock.patch.object(compiled, "observer", lambda *args: None):
        tr = simulate(sc, ctrl, model=MODEL, loop="python")
    return tr


@pytest.mark.parametrize("name", sorted(PATHS))
@pytest.mark.parametrize("control", [ControlMode(), ControlMode("held", 1e-3)])
def test_the_python_loops_observation_in_c_is_pythons_to_the_bit(name, control):
    """The Python loop's observation in C gives the floats the Python state map and projection
    give, every one (a Python controller: the loop Python controllers fly)."""
    sc = Scenario(PATHS[name], 1.5, duration=1.0, control=control, initial=State(w2=1.5 / 0.3))
    ctrl = ActuatorLimit(PolePlacement.design(sc.speed, sc.params), 40.0)
    assert compiled.observer(MODEL, mujoco.MjData(MODEL), sc.path, 0.3) is not None
    a, b = simulate(sc, ctrl, model=MODEL), _all_python(sc, ctrl)
    assert a.loop == b.loop == "python" and a.status == b.status
    for u, v in zip((*a.state, *a.path, a.force, *a.reaction, a.contact_point.ravel()),
                    (*b.state, *b.path, b.force, *b.reaction, b.contact_point.ravel()),
                    strict=True):
        np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("control", [ControlMode(), ControlMode("held", 2e-3)])
def test_falls_and_presets_agree(control):
    """A failure (a start past the recoverable tilt: the point mass runs to the axle's end
    before the disc falls), and both presets over their full runs."""
    fall = Scenario(LaneChange(1.0, 5.0), 1.0, duration=3.0, control=control,
                    initial=State(w2=1.0 / 0.3, tilt=0.5))
    for sc, kind in ((fall, "slider_limit"), (preset("paper-slow"), "ok"),
                     (preset("paper-fast"), "ok")):
        sc = dataclasses.replace(sc, control=control)
        ctrl = PolePlacement.design(sc.speed, sc.params)
        a = simulate(sc, ctrl, model=MODEL, loop="python")
        b = simulate(sc, ctrl, model=MODEL, loop="compiled")
        _same(a, b)
        _same(a, _all_python(sc, ctrl))
        assert a.status.kind == kind


@pytest.mark.parametrize("fwdinv", [False, True])
@pytest.mark.parametrize("integrator", sorted(INTEGRATORS))
def test_the_split_step_is_mj_step(integrator, fwdinv):
    """Both loops read a sample's contact force inside the first step from it, running mj_step
    split after its mj_forward (`split_step`, in Python and in C): over many steps of a run
    pushed by a varying force, the same qpos, qvel and time as mj_step, bit for bit (a MuJoCo
    whose mj_step calls change fails here). The reactions read are those of a forward
    computation at the step's start (`ContactReader.reaction` after mj_forward)."""
    sc = preset("paper-fast")
    m = load_model(sc.params, settings=MujocoSettings(integrator=integrator))
    if fwdinv:
        m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_FWDINV)
    reader = ContactReader(m)
    runs = [mujoco.MjData(m) for _ in range(4)]  # mj_step, Python split, C split, mj_forward
    for d in runs:
        write_state(d, sc.initial_state(), sc.params)
        mujoco.mj_forward(m, d)
    step, python, c, forward = runs
    rng = np.random.default_rng(1)
    reaction = np.zeros(3)
    for k in range(1500):
        u = float(rng.normal(0.0, 20.0))
        for d in runs:
            d.ctrl[0] = u
        forward.qpos[:], forward.qvel[:], forward.time = step.qpos, step.qvel, step.time
        forward.qacc_warmstart[:] = step.qacc_warmstart
        mujoco.mj_forward(m, forward)
        mujoco.mj_step(m, step)
        r_python = split_step(m, python, reader)
        compiled.split_step(m, c, reaction)
        assert tuple(r_python) == tuple(reaction.tolist()) == tuple(reader.reaction(forward)), k
        for d in (python, c):
            np.testing.assert_array_equal(d.qpos, step.qpos)
            np.testing.assert_array_equal(d.qvel, step.qvel)
            assert d.time == step.time
    assert step.time > 1.0 and not np.any(step.warning.number)
    assert np.ptp(step.qvel) > 1.0  # the run moved


# ----------------------------------------------------------------------------- MuJoCo's timers
def _step_duration(m: mujoco.MjModel) -> float:
    """MjData.timer's time of 20 mj_step calls, as MuJoCo itself measured it."""
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=20)
    return float(d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration)


def test_the_runs_step_with_mujocos_timers_off():
    """The bindings' clock of MuJoCo's profiling timers (mjcb_time) is off while a run steps,
    for a Python controller called in it too, and back afterwards, also after a failing run;
    MuJoCo's own timer shows it (the slot written is the one MuJoCo reads)."""
    slot = simulate_module._timer_slot()
    assert slot is not None and slot.value  # the bindings installed one: there is a gain here
    clock = slot.value
    assert _step_duration(MODEL) > 0.0
    with simulate_module.mujoco_timer_off():
        assert _step_duration(MODEL) == 0.0
    assert _step_duration(MODEL) > 0.0
    sc = dataclasses.replace(preset("paper-fast"), duration=0.2)
    inner = PolePlacement.design(sc.speed, sc.params)
    seen = []

    class Watching:
        def __init__(self, fail_at: int | None = None) -> None:
            self.fail_at = fail_at

        def force(self, x, q):
            seen.append(slot.value)
            if len(seen) == self.fail_at:
                raise ValueError("the controller failed")
            return inner.force(x, q)

    assert simulate(sc, Watching(), model=MODEL).status.ok
    assert slot.value == clock and len(seen) > 100
    with pytest.raises(ValueError, match="failed"):
        simulate(sc, Watching(fail_at=len(seen) + 50), model=MODEL)
    assert set(seen) == {None}
    assert slot.value == clock
    assert simulate_open_loop(sc.initial_state(), 0.1, force=1.0, params=sc.params).status.ok
    assert slot.value == clock


@pytest.mark.parametrize(
    ("held", "current", "during"),
    [
        ("mujoco_timer_off", lambda: simulate_module._timer_slot().value, None),
        ("quiet_mujoco_warnings", lambda: simulate_module._slot("mju_user_warning").value,
         "quiet"),
    ],
)
def test_overlapping_runs_set_the_setting_back_once_the_last_ends(held, current, during):
    """Runs in two threads may end in either order: the process-wide setting a run holds is set
    back when the last one ends (the warning handler: the compiled library's C no-op)."""
    assert compiled.load() is not None
    if during == "quiet":
        during = compiled.callbacks()[1]
    before = current()
    assert before is not during
    first, second = getattr(simulate_module, held)(), getattr(simulate_module, held)()
    first.__enter__()
    second.__enter__()
    first.__exit__(None, None, None)
    assert current() is during or current() == during  # the second run still steps
    second.__exit__(None, None, None)
    assert current() == before


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_mujocos_timers_change_no_bit(monkeypatch, loop):
    """With the timers on (the bindings' setting) a run is the same to the bit: they only time."""
    sc = preset("paper-fast")
    ctrl = PolePlacement.design(sc.speed, sc.params)
    untimed = simulate(sc, ctrl, model=MODEL, loop=loop)
    monkeypatch.setattr(simulate_module, "mujoco_timer_off", contextlib.nullcontext)
    timed = simulate(sc, ctrl, model=MODEL, loop=loop)
    for u, v in zip((*untimed.state, *untimed.path, untimed.force, *untimed.reaction),
                    (*timed.state, *timed.path, timed.force, *timed.reaction), strict=True):
        np.testing.assert_array_equal(u, v)


# ----------------------------------------------------------------------------- fallbacks
def test_python_controllers_run_the_python_loop():
    sc = dataclasses.replace(preset("paper-fast"), duration=0.5)
    limited = ActuatorLimit(PolePlacement.design(sc.speed, sc.params), 5.0)
    assert compiled.gains_of(limited) is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # not a build failure: nothing to say
        tr = simulate(sc, limited, model=MODEL)
    assert tr.status.ok and np.max(np.abs(tr.force)) <= 5.0
    with pytest.raises(RuntimeError, match="controller"):
        simulate(sc, limited, model=MODEL, loop="compiled")


def test_without_a_compiler_the_python_loop_runs_and_says_so_once(monkeypatch, tmp_path):
    without_compiler(monkeypatch, tmp_path, compiled)
    sc = dataclasses.replace(preset("paper-fast"), duration=0.3)
    with pytest.warns(compiled.CompiledLoopUnavailable, match="no C compiler") as caught:
        a = simulate(sc, model=MODEL)
        b = simulate(sc, model=MODEL)
    assert len(caught) == 1
    _same(a, b)
    with pytest.raises(RuntimeError, match="unavailable"):
        simulate(sc, model=MODEL, loop="compiled")


def test_an_installed_package_builds_it_into_a_fresh_cache(tmp_path):
    """What a wheel holds (the wheel of a copy of the project, unpacked) builds and loads the
    library from an empty cache directory, away from the repository."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(REPO / name, src / name)
    for pkg in ("analytic", "unicycle_mj", "models", "scenarios", "examples"):  # what the
        # build configuration ships
        shutil.copytree(REPO / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    lib, wheels = tmp_path / "lib", tmp_path / "wheels"
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(src)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    (wheel,) = wheels.glob("*.whl")
    zipfile.ZipFile(wheel).extractall(lib)
    assert (lib / "unicycle_mj" / "sim" / "_loop.c").is_file()
    assert (lib / "unicycle_mj" / "models" / "unicycle.xml").is_file()
    code = (
        "from unicycle_mj.sim import compiled; assert compiled.available(), compiled.unavailable();"
        "print(compiled.source_path()); print(compiled.library_path())"
    )
    env = {**os.environ, "PYTHONPATH": str(lib), "UNICYCLE_MJ_CACHE": str(tmp_path / "cache")}
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    source, library = r.stdout.split()
    assert Path(source).is_relative_to(lib) and Path(library).is_relative_to(tmp_path / "cache")
    assert Path(library).is_file()
