"""MJCF geometry as Rerun archetypes, and body poses from qpos via mj_kinematics.

The visual-only geoms of the model (contype = conaffinity = 0: wheel_disc, spin_mark, axle,
point_mass in models/unicycle.xml) become static Rerun shapes in their geom frames; the bodies
that carry them form an entity tree whose poses (relative to the parent body) are computed in
bulk from a (N, nq) array of qpos. Both simulators are drawn through this one route, so they
look alike.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from analytic.params import Parameters
from analytic.trajectory import Trajectory
from unicycle_mj.comparison import entity_part
from unicycle_mj.sim.model import (
    DEFAULT_SETTINGS,
    GROUND,
    MujocoSettings,
    compiled_model,
    load_model,
    shared_model,
)
from unicycle_mj.sim.state import rotation_from_quat, to_mujoco
from unicycle_mj.view.calls import recording_now

if TYPE_CHECKING:
    import rerun as rr
else:  # Rerun's own objects, or deferred calls for the recorder process (`calls`)
    from unicycle_mj.view.calls import rr

TIMELINE = "time"
"""The timeline of every time series [s]."""

_G = mujoco.mjtGeom


def time_columns(t: np.ndarray) -> list[rr.TimeColumn]:
    """The index of a bulk ``send_columns``: the sample times ``t`` [s] on `TIMELINE`."""
    return [rr.TimeColumn(TIMELINE, duration=t)]


def log_series(
    rec: rr.RecordingStream,
    entity: str,
    times: Sequence[rr.TimeColumn] | None,
    values: np.ndarray | None,
    style: rr.SeriesLines | None,
) -> None:
    """One plotted signal: its line ``style`` (static; None: logged already), then ``values``
    at ``times`` in one column batch (none if ``times`` is None: a run without samples still
    gets its legend)."""
    if style is not None:
        rec.log(entity, style, static=True)
    if times is not None:
        rec.send_columns(entity, times, rr.Scalars.columns(scalars=values))


@dataclass(frozen=True)
class BodyNode:
    """A body drawn in Rerun: its entity path below the model root and its drawable geoms."""

    body_id: int
    parent_id: int
    path: str
    geoms: tuple[int, ...]


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int, fallback: str) -> str:
    return entity_part(mujoco.mj_id2name(model, obj, i) or f"{fallback}_{i}")


def visual_geoms(model: mujoco.MjModel) -> list[int]:
    """Ids of the visual-only geoms (contype = conaffinity = 0) that are not planes."""
    return [
        g
        for g in range(model.ngeom)
        if model.geom_contype[g] == 0
        and model.geom_conaffinity[g] == 0
        and model.geom_type[g] != _G.mjGEOM_PLANE
    ]


def body_tree(model: mujoco.MjModel) -> list[BodyNode]:
    """The bodies carrying visual geoms and their ancestors, parents before children."""
    geoms: dict[int, list[int]] = {}
    for g in visual_geoms(model):
        geoms.setdefault(int(model.geom_bodyid[g]), []).append(g)
    keep: set[int] = set()
    for b in geoms:
        while b > 0 and b not in keep:
            keep.add(b)
            b = int(model.body_parentid[b])
    nodes: dict[int, BodyNode] = {}
    for b in sorted(keep):  # MuJoCo numbers parents before their children
        parent = int(model.body_parentid[b])
        name = _name(model, mujoco.mjtObj.mjOBJ_BODY, b, "body")
        path = f"{nodes[parent].path}/{name}" if parent in nodes else name
        nodes[b] = BodyNode(b, parent, path, tuple(geoms.get(b, ())))
    return list(nodes.values())


def geom_name(model: mujoco.MjModel, g: int) -> str:
    """Entity name of geom ``g``."""
    return _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, "geom")


def geom_shape(model: mujoco.MjModel, g: int) -> rr.AsComponents | None:
    """The shape of geom ``g`` in its own frame, coloured by its rgba; None if not drawable."""
    kind, size = model.geom_type[g], model.geom_size[g]
    color = np.round(np.clip(model.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
    solid = rr.components.FillMode.Solid
    if kind == _G.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[size[[0, 0, 0]]], colors=color, fill_mode=solid)
    if kind == _G.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=color, fill_mode=solid)
    if kind == _G.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color, fill_mode=solid)
    if kind == _G.mjGEOM_CYLINDER:  # along z, centred
        return rr.Cylinders3D(lengths=2 * size[1], radii=size[0], colors=color, fill_mode=solid)
    if kind == _G.mjGEOM_CAPSULE:  # Rerun's capsule starts at its origin, MuJoCo's is centred
        return rr.Capsules3D(
            lengths=2 * size[1],
            radii=size[0],
            translations=[[0, 0, -size[1]]],
            colors=color,
            fill_mode=solid,
        )
    if kind == _G.mjGEOM_MESH:
        m = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
        f0, nf = model.mesh_faceadr[m], model.mesh_facenum[m]
        return rr.Mesh3D(
            vertex_positions=model.mesh_vert[v0 : v0 + nv],
            triangle_indices=model.mesh_face[f0 : f0 + nf],
            albedo_factor=color,
        )
    return None


def xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's (w, x, y, z) quaternions as Rerun's (x, y, z, w), shape (..., 4)."""
    return np.concatenate([quat_wxyz[..., 1:], quat_wxyz[..., :1]], axis=-1)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def body_poses(
    model: mujoco.MjModel, nodes: list[BodyNode], qpos: np.ndarray
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Pose of each body relative to its parent body for every row of ``qpos`` (N, nq).

    Returns body id -> (translation (N, 3) [m], quaternion (N, 4) as w, x, y, z).
    """
    data = mujoco.MjData(model)
    qpos = np.atleast_2d(np.asarray(qpos, dtype=float))
    n = len(qpos)
    xpos, xquat = np.empty((n, model.nbody, 3)), np.empty((n, model.nbody, 4))
    # the MjData arrays bound once: views of its buffers, valid as long as ``data`` lives
    q, p_all, q_all, kinematics = data.qpos, data.xpos, data.xquat, mujoco.mj_kinematics
    for k, row in enumerate(qpos):
        q[:] = row
        kinematics(model, data)
        xpos[k] = p_all
        xquat[k] = q_all
    out = {}
    for node in nodes:
        p, q = xpos[:, node.body_id], xquat[:, node.body_id]
        if node.parent_id > 0:
            conj = xquat[:, node.parent_id] * np.array([1.0, -1.0, -1.0, -1.0])
            rot_t = np.swapaxes(rotation_from_quat(xquat[:, node.parent_id]), -1, -2)
            p = np.einsum("nij,nj->ni", rot_t, p - xpos[:, node.parent_id])
            q = _quat_mul(conj, q)
        out[node.body_id] = (p, q)
    return out


@dataclass(frozen=True)
class Drawing:
    """What every model of a comparison is drawn from: the compiled MJCF model, its body tree
    (`body_tree`) and the static shapes of its visual geoms (`drawable_geoms`)."""

    model: mujoco.MjModel
    nodes: list[BodyNode]
    geometry: list[tuple[str, list]]


def drawing(params: Parameters, settings: MujocoSettings | None) -> Drawing:
    """The `Drawing` of the unicycle for ``params`` and ``settings`` (MuJoCo's own, default if
    None), from the model the runs share (`unicycle_mj.sim.model.shared_model`), made once per
    process for equal (params, settings); a user's MJCF file (``settings.mjcf``) is read again
    every time, so that an edit shows."""
    settings = settings or DEFAULT_SETTINGS
    if shared_model(params, settings) is None:
        return _drawing(load_model(params, settings=settings))
    return _packaged_drawing(params, settings, recording_now())


def _drawing(model: mujoco.MjModel) -> Drawing:
    nodes = body_tree(model)
    return Drawing(model, nodes, drawable_geoms(model, nodes))


@functools.lru_cache(maxsize=8)
def _packaged_drawing(params: Parameters, settings: MujocoSettings, recorded: bool) -> Drawing:
    # ``recorded``: its shapes are Rerun's objects or deferred calls (`calls.recorded`)
    return _drawing(compiled_model(params, settings))


def drawable_geoms(model: mujoco.MjModel, nodes: list[BodyNode]) -> list[tuple[str, list]]:
    """(entity below the unicycle, [local pose, shape]) of each drawable visual geom."""
    out = []
    for node in nodes:
        for g in node.geoms:
            shape = geom_shape(model, g)
            if shape is not None:
                local = rr.Transform3D(
                    translation=model.geom_pos[g],
                    quaternion=rr.Quaternion(xyzw=xyzw(model.geom_quat[g])),
                )
                out.append((f"{node.path}/{geom_name(model, g)}", [local, shape]))
    return out


def log_unicycle(
    rec: rr.RecordingStream,
    root: str,
    model: mujoco.MjModel,
    nodes: list[BodyNode],
    geometry: list[tuple[str, list]],
    tr: Trajectory,
    params: Parameters,
    times: Sequence[rr.TimeColumn] | None = None,
) -> None:
    """Static geometry and per-sample body poses of ``tr`` drawn from the MJCF model
    (``times``: `time_columns` of ``tr.time``, if made already)."""
    for entity, parts in geometry:
        rec.log(f"{root}/{entity}", *parts, static=True)
    poses = body_poses(model, nodes, to_mujoco(tr.state, params)[0])
    t = time_columns(tr.time) if times is None else times
    for node in nodes:
        pos, quat = poses[node.body_id]
        rec.send_columns(
            f"{root}/{node.path}", t, rr.Transform3D.columns(translation=pos, quaternion=xyzw(quat))
        )


def log_ground(
    rec: rr.RecordingStream, prefix: str, model: mujoco.MjModel, pts: np.ndarray
) -> None:
    """A ground quad under the points ``pts`` (M, 2), 1 m beyond them, in the MJCF ground's
    colour."""
    (x0, y0), (x1, y1) = pts.min(axis=0) - 1.0, pts.max(axis=0) + 1.0
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, GROUND)
    rgba = model.geom_rgba[g] if g >= 0 else np.array([0.8, 0.8, 0.8, 1.0])
    color = np.round(np.clip(rgba, 0, 1) * 255).astype(np.uint8)
    rec.log(
        f"{prefix}/ground",
        rr.Mesh3D(
            vertex_positions=[[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]],
            triangle_indices=[[0, 1, 2], [0, 2, 3]],
            vertex_normals=[[0, 0, 1]] * 4,
            albedo_factor=color,
        ),
        static=True,
    )
