"""The mapping between MuJoCo's (qpos, qvel) and the analytic `State` of eq. (11).

Layout (checked by `unicycle_mj.sim.model.load_model`):
    qpos = [x_G, y_G, z_G, quat_w, quat_x, quat_y, quat_z, r]            (8)
    qvel = [v_G (world frame, 3), omega (wheel body frame, 3), r_dot]   (7)

Wheel orientation = Rz(psi) Rx(tilt) Ry(phi); its local y axis is the axle, its origin is G.
F2 = Rz(psi) Rx(tilt) is the axle frame of the paper, in which omega has the components
(w1, w2, w3) of eq. (5)/(10). Every function broadcasts over leading axes, so one call maps many
samples; with 1-D input it returns numpy scalars.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import mujoco
import numpy as np

from analytic.equations import contact_point as analytic_contact_point
from analytic.params import Parameters
from analytic.state import State

NQ, NV = 8, 7


class RollingResiduals(NamedTuple):
    """How far a MuJoCo state is from the ideal rolling constraints (2)-(7).

    Attributes:
        slip: velocity of the wheel's material point at the contact P, v_G + omega x r_GP,
            in the earth frame [m/s], shape (..., 3); zero for ideal rolling, eq. (2)-(3).
        height_error: z_G - R cos(tilt) [m], eq. (7); negative when the contact penetrates.
    """

    slip: np.ndarray
    height_error: np.ndarray


def _stack_last(parts: list[Any]) -> np.ndarray:
    """np.stack(parts, axis=-1) of equal-shape parts, the same floats in a C-contiguous array:
    on scalars (each rate evaluation of the ideal-rolling model) without np.stack's per-part
    bookkeeping (~5 us a call)."""
    a = np.array(parts, dtype=float)
    return a if a.ndim == 1 else np.ascontiguousarray(np.moveaxis(a, 0, -1))


def quat_from_euler(psi: Any, tilt: Any, phi: Any) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of Rz(psi) Rx(tilt) Ry(phi), shape (..., 4)."""
    cz, sz = np.cos(np.multiply(psi, 0.5)), np.sin(np.multiply(psi, 0.5))
    cx, sx = np.cos(np.multiply(tilt, 0.5)), np.sin(np.multiply(tilt, 0.5))
    cy, sy = np.cos(np.multiply(phi, 0.5)), np.sin(np.multiply(phi, 0.5))
    return _stack_last(
        [
            cz * cx * cy - sz * sx * sy,
            cz * sx * cy - sz * cx * sy,
            cz * cx * sy + sz * sx * cy,
            sz * cx * cy + cz * sx * sy,
        ]
    )


def rotation_from_quat(quat: Any) -> np.ndarray:
    """Rotation matrix (body to world) of quaternion(s) (w, x, y, z), shape (..., 3, 3).

    The quaternion is normalised first, as MuJoCo does.
    """
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    a = np.array(rows, dtype=float)  # (3, 3, ...): np.stack's floats, without its bookkeeping
    return a if a.ndim == 2 else np.ascontiguousarray(np.moveaxis(a, (0, 1), (-2, -1)))


def euler_from_rotation(rot: np.ndarray) -> tuple[Any, Any, Any]:
    """(psi, tilt, phi) [rad] of rot = Rz(psi) Rx(tilt) Ry(phi), for |tilt| < pi/2.

    The axle y2 = rot[:, 1] = (-sin psi cos tilt, cos psi cos tilt, sin tilt) gives psi and tilt;
    the bottom row rot[2] = (-cos tilt sin phi, sin tilt, cos tilt cos phi) gives phi.
    psi and phi are returned in (-pi, pi].
    """
    y2x, y2y, y2z = rot[..., 0, 1], rot[..., 1, 1], rot[..., 2, 1]
    psi = np.arctan2(-y2x, y2y)
    tilt = np.arctan2(y2z, np.hypot(y2x, y2y))
    phi = np.arctan2(-rot[..., 2, 0], rot[..., 2, 2])
    return psi, tilt, phi


def _unwrap(angle: Any, reference: Any) -> Any:
    """``angle`` shifted by a multiple of 2 pi to lie within pi of ``reference``."""
    return reference + np.remainder(angle - reference + np.pi, 2 * np.pi) - np.pi


def _axle_frame(psi: Any, tilt: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Earth-frame unit vectors x2, y2, z2 of F2 = Rz(psi) Rx(tilt), each shape (..., 3)."""
    sp, cp, st, ct = np.sin(psi), np.cos(psi), np.sin(tilt), np.cos(tilt)
    zero = np.zeros_like(sp * ct)
    x2 = _stack_last([cp + zero, sp + zero, zero])
    y2 = _stack_last([-sp * ct, cp * ct, st + zero])
    z2 = _stack_last([sp * st, -cp * st, ct + zero])
    return x2, y2, z2


def to_mujoco(x: State, params: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """(qpos (..., 8), qvel (..., 7)) of the analytic state ``x``, exactly on the constraints.

    z_G = R cos(tilt), eq. (7); v_G = R (w2 x2 - w1 y2), the rolling velocity (6)-(7);
    omega_body = Ry(phi)^T (w1, w2, w3); r_dot = sigma_r + w1 R, eq. (10).
    """
    R = params.radius
    tilt, phi = np.asarray(x.tilt, dtype=float), np.asarray(x.phi, dtype=float)
    x2, y2, _ = _axle_frame(x.psi, tilt)
    w1, w2, w3 = (np.asarray(w, dtype=float) for w in (x.w1, x.w2, x.w3))
    cphi, sphi = np.cos(phi), np.sin(phi)
    shape = np.broadcast_shapes(
        np.shape(x.x_G),
        np.shape(x.y_G),
        tilt.shape,
        phi.shape,
        w1.shape,
        w2.shape,
        w3.shape,
        np.shape(x.slider_pos),
        np.shape(x.sigma_r),
        np.shape(x.psi),
    )
    qpos = np.empty(shape + (NQ,))
    qvel = np.empty(shape + (NV,))
    qpos[..., 0], qpos[..., 1], qpos[..., 2] = x.x_G, x.y_G, R * np.cos(tilt)
    qpos[..., 3:7] = quat_from_euler(x.psi, tilt, phi)
    qpos[..., 7] = x.slider_pos
    qvel[..., 0:3] = R * (w2[..., None] * x2 - w1[..., None] * y2)
    qvel[..., 3] = cphi * w1 - sphi * w3
    qvel[..., 4] = w2
    qvel[..., 5] = sphi * w1 + cphi * w3
    qvel[..., 6] = x.sigma_r + w1 * R
    return qpos, qvel


def from_mujoco(qpos: Any, qvel: Any, params: Parameters, previous: State | None = None) -> State:
    """The analytic state (10)-(11) of MuJoCo's (qpos, qvel).

    psi and phi are in (-pi, pi], or, when ``previous`` is given, unwrapped to lie within pi of
    previous.psi / previous.phi (so they accumulate over a simulation). The velocity of G is not
    used: for an ideal rolling state it follows from (6)-(7); see `rolling_residuals`.
    """
    qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
    psi, tilt, phi = euler_from_rotation(rotation_from_quat(qpos[..., 3:7]))
    if previous is not None:
        psi, phi = _unwrap(psi, previous.psi), _unwrap(phi, previous.phi)
    cphi, sphi = np.cos(phi), np.sin(phi)
    ox, oy, oz = qvel[..., 3], qvel[..., 4], qvel[..., 5]
    w1 = cphi * ox + sphi * oz
    return State(
        w1=w1,
        w2=oy,
        w3=cphi * oz - sphi * ox,
        sigma_r=qvel[..., 6] - w1 * params.radius,
        tilt=tilt,
        slider_pos=qpos[..., 7],
        psi=psi,
        phi=phi,
        x_G=qpos[..., 0],
        y_G=qpos[..., 1],
    )


def rolling_residuals(qpos: Any, qvel: Any, params: Parameters) -> RollingResiduals:
    """Slip velocity of the material contact point and height error of G, eq. (2)-(3), (7).

    r_GP = -R z2 with z2 the disc-plane axis of F2 (horizontal x2 = y2 x z0 / |...|).
    """
    qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
    rot = rotation_from_quat(qpos[..., 3:7])
    y2 = rot[..., :, 1]
    horiz = np.hypot(y2[..., 0], y2[..., 1])
    x2 = np.stack([y2[..., 1], -y2[..., 0], np.zeros_like(horiz)], axis=-1) / horiz[..., None]
    z2 = np.cross(x2, y2)
    omega = np.einsum("...ij,...j->...i", rot, qvel[..., 3:6])
    slip = qvel[..., 0:3] + np.cross(omega, -params.radius * z2)
    return RollingResiduals(slip=slip, height_error=qpos[..., 2] - params.radius * horiz)


def slip_speed(qpos: Any, qvel: Any, params: Parameters) -> Any:
    """Horizontal speed [m/s] of the material contact point (`rolling_residuals`' slip)."""
    slip = rolling_residuals(qpos, qvel, params).slip
    return np.hypot(slip[..., 0], slip[..., 1])


def contact_point(qpos: Any, params: Parameters) -> tuple[Any, Any]:
    """Ground contact point P' (12) [m], (x_P', y_P'), of MuJoCo's qpos.

    Uses analytic.equations.contact_point on the mapped state, P' = G + r_GP (12).
    """
    qpos = np.asarray(qpos, dtype=float)
    x = from_mujoco(qpos, np.zeros(qpos.shape[:-1] + (NV,)), params)
    return analytic_contact_point(x, params)


def read_state(data: mujoco.MjData, params: Parameters, previous: State | None = None) -> State:
    """`from_mujoco` of data.qpos, data.qvel for one sample, with Python floats (fast path)."""
    return state_from_lists(data.qpos.tolist(), data.qvel.tolist(), params.radius, previous)


def state_from_lists(
    qp: list[float], qv: list[float], radius: float, previous: State | None = None
) -> State:
    """`read_state` of qpos, qvel given as lists of floats; ``radius`` is R [m].

    The compiled MuJoCo loop (unicycle_mj/sim/_loop.c) repeats this operation by operation.
    """
    # float constants and indexing: CPython's specialised float operations (the same floats)
    w, qx, qy, qz = qp[3], qp[4], qp[5], qp[6]
    n2 = w * w + qx * qx + qy * qy + qz * qz
    # columns/rows of the rotation matrix that euler_from_rotation needs (normalised quaternion)
    y2x = 2.0 * (qx * qy - w * qz) / n2
    y2y = 1.0 - 2.0 * (qx * qx + qz * qz) / n2
    y2z = 2.0 * (qy * qz + w * qx) / n2
    r20, r22 = 2.0 * (qx * qz - w * qy) / n2, 1.0 - 2.0 * (qx * qx + qy * qy) / n2
    # |horizontal part of the axle| by sqrt, not math.hypot: C's hypot rounds differently
    psi, tilt = _atan2(-y2x, y2y), _atan2(y2z, _sqrt(y2x * y2x + y2y * y2y))
    phi = _atan2(-r20, r22)
    if previous is not None:  # _unwrap_scalar, inline (the per-evaluation fast path)
        ref = float(previous.psi)
        psi = ref + (psi - ref + _PI) % _TWO_PI - _PI
        ref = float(previous.phi)
        phi = ref + (phi - ref + _PI) % _TWO_PI - _PI
    c, s = _cos(phi), _sin(phi)
    ox, oy, oz = qv[3], qv[4], qv[5]
    w1 = c * ox + s * oz
    # tuple.__new__: the State itself, without NamedTuple's keyword-default constructor (~2x)
    return _tuple_new(
        State, (w1, oy, c * oz - s * ox, qv[6] - w1 * radius, tilt, qp[7], psi, phi, qp[0], qp[1])
    )


_PI, _TWO_PI = math.pi, 2 * math.pi
_atan2, _sqrt, _cos, _sin = math.atan2, math.sqrt, math.cos, math.sin
_tuple_new = tuple.__new__


def _unwrap_scalar(angle: float, reference: float) -> float:
    return reference + (angle - reference + _PI) % _TWO_PI - _PI


def write_state(data: mujoco.MjData, x: State, params: Parameters) -> None:
    """Set data.qpos, data.qvel to the analytic state ``x`` (one sample), on the constraints.

    Same mapping as `to_mujoco`, with Python floats (fast path). Call mujoco.mj_forward
    afterwards if derived quantities are needed before stepping.
    """
    R = params.radius
    w1, w2, w3, sr, tilt, r, psi, phi, xg, yg = (float(v) for v in x)
    sp, cp, st, ct = math.sin(psi), math.cos(psi), math.sin(tilt), math.cos(tilt)
    sf, cf = math.sin(phi), math.cos(phi)
    cz, sz = math.cos(psi / 2), math.sin(psi / 2)
    cx, sx = math.cos(tilt / 2), math.sin(tilt / 2)
    cy, sy = math.cos(phi / 2), math.sin(phi / 2)
    data.qpos[:] = (
        xg,
        yg,
        R * ct,
        cz * cx * cy - sz * sx * sy,
        cz * sx * cy - sz * cx * sy,
        cz * cx * sy + sz * sx * cy,
        sz * cx * cy + cz * sx * sy,
        r,
    )
    data.qvel[:] = (
        R * (w2 * cp + w1 * sp * ct),
        R * (w2 * sp - w1 * cp * ct),
        -R * w1 * st,
        cf * w1 - sf * w3,
        w2,
        sf * w1 + cf * w3,
        sr + w1 * R,
    )


def full_layout(model: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray) -> tuple[Any, Any]:
    """(qpos (..., 8), qvel (..., 7)) of the full layout; a welded slider gets r = r_dot = 0."""
    if model.nq == 8:
        return qpos, qvel
    pad = np.zeros(qpos.shape[:-1] + (1,))
    return np.concatenate([qpos, pad], axis=-1), np.concatenate([qvel, pad], axis=-1)


def initial_data(model: mujoco.MjModel, x: State, params: Parameters) -> mujoco.MjData:
    """MjData at the analytic state ``x`` (`to_mujoco`; a welded slider drops r), forwarded."""
    qpos, qvel = to_mujoco(x, params)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos[: model.nq]
    data.qvel[:] = qvel[: model.nv]
    mujoco.mj_forward(model, data)
    return data
