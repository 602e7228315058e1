"""Pointwise audit: MuJoCo's own dynamics plus ideal rolling, against eq. (11).

At random states, with contact disabled, MuJoCo gives the mass matrix M (mj_fullM) and the
smooth force f = qfrc_actuator + qfrc_passive - qfrc_bias (gravity, Coriolis, gyroscopic, u).
The rolling constraint of eq. (2)-(3) on the wheel's material contact point,

    v_P = v_G + omega x r_GP(q) = 0,    r_GP = -R z2,

is linear in qvel: J qvel = 0 with J = [I3, -[r_GP]x Rot, 0] (omega = Rot omega_body). The
material point at P changes from instant to instant, so the acceleration term is not J_dot qvel
of one fixed body point: differentiating the identity gives

    a_G + alpha x r_GP + omega x (Omega x r_GP) = 0,

since r_GP = -R z2 turns with F2's angular velocity Omega = omega - phi_dot y2 (not omega).
MuJoCo's freejoint qacc is (a_G in world, d omega_body/dt), and alpha = Rot d omega_body/dt.
The KKT system [[M, J^T], [J, 0]] [qacc; lam] = [f; -omega x (Omega x r_GP)] gives qacc, which
is mapped to (dw1, dw2, dw3, dsigma_r) and compared with analytic.equations.pseudo_accelerations.
"""

from __future__ import annotations

import mujoco
import numpy as np

from analytic.equations import pseudo_accelerations
from analytic.params import TABLE_1, Parameters
from analytic.state import State
from unicycle_mj.sim.model import DEFAULT_SETTINGS, MujocoSettings, load_model
from unicycle_mj.sim.state import from_mujoco, rotation_from_quat, to_mujoco

EQUATIONS = ("dw1", "dw2", "dw3", "dsigma_r")
AUDIT_TOLERANCE = 1e-6
"""Required worst relative residual; achieved: about 4e-9."""


def random_states(n: int, seed: int = 0, max_tilt: float = 0.5) -> tuple[State, np.ndarray]:
    """``n`` random states and inputs u [N] for the audit: |tilt| <= max_tilt [rad].

    Every pseudo velocity is bounded away from zero (0.2 <= |w| <= 3 rad/s,
    0.05 <= |sigma_r| <= 1 m/s), 0.02 <= |r| <= 0.25 m, |u| <= 50 N.
    """
    rng = np.random.default_rng(seed)

    def away_from_zero(lo: float, hi: float) -> np.ndarray:
        return rng.choice([-1.0, 1.0], n) * rng.uniform(lo, hi, n)

    x = State(
        w1=away_from_zero(0.2, 3.0),
        w2=away_from_zero(0.2, 3.0),
        w3=away_from_zero(0.2, 3.0),
        sigma_r=away_from_zero(0.05, 1.0),
        tilt=rng.uniform(-max_tilt, max_tilt, n),
        slider_pos=away_from_zero(0.02, 0.25),
        psi=rng.uniform(-np.pi, np.pi, n),
        phi=rng.uniform(-np.pi, np.pi, n),
        x_G=rng.uniform(-5.0, 5.0, n),
        y_G=rng.uniform(-5.0, 5.0, n),
    )
    return x, rng.uniform(-50.0, 50.0, n)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors: np.cross's products and differences, bit for bit, without its
    axis handling (~50 us a call, four calls per KKT solve of the ideal-rolling model)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rolling_qacc(
    model: mujoco.MjModel, data: mujoco.MjData, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """(qacc (7), contact force lam (3) [N]) of ideal rolling at data's state and ctrl.

    Runs mj_forward (contact must be disabled in ``model``) and solves the KKT system above.
    lam is the ground's force on the wheel at P in the earth frame.
    """
    mujoco.mj_forward(model, data)
    mass = np.empty((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    rot = rotation_from_quat(data.qpos[3:7])
    y2 = rot[:, 1]
    x2 = np.array([y2[1], -y2[0], 0.0]) / np.hypot(y2[0], y2[1])
    z2 = _cross(x2, y2)
    r_gp = -radius * z2
    omega = rot @ data.qvel[3:6]
    # F2 turns with Omega = omega minus the spin phi_dot about the axle y2; phi_dot = w2 - w3 tan
    w2 = data.qvel[4]
    z0_in_f2 = np.array([0.0, y2[2], np.hypot(y2[0], y2[1])])  # (0, sin tilt, cos tilt)
    w3 = float(z2 @ omega)
    phi_dot = w2 - w3 * z0_in_f2[1] / z0_in_f2[2]
    big_omega = omega - phi_dot * y2
    jac = np.zeros((3, model.nv))
    jac[:, 0:3] = np.eye(3)
    jac[:, 3:6] = -_skew(r_gp) @ rot
    kkt = np.zeros((model.nv + 3, model.nv + 3))
    kkt[: model.nv, : model.nv] = mass
    kkt[: model.nv, model.nv :] = jac.T
    kkt[model.nv :, : model.nv] = jac
    rhs = np.concatenate([data.qfrc_smooth, -_cross(omega, _cross(big_omega, r_gp))])
    sol = np.linalg.solve(kkt, rhs)
    return sol[: model.nv], -sol[model.nv :]


def pseudo_accelerations_from_qacc(
    qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray, params: Parameters
) -> np.ndarray:
    """(dw1, dw2, dw3, dsigma_r) of MuJoCo's qacc [rad/s^2 x3, m/s^2], eq. (10).

    w = Ry(phi) omega_body, so dw = Ry(phi) d omega_body/dt + phi_dot dRy/dphi omega_body;
    sigma_r = r_dot - w1 R, so dsigma_r = r_ddot - dw1 R.
    """
    x = from_mujoco(qpos, qvel, params)
    c, s = np.cos(x.phi), np.sin(x.phi)
    phi_dot = x.w2 - x.w3 * np.tan(x.tilt)
    ox, oz = qvel[3], qvel[5]
    ax, ay, az = qacc[3], qacc[4], qacc[5]
    dw1 = c * ax + s * az + phi_dot * (-s * ox + c * oz)
    dw3 = -s * ax + c * az + phi_dot * (-c * ox - s * oz)
    return np.array([dw1, ay, dw3, qacc[6] - dw1 * params.radius])


def audit_model(params: Parameters = TABLE_1, settings: MujocoSettings = DEFAULT_SETTINGS
                ) -> mujoco.MjModel:
    """The unicycle model with contact disabled (the KKT solve supplies the rolling)."""
    model = load_model(params, settings=settings)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


def rolling_accelerations(
    x: State, u: np.ndarray, params: Parameters = TABLE_1,
    settings: MujocoSettings = DEFAULT_SETTINGS,
) -> np.ndarray:
    """MuJoCo's ideal-rolling (dw1, dw2, dw3, dsigma_r) at each state, shape (n, 4)."""
    model = audit_model(params, settings)
    data = mujoco.MjData(model)
    qpos, qvel = to_mujoco(x, params)
    out = np.empty((len(u), 4))
    for i in range(len(u)):
        data.qpos[:], data.qvel[:], data.ctrl[0] = qpos[i], qvel[i], u[i]
        qacc, _ = rolling_qacc(model, data, params.radius)
        out[i] = pseudo_accelerations_from_qacc(qpos[i], qvel[i], qacc, params)
    return out


def audit_rolling_accelerations(
    n: int = 1000, seed: int = 0, params: Parameters = TABLE_1,
    settings: MujocoSettings = DEFAULT_SETTINGS,
) -> dict[str, float]:
    """Worst residuals of MuJoCo + ideal rolling against eq. (11) over ``n`` random states.

    Returns, per equation e in EQUATIONS: ``e`` = the worst relative error
    max_i |mj_i - an_i| / max(|an_i|, 1e-3 * scale), where scale = max_i |an_i| over the
    sample (so values near a zero crossing are judged against the equation's typical size), and
    ``e + "_abs"`` = the worst absolute error [rad/s^2 or m/s^2].
    """
    x, u = random_states(n, seed)
    mj = rolling_accelerations(x, u, params, settings)
    an = np.stack([np.asarray(a, dtype=float) for a in pseudo_accelerations(x, u, params)], axis=1)
    err = np.abs(mj - an)
    scale = np.max(np.abs(an), axis=0)
    rel = err / np.maximum(np.abs(an), 1e-3 * scale)
    out: dict[str, float] = {}
    for k, name in enumerate(EQUATIONS):
        out[name] = float(rel[:, k].max())
        out[name + "_abs"] = float(err[:, k].max())
    return out
