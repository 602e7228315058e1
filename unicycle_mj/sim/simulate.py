"""The paper's closed loop on MuJoCo: the same controller object, the same trajectory type.

The law u = controller.force(x, q) is evaluated on the state in the paper's terms (the state
map of `unicycle_mj.sim.state`, the contact point P' (12) projected onto the path for
(s, eps, theta) (16), Newton from the last s extrapolated in time), as the scenario's control
mode says (`analytic.scenario.ControlMode`):
- ``continuous``: wherever MuJoCo evaluates the dynamics. MuJoCo calls ``mjcb_control`` in
  every ``mj_forwardSkip``, i.e. at each of the four stages of RK4 (once per step for the
  Euler and implicit integrators), so the law is applied as the analytic model applies it;
- ``held`` with period T: u is computed from the state at t = k T and held over the T / dt
  steps of the period (a digital controller's zero-order hold; T = dt is MuJoCo's usual
  "u set before each step").

A `DynamicController`'s states z are integrated with the plant by the Python loop: in
continuous mode by the stages of MuJoCo's own step (RK4: z advanced by the classical RK4
tableau with dz/dt evaluated at the four mjcb_control calls of the step, each at the stage's
plant state; Euler and the implicit integrators, one mjcb_control per step: explicit Euler);
in held mode by `analytic.controllers.HeldDynamics` at the control instants, as every model.

Two loops run it, with the same arithmetic and so the same trajectory: the compiled loop
(`unicycle_mj.sim.compiled`, C between samples) for controllers that are exactly u = -K y on
paths it can evaluate, and the Python loop otherwise (any controller, any path). Samples are
taken on the scenario's grid, which must be a whole number of timesteps. A fall, a non-finite
state or a MuJoCo warning ends the run with a status, its time and the state. Both loops are
steppers of the sampled driver (`analytic.driver.SampledLoop`: the grid, the checks of the
flagged samples, the controller's note, the trajectory), through `_MujocoStepper`.
"""

from __future__ import annotations

import ctypes
import functools
import math
import threading
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from analytic.controllers import Controller, default_controller, dynamics_of
from analytic.driver import (
    PATH_FRAME_MARGIN,
    STATE_NAMES,
    ClosedLoop,
    Law,
    Observation,
    SampledLoop,
    Samples,
    finite,
    past_slider_limit,
    whole_steps,
)
from analytic.equations import contact_point
from analytic.errors import InvalidInputError
from analytic.paths import wrap_scalar
from analytic.reaction import GroundReaction
from analytic.scenario import ControlMode, Scenario
from analytic.state import PathState, State
from analytic.trajectory import Status, Trajectory
from unicycle_mj.sim import compiled
from unicycle_mj.sim.contact import ContactReader
from unicycle_mj.sim.model import (
    ACTUATOR,
    DEFAULT_SETTINGS,
    MujocoSettings,
    applied_force,
    load_model,
    mjcf_differences,
)
from unicycle_mj.sim.state import slip_speed, state_from_lists, write_state

WARNING_NAMES = {int(w): n for n, w in mujoco.mjtWarning.__members__.items() if n != "mjNWARNING"}
LOOPS = ("auto", "compiled", "python")
"""Which loop runs: ``auto`` the compiled one where it can (else Python, saying why once if it
cannot be built), or either one by name."""
N_X, N_Q = len(State._fields), len(PathState._fields)
_tuple_new = tuple.__new__
OK, WARNING, FLAGGED = compiled.OK, compiled.WARNING, compiled.FLAGGED
_DEFAULT = object()
_sin, _cos, _PI = math.sin, math.cos, math.pi


def steps_per_sample(scenario: Scenario, timestep: float) -> int:
    """Timesteps per output sample; the sample spacing must be a whole number of them.

    Raises:
        InvalidInputError: a ``timestep`` [s] that does not divide the sample spacing.
    """
    n = whole_steps(scenario.sample_dt, timestep)
    if n is None:
        raise InvalidInputError(
            f"timestep = {timestep!r} s does not divide the sample spacing {scenario.sample_dt!r} s; "
            "expected sample_dt / timestep to be a whole number"
        )
    return n


def hold_steps(control: ControlMode, timestep: float) -> int:
    """MuJoCo steps per control period of the held mode (1 for continuous).

    Raises:
        InvalidInputError: a period [s] that is not a whole number of MuJoCo steps.
    """
    if not control.held:
        return 1
    period = float(control.period)  # type: ignore[arg-type]
    n = whole_steps(period, timestep)
    if n is None:
        near = max(round(period / timestep), 1) * timestep
        raise InvalidInputError(
            f"control period = {period!r} s is not a whole number of MuJoCo steps of "
            f"{timestep!r} s; expected a multiple of the timestep (e.g. {near!r})"
        )
    return n


def check_settings(scenario: Scenario, settings: MujocoSettings) -> None:
    """Raise InvalidInputError now if ``scenario`` cannot run with ``settings`` (timestep,
    control period), so that a command fails before any work."""
    steps_per_sample(scenario, settings.timestep)
    hold_steps(scenario.control, settings.timestep)


_RK4_INTEGRATOR = int(mujoco.mjtIntegrator.mjINT_RK4)
_BAD_STATE = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL))
_FWDINV = int(mujoco.mjtEnableBit.mjENBL_FWDINV)


def _rk4(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    mujoco.mj_RungeKutta(m, d, 4)


_INTEGRATE = {
    int(mujoco.mjtIntegrator.mjINT_EULER): mujoco.mj_Euler,
    int(mujoco.mjtIntegrator.mjINT_RK4): _rk4,
    int(mujoco.mjtIntegrator.mjINT_IMPLICIT): mujoco.mj_implicit,
    int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST): mujoco.mj_implicit,
}
"""mj_step's integrator call per integrator (engine_forward.c), for `split_step`."""


def split_step(
    m: mujoco.MjModel, d: mujoco.MjData, reader: ContactReader | None = None
) -> GroundReaction | None:
    """One ``mj_step`` split after its ``mj_forward``: mj_checkPos, mj_checkVel, mj_forward,
    [the contact force read], mj_checkAcc, mj_compareFwdInv if enabled, the integrator; the
    same calls as mj_step, so the same bits (tests/test_compiled.py checks it for every
    integrator of `unicycle_mj.sim.model.INTEGRATORS`).

    After its mj_forward, ``d`` holds the forward computation at the state the step starts
    from, with the control in force there (mjcb_control is called in that mj_forward): the
    sample's contact force, without a forward computation of its own. Returns the reaction
    (`ContactReader.reaction`; NaN if MuJoCo rejected the state) when ``reader`` is given.

    Raises:
        ValueError: an integrator that is not one of those.
    """
    integrate = _INTEGRATE.get(int(m.opt.integrator))
    if integrate is None:
        raise ValueError(f"integrator {m.opt.integrator} cannot be split; expected one of "
                         f"{sorted(_INTEGRATE)}")
    number = d.warning.number
    bad = number[_BAD_STATE[0]] + number[_BAD_STATE[1]]
    mujoco.mj_checkPos(m, d)
    mujoco.mj_checkVel(m, d)
    mujoco.mj_forward(m, d)
    reaction = None
    if reader is not None:
        if number[_BAD_STATE[0]] + number[_BAD_STATE[1]] != bad:
            reaction = GroundReaction(math.nan, math.nan, math.nan)
        else:
            reaction = reader.reaction(d)
    mujoco.mj_checkAcc(m, d)
    if m.opt.enableflags & _FWDINV:
        mujoco.mj_compareFwdInv(m, d)
    integrate(m, d)
    return reaction


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo's warning counters that are non-zero, by name."""
    return {WARNING_NAMES[i]: int(c) for i, c in enumerate(data.warning.number) if c > 0}


def simulate(
    scenario: Scenario,
    controller: Controller | None = None,
    settings: MujocoSettings = DEFAULT_SETTINGS,
    mjcf_path: str | Path | None = None,
    model: mujoco.MjModel | None = None,
    loop: str = "auto",
) -> Trajectory:
    """Run ``scenario`` on MuJoCo and return its `Trajectory` (model ``mujoco``).

    Args:
        scenario: what to fly, and how the law is applied (``scenario.control``).
        controller: any `Controller`, called with plain floats in time order; default: the
            paper's pole placement (`default_controller`).
        settings: MuJoCo's options and contact settings.
        mjcf_path: another model file with the names ``wheel``, ``slider``, ``u``.
        model: a compiled model to reuse (it must have been built with the scenario's params).
        loop: one of `LOOPS`.

    Returns:
        The trajectory on the scenario's grid, with MuJoCo's slip speed in ``extras`` and its
        contact force per sample in ``reaction`` (`unicycle_mj.sim.contact`).

    Raises:
        InvalidInputError: a timestep that does not divide the sample spacing, a control
            period that is not a whole number of steps, an unknown ``loop``.
            A controller whose attributes, and force with them, changed in a continuous-mode
            run on RK4 (checked at every sample of the Python loop,
            `analytic.controllers.AttributeWatch`).
        RuntimeError: ``loop="compiled"`` where the compiled loop cannot run.
        Whatever ``controller.force`` raises, unchanged (with the time as a note).
    """
    run = closed_loop(scenario, controller, settings, mjcf_path, model, loop)
    traj = run.run()
    traj.loop = "python" if isinstance(run.stepper.inner, _PythonLoop) else "compiled"  # type: ignore[attr-defined]
    return _as_applied(traj, run.stepper.d.model, scenario.params, settings, mjcf_path)  # type: ignore[attr-defined]


def closed_loop(
    scenario: Scenario,
    controller: Controller | None = None,
    settings: MujocoSettings = DEFAULT_SETTINGS,
    mjcf_path: str | Path | None = None,
    model: mujoco.MjModel | None = None,
    loop: str = "auto",
) -> ClosedLoop:
    """The run `simulate` flies, unflown (`analytic.driver.ClosedLoop`): the driver, the MuJoCo
    stepper at the initial state, its steps per sample and the process-wide context of a run
    (MuJoCo's timers off; the stepper holds the warning printout off and mjcb_control, which
    every mj_forward calls and is process-wide: shared by the compiled and the held runs of all
    threads, held alone by a continuous Python-loop run). A held run of the Python loop installs
    no callback, so its ``pause`` lets go of mjcb_control while its controller waits (an agent,
    `unicycle_mj.gym`), for a continuous Python-loop run in another thread. Arguments and
    errors as `simulate`'s."""
    if loop not in LOOPS:
        raise InvalidInputError(f"loop = {loop!r} is invalid; expected one of {', '.join(LOOPS)}")
    p = scenario.params
    ctrl = controller if controller is not None else default_controller(scenario)
    m = model if model is not None else load_model(p, mjcf_path, settings=settings)
    # bad timesteps and periods fail before anything runs
    n_sub = steps_per_sample(scenario, m.opt.timestep)
    hold = hold_steps(scenario.control, m.opt.timestep)
    d = mujoco.MjData(m)
    # runs in several threads at once each step their own MjData; MuJoCo's process-wide
    # callbacks are held for them all while a run steps (`_MujocoStepper.running`: the compiled
    # and the held runs share mjcb_control, a continuous Python-loop run holds it alone)
    driver, stepper = _closed_loop(scenario, ctrl, m, d, hold, loop)

    @contextmanager
    def context() -> Iterator[None]:
        with mujoco_timer_off():
            yield

    if not (scenario.control.held and isinstance(stepper.inner, _PythonLoop)):
        return ClosedLoop(driver, stepper, n_sub, context)
    # between two held steps this run has no callback of its own: while its controller waits
    # it lets go of mjcb_control, so that a run needing another one may step
    return ClosedLoop(driver, stepper, n_sub, context, stepper.let_go)


def _as_applied(traj: Trajectory, m: mujoco.MjModel, p, settings: MujocoSettings,
                mjcf_path: str | Path | None) -> Trajectory:
    """Another model file's changes to the actuator or the ground become warnings, and the
    recorded force becomes the one the actuator applied (gear, control and force ranges)."""
    if mjcf_path is None and settings.mjcf is None:
        return traj
    changes = mjcf_differences(m, p, settings)
    if not changes:
        return traj
    applied = applied_force(m, traj.force)
    if applied is None:
        changes.append("actuator 'u' is not a fixed-gain motor: the recorded force is the "
                       "command, not the force applied")
    else:
        traj.force = applied
    traj.warnings[:0] = changes
    return traj


class _HeldWhileRunning:
    """A process-wide MuJoCo setting held at a value while any run uses it (`held`): set when
    the first run starts, set back to what it was when the last ends, in whatever order runs in
    several threads end. Runs that need the same value share it; a run that needs another waits
    until the runs holding the current one have ended (so a Python control callback, one per
    run, holds mjcb_control alone, while compiled runs share theirs)."""

    def __init__(self, get: Callable[[], Any], put: Callable[[Any], None], value: Any = None,
                 restore: Callable[[Any], None] | None = None) -> None:
        self._get, self._put, self._value = get, put, value
        self._restore = restore or put
        self._free = threading.Condition(threading.Lock())
        self._users = 0
        self._saved: Any = None
        self._current: Any = None

    @contextmanager
    def held(self, value: Any = _DEFAULT) -> Iterator[None]:
        """Hold the setting at ``value`` (default: the one given at construction)."""
        if value is _DEFAULT:
            value = self._value
        with self._free:
            while self._users and not _same_value(self._current, value):
                self._free.wait()
            if self._users == 0:
                self._saved = self._get()
                self._put(value)
                self._current = value
            self._users += 1
        try:
            yield
        finally:
            with self._free:
                self._users -= 1
                if self._users == 0:
                    self._restore(self._saved)
                    self._current = None
                    self._free.notify_all()


def _same_value(a: Any, b: Any) -> bool:
    return a is b or (type(a) is type(b) and a == b)


def _ignore(_message: str) -> None:
    pass


@functools.cache
def _slot(name: str) -> ctypes.c_void_p | None:
    """One of libmujoco's process-wide callback pointers (``mjcb_time``, ``mjcb_control``,
    ``mju_user_warning``), read and written raw (None if libmujoco is not found). Through
    ctypes: so that the compiled library's C functions can be installed, and so that the
    bindings' ``set_mjcb_time(None)`` (their own clock back, not NULL) is not the only way."""
    try:
        return ctypes.c_void_p.in_dll(ctypes.CDLL(str(compiled.mujoco_library())), name)
    except (OSError, ValueError):
        return None


def _callback_slot(name: str, get: Callable[[], Any], put: Callable[[Any], None]
                   ) -> _HeldWhileRunning:
    """A held callback slot whose values are C addresses (int, or None for NULL: written raw)
    or Python callables (through the bindings' setter ``put``); what was there before, raw
    and in the bindings, is put back."""
    slot = _slot(name)
    if slot is None:  # the bindings alone
        return _HeldWhileRunning(get, put, restore=put)

    def save() -> tuple[int | None, Any]:
        return slot.value, get()

    def install(value: Any) -> None:
        if callable(value):
            put(value)
        else:
            slot.value = value

    def restore(saved: tuple[int | None, Any]) -> None:
        put(saved[1])  # the bindings' own callable (None: theirs cleared) ...
        slot.value = saved[0]  # ... and the raw pointer as it was

    return _HeldWhileRunning(save, install, restore=restore)


@functools.cache
def _quiet_slot() -> _HeldWhileRunning:
    return _callback_slot("mju_user_warning", mujoco.get_mju_user_warning,
                          mujoco.set_mju_user_warning)


@functools.cache
def _control_slot() -> _HeldWhileRunning:
    return _callback_slot("mjcb_control", mujoco.get_mjcb_control, mujoco.set_mjcb_control)


def _quiet_handler() -> Any:
    """The warning handler runs hold: the compiled library's C one where it is loaded (a
    warning in a thread stepping without the GIL calls no Python), else a Python no-op."""
    hooks = compiled.callbacks()
    return _ignore if hooks is None else hooks[1]


def neutral_control() -> int | None:
    """The mjcb_control of a run that sets ctrl itself (held mode, open loop): the compiled
    library's, shared with the compiled runs (it does nothing for them), or NULL."""
    hooks = compiled.callbacks()
    return None if hooks is None else hooks[0]


def quiet_mujoco_warnings() -> AbstractContextManager[None]:
    """MuJoCo's own warning printout (stderr, and MUJOCO_LOG.TXT in the working directory) off:
    the warnings are counted in MjData.warning and reported with the trajectory instead."""
    return _quiet_slot().held(_quiet_handler())


def control_callback_held(control: Any) -> AbstractContextManager[None]:
    """mjcb_control held at ``control`` while a run steps (`_HeldWhileRunning`: the compiled
    runs and the runs that set ctrl themselves share `neutral_control`; a Python callback
    holds it alone)."""
    return _control_slot().held(control)


def _timer_slot() -> ctypes.c_void_p | None:
    """libmujoco's ``mjcb_time``, the clock of MuJoCo's profiling timers (None if not found)."""
    return _slot("mjcb_time")


@functools.cache
def _timer_off() -> _HeldWhileRunning | None:
    slot = _timer_slot()
    if slot is None:
        return None
    return _HeldWhileRunning(lambda: slot.value, lambda v: setattr(slot, "value", v), None)


def mujoco_timer_off() -> AbstractContextManager[None]:
    """MuJoCo's profiling timers (``MjData.timer``) off while a run steps, set back after.

    The Python bindings install a wall clock as ``mjcb_time``, read at the start and end of every
    stage MuJoCo times (its TM_START / TM_END): about a sixth of an RK4 step of this model
    (``benchmarks/run.py``'s ``untimed_vs_raw``). No run reads ``MjData.timer``; with
    ``mjcb_time`` NULL its durations stay 0 and nothing else changes: the physics is the same to
    the bit (tested). Where libmujoco is not found under its usual names the timers stay on.
    """
    held = _timer_off()
    return nullcontext() if held is None else held.held()


class _Records:
    """The per-sample arrays both loops write: (*State, *PathState, u, x_P', y_P'), MuJoCo's
    qpos and qvel, the path-frame margin 1 - kappa(s) eps and the contact force (N, F_lon,
    F_lat)."""

    def __init__(self, n: int, m: mujoco.MjModel, n_z: int = 0) -> None:
        self.rec = np.full((n, compiled.N_ROW), np.nan)
        self.z = np.full((n, n_z), np.nan)  # a dynamic controller's states
        self.qpos = np.full((n, m.nq), np.nan)
        self.qvel = np.full((n, m.nv), np.nan)
        self.margin = np.full(n, np.nan)
        self.reaction = np.full((n, 3), np.nan)


def _closed_loop(
    scenario: Scenario,
    ctrl: Controller,
    m: mujoco.MjModel,
    d: mujoco.MjData,
    hold: int,
    loop: str,
) -> tuple[SampledLoop, _MujocoStepper]:
    write_state(d, scenario.initial_state(), scenario.params)
    with control_callback_held(neutral_control()):  # no other thread's Python callback on d
        mujoco.mj_forward(m, d)
    actuator = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, ACTUATOR)
    dyn = dynamics_of(ctrl)
    out = _Records(scenario.n_steps + 1, m, len(dyn.state_names) if dyn is not None else 0)
    inner: Any = _compiled(scenario, ctrl, m, d, hold, actuator, out, loop)
    # RK4 evaluates the law at its four stages: memory in attributes must not act on the
    # force (Euler and the implicit integrators call it once per step, in time order; the
    # compiled loop's u = -K y has no attributes to change)
    law = Law(ctrl, scenario, "MuJoCo",
              staged=inner is None and int(m.opt.integrator) == _RK4_INTEGRATOR)
    if inner is None:
        inner = _PythonLoop(scenario, law, m, d, hold, actuator, out)
    return SampledLoop(scenario, law, "mujoco"), _MujocoStepper(scenario, inner, d, out)


class _MujocoStepper:
    """Either MuJoCo loop (compiled or Python) as the driver's `analytic.driver.Stepper`:
    the loops record into `_Records`, this reads them back."""

    def __init__(self, scenario: Scenario, inner: Any, d: mujoco.MjData, out: _Records) -> None:
        self.scenario, self.inner, self.d, self.out = scenario, inner, d, out
        self._advance = inner.advance

    @contextmanager
    def running(self) -> Iterator[None]:
        """MuJoCo's process-wide callbacks held for the run (shared with the runs of other
        threads where they need the same), and the loop's own context."""
        with quiet_mujoco_warnings(), self.inner.running():
            self._control = control_callback_held(self.inner.control)
            self._control.__enter__()
            try:
                yield
            finally:
                self._control.__exit__(None, None, None)

    @contextmanager
    def let_go(self) -> Iterator[None]:
        """Inside `running`: mjcb_control let go of, and held again after (`ClosedLoop.pause`)."""
        self._control.__exit__(None, None, None)
        try:
            yield
        finally:
            self._control = control_callback_held(self.inner.control)
            self._control.__enter__()

    def start(self) -> int:
        return self.advance(0, 0.0)

    def steps_taken(self) -> None:
        """None: MuJoCo's step is fixed, so the driver counts the steps against the budget."""
        return None

    def advance(self, n: int, t: float) -> int:
        return self._advance(n)  # both loops flag every limit themselves

    def observe(self) -> Observation:
        k = self.inner.rows - 1
        row = self.out.rec[k].tolist()
        return Observation(State(*row[:N_X]), PathState(*row[N_X : N_X + N_Q]), row[N_X + N_Q],
                           float(self.out.margin[k]))  # fmt: skip

    def sample_fault(self, t: float) -> Status | None:
        if not any(self.d.warning.number.tolist()):
            return None
        k = self.inner.rows - 1
        values = self.out.rec[k, : N_X + N_Q].tolist()
        return Status("diverged", t, f"MuJoCo warning at t = {t:.4f} s: {_warnings(self.d)}",
                      dict(zip(STATE_NAMES, values, strict=True)))  # fmt: skip

    def step_fault(self) -> Status:
        """``diverged``: MuJoCo warned in the last step; the state reported is the one at the
        start of that step (MuJoCo may have reset the state since)."""
        p = self.scenario.params
        qp, qv, t = self.inner.pre_step()
        x_last, s_last = self.inner.last_evaluation()
        x = state_from_lists(qp, qv, p.radius, State(*x_last))
        xp, yp = contact_point(x, p, math)
        q = self.scenario.path.locate(xp, yp, x.psi, s_last)
        return Status(
            "diverged",
            t,
            f"MuJoCo warning in the step from t = {t:.4f} s: {_warnings(self.d)}",
            finite({**x._asdict(), **q._asdict()}),
        )

    def finish(self) -> Samples:
        warn = [f"{n}: {c} time(s)" for n, c in _warnings(self.d).items()]
        # the contact force at each sample is read in the first step from it (`split_step`);
        # at the last one recorded, where no step followed, by one mj_forward
        self.inner.finish()
        k, out = self.inner.rows, self.out
        rec = out.rec[:k]
        return Samples(
            rec[:, :N_X],
            rec[:, N_X : N_X + N_Q],
            rec[:, N_X + N_Q],
            rec[:, N_X + N_Q + 1 :],
            out.reaction[:k],
            out.z[:k],
            extras={"slip_speed": slip_speed(out.qpos[:k], out.qvel[:k], self.scenario.params)},
            warnings=warn,
        )


def _compiled(
    scenario: Scenario,
    ctrl: Controller,
    m: mujoco.MjModel,
    d: mujoco.MjData,
    hold: int,
    actuator: int,
    out: _Records,
    loop: str,
) -> compiled.CompiledLoop | None:
    """The compiled loop for this run, or None where the Python loop runs."""
    if loop == "python":
        return None
    gains, table = compiled.gains_of(ctrl), compiled.path_table(scenario.path)
    perturbed = scenario.control.delayed or scenario.noise is not None
    if gains is None or table is None or perturbed:
        if loop == "compiled":
            what = ("controller (not exactly u = -K y)" if gains is None
                    else "path type" if table is None
                    else "run with a feedback delay or noise (the Python loop flies them)")
            raise RuntimeError(f"the compiled loop cannot run this {what}")
        return None
    if compiled.load() is None:
        if loop == "compiled":
            raise RuntimeError(f"the compiled loop is unavailable: {compiled.unavailable()}")
        compiled.warn_unavailable()
        return None
    path = scenario.path
    reader = ContactReader(m)
    return compiled.CompiledLoop(
        m, d, table, lambda x, y: path.locate_scalar(x, y, None), gains,
        scenario.params.radius, compiled.HELD if scenario.control.held else compiled.CONTINUOUS,
        hold, actuator, out.rec, out.qpos, out.qvel, out.margin, out.reaction,
        (reader.wheel_geom, reader.ground_geom, reader.wheel_body), scenario.tilt_limit,
        PATH_FRAME_MARGIN, scenario.params.axle_half_length,
    )  # fmt: skip


class _PythonLoop:
    """The loop in Python, step for step what `compiled.CompiledLoop` does in C.

    `advance` (n) runs n MuJoCo steps under the law and records the next sample (n = 0: only
    record). Each evaluation maps the state, locates P' (Newton from the last s extrapolated
    in time by the last two evaluations) and calls the controller. A sample's evaluation is
    reused by the first stage (continuous) or the first step (held) that starts from it.
    """

    def __init__(
        self,
        scenario: Scenario,
        law: Law,
        m: mujoco.MjModel,
        d: mujoco.MjData,
        hold: int,
        actuator: int,
        out: _Records,
    ) -> None:
        self.m, self.d, self.out, self.hold, self.actuator = m, d, out, hold, actuator
        self.held, self.scenario = scenario.control.held, scenario
        self.tilt_limit = scenario.tilt_limit
        self.params, self.path = scenario.params, scenario.path
        self.radius, self.locate = scenario.params.radius, scenario.path.locate_scalar
        # the law: held, a dynamic controller's z per period (`HeldDynamics`); continuous, z by
        # the step's stages
        self.law, self.force = law, law.__call__  # (x, q, t) -> u, `Law.checked`
        self.held_dyn, self.stages = law.held_dynamics, None
        dyn = law.dynamics
        if dyn is not None and not self.held:
            self.dyn, self.h = dyn, float(m.opt.timestep)
            self.stages = _STAGES[int(m.opt.integrator) == _RK4_INTEGRATOR]
            self.z = [float(v) for v in dyn.initial_state()]
            self.kz: list[list[float]] = [[] for _ in self.stages[1]]
            self.force = self._stage_force
        self.stage = 0  # mjcb_control calls so far in the current step
        self.stepping = False  # inside advance's steps
        self.sample_time = 0.0  # d.time at the last recorded sample [s]
        # a delay: the state at each step's start pushed into the law's DelayLine (`push`:
        # the next evaluation is a step's start); noise or delay: the law on its `inputs`
        self.line, self.push = law.line, False
        self.rows = 0
        self.n_reactions = 0  # rows whose contact force has been read
        self.reader = ContactReader(m)
        self.step = 0
        self.cached = False  # the current state has just been evaluated (at a sample)
        self.x: State | None = None
        self.q = PathState()
        self.u = 0.0
        self.xp = self.yp = 0.0
        # the hint's history: the last two evaluation times and s (n_hint of them so far)
        self.n_hint = 0
        self.t1 = self.s1 = self.t0 = self.s0 = 0.0
        self.pre: tuple[list[float], list[float], float] = ([], [], 0.0)
        # the state map and the projection in C where the compiled library serves this path
        # (the same floats); the controller stays Python
        self.observer = compiled.observer(m, d, self.path, self.radius)
        self.kappa = 0.0  # kappa(s) of the last evaluation, from the observer

    # the law at one state: the same operations as evaluate() in _loop.c
    def evaluate(self, qp: list[float], qv: list[float], t: float, law: bool = True) -> None:
        """The state and path state at (qp, qv, t) and, with ``law``, the controller's force
        there (a held sample between control instants records the state only: a controller
        with memory is called at its control instants alone)."""
        observer = self.observer
        if observer is not None:  # qp, qv are d's state: C reads them there
            v = observer.observe(t)
            x, q = _tuple_new(State, v[:N_X]), _tuple_new(PathState, v[N_X : N_X + N_Q])
            xp, yp, self.kappa = v[N_X + N_Q], v[N_X + N_Q + 1], v[N_X + N_Q + 2]
        else:
            x, q, xp, yp = self._observe(qp, qv, t)
        if self.push:
            self.push = False
            self.line.push(t, (*x, *q))  # type: ignore[union-attr]
        if law:
            self.u = self.force(x, q, t)  # the law notes the time on its controller's errors
        self.x, self.q, self.xp, self.yp = x, q, xp, yp

    def _observe(self, qp: list[float], qv: list[float], t: float
                 ) -> tuple[State, PathState, float, float]:
        """(x, q, x_P', y_P') at (qp, qv, t) in Python: the operations of evaluate() in
        _loop.c (`compiled.CompiledObserver` runs those)."""
        x = state_from_lists(qp, qv, self.radius, self.x)
        # P' (12): contact_point's operations, inline (x[4] tilt, x[6] psi, x[8:10] G)
        r_st = self.radius * _sin(x[4])
        xp, yp = x[8] - r_st * _sin(x[6]), x[9] + r_st * _cos(x[6])
        n_hint = self.n_hint
        if n_hint == 2:
            t1, s1 = self.t1, self.s1
            hint: float | None = s1 + (t - t1) * (s1 - self.s0) / (t1 - self.t0)
        else:
            hint = self.s1 if n_hint else None
        s, eps, psi_des = self.locate(xp, yp, hint)
        # the history advances only with time (as in _loop.c)
        if not n_hint:
            self.t1, self.n_hint = t, 1
        elif t > self.t1:
            self.t0, self.s0, self.t1, self.n_hint = self.t1, self.s1, t, 2
        self.s1 = s
        theta = x[6] - psi_des  # wrap_scalar, its fast path inline
        if not -_PI < theta <= _PI:
            theta = wrap_scalar(theta)
        # tuple.__new__: the PathState itself, without NamedTuple's keyword-default constructor
        return x, _tuple_new(PathState, (s, eps, theta)), xp, yp

    def _stage_force(self, x: State, q: PathState, t: float) -> float:
        """A dynamic controller's u at the current stage of the step, z at that stage by the
        integrator's tableau; its dz/dt kept for the step's update (`_advance_z`)."""
        i, z, (a, _) = self.stage, self.z, self.stages  # type: ignore[misc]
        if i:
            h, kz, row = self.h, self.kz, a[i - 1]
            z = [zj + h * sum(row[s] * kz[s][j] for s in range(i)) for j, zj in enumerate(z)]
        u, self.kz[i] = self.law.dynamic(z, x, q, t)
        return u

    def _advance_z(self) -> None:
        """z over the step just taken: z + h sum b_i k_i over its stages."""
        b = self.stages[1]  # type: ignore[index]
        if self.stage != len(b):
            raise RuntimeError(
                f"MuJoCo called the control callback {self.stage} times in a step; the dynamic "
                f"controller's integration expects {len(b)} (integrator {self.m.opt.integrator})"
            )
        h, kz = self.h, self.kz
        self.z = [zj + h * sum(bi * k[j] for bi, k in zip(b, kz, strict=True))
                  for j, zj in enumerate(self.z)]  # fmt: skip
        self.stage = 0

    def _record(self) -> bool:
        d, out, k = self.d, self.out, self.rows
        due = not self.held or self.step % self.hold == 0
        self.stage = 0
        self.law.interval = k  # the sample interval that starts here (the noise in force)
        self.push = self.line is not None
        # between control instants the law is not called (a controller with memory, or a held
        # dynamic controller's z, moves on only at control instants) and the recorded force is
        # the held, applied one
        self.sample_time = d.time
        self.evaluate(d.qpos.tolist(), d.qvel.tolist(), d.time, law=due)
        held_dyn = self.held_dyn
        if held_dyn is not None:
            out.z[k] = held_dyn.z_in_force
        elif self.stages is not None:
            out.z[k] = self.z
        self.cached = True
        q = self.q
        out.rec[k] = (*self.x, *q, self.u, self.xp, self.yp)  # type: ignore[misc]
        out.qpos[k], out.qvel[k] = d.qpos, d.qvel
        kappa = self.kappa if self.observer is not None else self.path.curvature_scalar(q.s)
        margin = 1.0 - kappa * q.lateral_error
        out.margin[k] = margin
        self.rows = k + 1
        # a superset of what _check fails on (a finite sum that overflows flags too): _check
        # builds the report
        x = self.x
        assert x is not None  # set by the step that recorded this sample
        return (
            margin <= PATH_FRAME_MARGIN
            or abs(x.tilt) >= self.tilt_limit
            or past_slider_limit(self.scenario, x.slider_pos)
            or not math.isfinite(sum(x) + sum(q))
            or any(d.warning.number.tolist())
        )

    def _control(self, _m: Any, d: mujoco.MjData) -> None:
        """mjcb_control of the continuous mode: at every stage of the integrator."""
        if self.cached:  # the sample's evaluation (pushed by `_record`)
            self.cached = self.push = False
        else:
            self.evaluate(d.qpos.tolist(), d.qvel.tolist(), d.time)
        self.stage += 1
        d.ctrl[self.actuator] = self.u

    def running(self) -> AbstractContextManager[None]:
        """Nothing of its own: the caller holds mjcb_control at `control`."""
        return nullcontext()

    @property
    def control(self) -> Any:
        """The mjcb_control of the run: continuous mode, this loop's (held alone, process-wide);
        held mode, the one runs that set ctrl themselves share (`neutral_control`)."""
        return neutral_control() if self.held else self._control

    def advance(self, n_steps: int) -> int:
        m, d = self.m, self.d
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        # a memoryview of MjData's warning counters: scanned without numpy's per-call cost
        warnings = memoryview(d.warning.number)
        step, a, hold, held = mujoco.mj_step, self.actuator, self.hold, self.held
        evaluate = self.evaluate
        self.stepping = True  # until the steps end: an exception out of them leaves it set
        k, cached = self.step, self.cached  # locals in the loop, written back
        split = self.n_reactions < self.rows
        c_split = self.observer.split_step if self.held and self.observer is not None else None
        advance_z = self._advance_z if self.stages is not None else None
        delayed = self.line is not None
        for _ in range(n_steps):
            qp, qv, t = qpos.tolist(), qvel.tolist(), d.time
            if delayed and not (cached if held else self.cached):
                self.push = True  # this step's start, evaluated by the law or here
            if held:
                if not cached and k % hold == 0:
                    evaluate(qp, qv, t)
                elif delayed and not cached:
                    evaluate(qp, qv, t, law=False)
                cached = False
                ctrl[a] = self.u
            if split:  # the first step from a sample: its mj_forward is the sample's
                split = False
                if c_split is not None:  # held: no Python callback inside; the same calls
                    c_split(self.out.reaction, self.rows - 1)
                else:
                    self.out.reaction[self.rows - 1] = split_step(m, d, self.reader)
                self.n_reactions = self.rows
            else:
                step(m, d)
            if advance_z is not None:
                advance_z()
            k += 1
            if any(warnings):
                self.step, self.pre = k, (qp, qv, t)
                if held:
                    self.cached = False
                self.stepping = False
                return WARNING
        self.stepping = False
        if n_steps:
            self.step, self.pre = k, (qp, qv, t)
            if held:
                self.cached = False
        return FLAGGED if self._record() else OK

    def finish(self) -> None:
        """The contact force at the last recorded sample if no step has read it: one mj_forward
        there, under the run's control (continuous: the sample's cached evaluation)."""
        if self.rows == 0 or self.n_reactions >= self.rows:
            return
        k = self.rows - 1
        if self.stepping:  # a step broke off (the law refused a NaN force): back to the sample
            d, out = self.d, self.out
            d.qpos[:], d.qvel[:], d.time = out.qpos[k], out.qvel[k], self.sample_time
            self.u, self.cached = float(out.rec[k, N_X + N_Q]), True
            self.stepping = False
        if self.held:
            self.d.ctrl[self.actuator] = self.u
        self.stage = 0
        mujoco.mj_forward(self.m, self.d)
        self.out.reaction[k] = self.reader.reaction(self.d)
        self.n_reactions = self.rows

    def pre_step(self) -> tuple[list[float], list[float], float]:
        return self.pre

    def last_evaluation(self) -> tuple[list[float], float]:
        if self.observer is not None:
            return self.observer.last() if self.x is not None else (list(State()), 0.0)
        return list(self.x or State()), self.s1 if self.n_hint else 0.0


_RK4 = (((0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)), (1 / 6, 1 / 3, 1 / 3, 1 / 6))
_STAGES = {True: _RK4, False: ((), (1.0,))}
"""(A below the diagonal, b) of the step's stages: MuJoCo's RK4 (mj_RungeKutta, N = 4: the
classical tableau), else the one stage of Euler and the implicit integrators."""
