"""The trajectory type both simulators return, so comparison and logging never ask which one ran."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from analytic.state import PathState, State

StatusKind = Literal["ok", "fell", "diverged", "left_path"]


@dataclass(frozen=True)
class Status:
    """How a run ended: ``ok``, or a failure with its time [s], state and a message."""

    kind: StatusKind = "ok"
    time: float | None = None
    message: str = ""
    state: dict[str, float] | None = None

    @property
    def ok(self) -> bool:
        return self.kind == "ok"

    def as_dict(self) -> dict:
        return {"kind": self.kind, "time": self.time, "message": self.message, "state": self.state}


@dataclass
class Trajectory:
    """Samples of one closed-loop run on a uniform time grid, SI units.

    Attributes:
        model: ``analytic`` or ``mujoco``.
        time: sample times t [s], shape (N,).
        state: the `State` fields as arrays of shape (N,).
        path: the `PathState` fields (s, eps, theta) as arrays of shape (N,).
        force: the control force u [N], shape (N,).
        contact_point: P' (x, y) [m], shape (N, 2).
        status: how the run ended; the samples cover what was completed.
        extras: model-specific diagnostics (e.g. MuJoCo slip), arrays of shape (N,).
        warnings: simulator warnings worth reporting.
    """

    model: str
    time: np.ndarray
    state: State
    path: PathState
    force: np.ndarray
    contact_point: np.ndarray
    status: Status = field(default_factory=Status)
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.time)

    def signal(self, name: str) -> np.ndarray:
        """A named signal: any State or PathState field, ``force`` or ``contact_point``."""
        if name == "force":
            return self.force
        if name == "contact_point":
            return self.contact_point
        if name in State._fields:
            return getattr(self.state, name)
        if name in PathState._fields:
            return getattr(self.path, name)
        raise KeyError(f"unknown signal {name!r}")

    def summary(self) -> dict:
        """u_max [N], max |.| of the key signals, and the status (the JSON contract)."""

        def mx(a: np.ndarray) -> float | None:
            return float(np.max(np.abs(a))) if len(a) and np.all(np.isfinite(a)) else None

        return {
            "u_max": mx(self.force),
            "max_abs": {
                "lateral_error": mx(self.path.lateral_error),
                "heading_error": mx(self.path.heading_error),
                "tilt": mx(self.state.tilt),
                "slider_pos": mx(self.state.slider_pos),
            },
            "status": self.status.kind,
            "failure": None if self.status.ok else self.status.as_dict(),
        }
