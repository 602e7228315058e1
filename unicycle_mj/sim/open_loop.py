"""Open-loop runs on MuJoCo: a constant force u on the slider, or the slider welded at r = 0.

The counterpart of `analytic.open_loop` (the same `analytic.open_loop.OpenLoopRun`), returning
the same `Trajectory` (path state against `analytic.open_loop.start_line`). Sampled every ``sample_dt``, a whole number of timesteps. A
run ends early, with the status and vocabulary of the closed loop (`analytic.trajectory.Status`),
when |tilt| reaches ``tilt_limit`` (``fell``), or when the state is not finite or MuJoCo warns
(``diverged``). `rollout_open_loop` keeps every step of several runs at once (full physics
state), for measurements at MuJoCo's own resolution.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import SimpleNamespace

import mujoco
import numpy as np
from mujoco import rollout

from analytic.errors import InvalidInputError
from analytic.open_loop import OWN_ENERGY, SAMPLE_DT, open_loop_trajectory
from analytic.params import TABLE_1, Parameters
from analytic.state import State
from analytic.trajectory import Status, Trajectory
from unicycle_mj.sim.model import DEFAULT_SETTINGS, MujocoSettings, load_model, locked_slider_model
from unicycle_mj.sim.simulate import (
    WARNING_NAMES,
    control_callback_held,
    mujoco_timer_off,
    neutral_control,
    quiet_mujoco_warnings,
)
from unicycle_mj.sim.state import full_layout, initial_data, read_state, write_state

ENERGY = OWN_ENERGY
"""``extras`` key (`analytic.open_loop.OWN_ENERGY`) of MuJoCo's own T + V [J] per sample
(mj_energyPos + mj_energyVel: from qpos and qvel, slip and penetration included)."""


def simulate_open_loop(
    x0: State,
    duration: float,
    *,
    force: float = 0.0,
    params: Parameters = TABLE_1,
    settings: MujocoSettings | None = None,
    locked: bool = False,
    sample_dt: float = SAMPLE_DT,
    tilt_limit: float | None = None,
    with_energy: bool = False,
) -> Trajectory:
    """Run MuJoCo from the analytic state ``x0`` with the constant force u = ``force`` [N]:
    MuJoCo's `analytic.open_loop.OpenLoopRun`.

    Args:
        x0: the start; with ``locked`` on the lock (`analytic.locked.lock_slider`).
        duration: [s]; samples every ``sample_dt`` [s] from 0 to ``duration``.
        force: u [N] on the slider, constant (unused with ``locked``: the recorded force is
            then NaN, the weld's force not being an actuator's).
        params, settings: the model and MuJoCo's options (None: `DEFAULT_SETTINGS`).
        locked: the welded `unicycle_mj.sim.model.locked_slider_model`.
        tilt_limit: end the run (``fell``) once |tilt| exceeds this [rad].
        with_energy: record MuJoCo's own energy in ``extras[ENERGY]``.

    Returns:
        The `Trajectory` (model ``mujoco``).

    Raises:
        InvalidInputError: a timestep that does not divide ``sample_dt``.
    """
    settings = DEFAULT_SETTINGS if settings is None else settings
    if locked:
        m = locked_slider_model(params, settings=settings)
    else:
        m = load_model(params, settings=settings)
    if with_energy:
        m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    with control_callback_held(neutral_control()):  # no other thread's Python callback on d
        if locked:
            d = initial_data(m, x0, params)
        else:
            d = mujoco.MjData(m)
            write_state(d, x0, params)
            d.ctrl[0] = force
            mujoco.mj_forward(m, d)
    n_sub = round(sample_dt / m.opt.timestep)
    if n_sub < 1 or abs(n_sub * m.opt.timestep - sample_dt) > 1e-9 * sample_dt:
        raise InvalidInputError(
            f"timestep {m.opt.timestep!r} s does not divide the sample spacing {sample_dt!r} s"
        )
    n = round(duration / sample_dt)
    rows: list[State] = []
    energies: list[float] = []
    status = Status()
    x = x0
    # no control callback of another thread's run acts on this one's steps
    with quiet_mujoco_warnings(), mujoco_timer_off(), control_callback_held(neutral_control()):
        for k in range(n + 1):
            qpos, qvel = full_layout(m, d.qpos, d.qvel)
            x = read_state(SimpleNamespace(qpos=qpos, qvel=qvel), params, x)
            rows.append(x)
            if with_energy:
                mujoco.mj_energyPos(m, d)
                mujoco.mj_energyVel(m, d)
                energies.append(float(d.energy[0] + d.energy[1]))
            status = _check(x, d, k * sample_dt, tilt_limit)
            if not status.ok or k == n:
                break
            mujoco.mj_step(m, d, nstep=n_sub)
    u = np.full(len(rows), math.nan if locked else float(force))
    extras = {ENERGY: np.array(energies)} if with_energy else {}
    return open_loop_trajectory(
        "mujoco", sample_dt * np.arange(len(rows)), rows, u, params, status, extras
    )


def _check(x: State, d: mujoco.MjData, t: float, tilt_limit: float | None) -> Status:
    """``diverged`` (non-finite state, MuJoCo warning) or ``fell`` (|tilt| > ``tilt_limit``)."""
    state = x._asdict()
    if not all(math.isfinite(v) for v in x):
        return Status("diverged", t, f"non-finite MuJoCo state at t = {t:.4f} s", state)
    # the counts as one array: iterating d.warning wraps each of its stats (~0.2 ms a sample)
    warned = {WARNING_NAMES[i]: n for i, n in enumerate(d.warning.number.tolist()) if n > 0}
    if warned:
        return Status("diverged", t, f"MuJoCo warning at t = {t:.4f} s: {warned}", state)
    if tilt_limit is not None and abs(x.tilt) > tilt_limit:
        return Status("fell", t, f"|tilt| passed {tilt_limit:g} rad at t = {t:.4f} s", state)
    return Status()


FULL_PHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS


def rollout_open_loop(
    model: mujoco.MjModel, initial: Sequence[State], duration: float, params: Parameters
) -> list[tuple[np.ndarray, Status]]:
    """Roll out the initial states open loop (u = 0) for ``duration`` [s], in parallel, keeping
    every step (`mujoco.rollout`).

    Returns, per initial state, the full-physics states (time, qpos, qvel, ...: `FULL_PHYSICS`)
    at t = 0, dt, ... (nstep + 1 rows) and a status: ``ok``, or ``diverged`` if MuJoCo warned
    (it then resets the state: the message names the warnings), the time went back or a state
    is not finite.
    """
    n = round(duration / model.opt.timestep)
    size = mujoco.mj_stateSize(model, FULL_PHYSICS)
    datas = [initial_data(model, x, params) for x in initial]
    s0 = np.empty((len(datas), size))
    for k, d in enumerate(datas):
        mujoco.mj_getState(model, d, s0[k], FULL_PHYSICS)
    ctrl = np.zeros((len(datas), 1, model.nu)) if model.nu else None
    out, _ = rollout.rollout(model, datas, s0, ctrl, nstep=n)
    runs: list[tuple[np.ndarray, Status]] = []
    for k, d in enumerate(datas):
        traj = np.vstack([s0[k][None], out[k]])
        warned = {WARNING_NAMES.get(i, str(i)): int(w.number) for i, w in enumerate(d.warning)
                  if w.number}  # fmt: skip
        if warned:
            status = Status("diverged", message=f"MuJoCo warnings {warned}")
        elif not np.all(np.isfinite(traj)) or np.any(np.diff(traj[:, 0]) <= 0):
            status = Status("diverged")
        else:
            status = Status()
        runs.append((traj, status))
    return runs
