"""MuJoCo's ground reaction: the contact force on the wheel, in the wheel frame of
`analytic.reaction` (normal, longitudinal, lateral), as `analytic.reaction.GroundReaction`.

mj_contactForce gives contact i's force in its contact frame, whose rows (data.contact.frame,
3 x 3) are the normal, pointing from geom[0] to geom[1], and two tangents; the force is the one
geom[1] receives (so the wheel receives it when it is geom[1], its opposite when it is
geom[0]). Rotated to the world (frame^T f) and summed over the contacts between
`wheel_contact` and `ground`, it is projected on the wheel frame: e_z, x1 = y2 x e_z / |..|
(y2 the wheel's axle, its local y axis) and y1 = e_z x x1.

The contact forces are those of MuJoCo's last forward computation, so ``data`` must hold
mj_forward's results for the state of interest. After mj_step they do not in general (with RK4
they belong to the last stage, not to the state reached): `ContactReader.sample` runs
mj_forward at the state and control it is given, and the closed loops read the force of each
sample inside the first step from it, after that step's own mj_forward
(`unicycle_mj.sim.simulate.split_step`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from analytic.params import Parameters
from analytic.reaction import GroundReaction
from analytic.state import State
from unicycle_mj.sim.model import (
    DEFAULT_SETTINGS,
    GROUND,
    WHEEL,
    WHEEL_CONTACT,
    MujocoSettings,
    load_model,
)
from unicycle_mj.sim.state import read_state, write_state


class ContactReader:
    """Reads the wheel-ground contact force of one compiled unicycle model.

    Args:
        model: a model from `unicycle_mj.sim.model.load_model` (geoms ``wheel_contact`` and
            ``ground``, body ``wheel``).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        geom = mujoco.mjtObj.mjOBJ_GEOM
        self.model = model
        self.wheel_geom = mujoco.mj_name2id(model, geom, WHEEL_CONTACT)
        self.ground_geom = mujoco.mj_name2id(model, geom, GROUND)
        self.wheel_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, WHEEL)
        self._local = np.zeros(6)

    def world_force(self, data: mujoco.MjData) -> np.ndarray:
        """The ground's force on the wheel [N], world frame, summed over wheel-ground contacts."""
        return np.array(self._world_force(data))

    def _world_force(self, data: mujoco.MjData) -> tuple[float, float, float]:
        # in float arithmetic, the order of read_reaction in _loop.c (the compiled loop's)
        fx = fy = fz = 0.0
        n = data.ncon
        if not n:
            return fx, fy, fz
        wheel, ground, local = self.wheel_geom, self.ground_geom, self._local
        geoms, frames = data.contact.geom.tolist(), data.contact.frame.tolist()
        for i in range(n):
            g0, g1 = geoms[i]
            if not ((g0 == wheel and g1 == ground) or (g0 == ground and g1 == wheel)):
                continue
            mujoco.mj_contactForce(self.model, data, i, local)
            f0, f1, f2 = local.tolist()[:3]
            fr = frames[i]  # rows: normal, tangents; world = frame^T f
            wx = fr[0] * f0 + fr[3] * f1 + fr[6] * f2
            wy = fr[1] * f0 + fr[4] * f1 + fr[7] * f2
            wz = fr[2] * f0 + fr[5] * f1 + fr[8] * f2
            if g1 == wheel:
                fx, fy, fz = fx + wx, fy + wy, fz + wz
            else:
                fx, fy, fz = fx + -wx, fy + -wy, fz + -wz
        return fx, fy, fz

    def reaction(self, data: mujoco.MjData) -> GroundReaction:
        """`world_force` in the wheel frame: (N, F_lon, F_lat) [N] as floats."""
        fx, fy, fz = self._world_force(data)
        rot = data.xmat[self.wheel_body].tolist()  # row-major 3 x 3; the axle y2 is column 1
        x1x, x1y = rot[4], -rot[1]  # y2 x e_z
        norm = math.sqrt(x1x * x1x + x1y * x1y)
        x1x, x1y = x1x / norm, x1y / norm
        y1x, y1y = -x1y, x1x  # e_z x x1
        return GroundReaction(fz, fx * x1x + fy * x1y + fz * 0.0, fx * y1x + fy * y1y + fz * 0.0)

    def sample(self, data: mujoco.MjData, u: float) -> GroundReaction:
        """The reaction at data's state with the control u [N]: sets data.ctrl, runs mj_forward
        (which leaves qpos, qvel and the solver's warm start as they are)."""
        data.ctrl[0] = u
        mujoco.mj_forward(self.model, data)
        return self.reaction(data)


def contact_force_world(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """`ContactReader.world_force` for one call [N]."""
    return ContactReader(model).world_force(data)


def contact_reaction(model: mujoco.MjModel, data: mujoco.MjData) -> GroundReaction:
    """`ContactReader.reaction` for one call: (N, F_lon, F_lat) [N]."""
    return ContactReader(model).reaction(data)


def held_reaction(
    x: State,
    u: float,
    params: Parameters,
    settings: MujocoSettings = DEFAULT_SETTINGS,
    duration: float = 0.5,
) -> tuple[GroundReaction, State]:
    """MuJoCo's contact force after holding the slider force u [N] for ``duration`` [s] from the
    analytic state ``x`` (on a steady circle: once the start transient of the contact settled),
    and MuJoCo's state then (in the paper's terms)."""
    model = load_model(params, settings=settings)
    data = mujoco.MjData(model)
    write_state(data, x, params)
    data.ctrl[0] = u
    mujoco.mj_step(model, data, nstep=round(duration / model.opt.timestep))
    reaction = ContactReader(model).sample(data, u)
    return reaction, read_state(data, params)
