"""The unicycle (11) with the slider locked at r = 0: a thin disc carrying a point mass at G.

The lock. r = 0 for all t means r_dot = sigma_r + R w1 = 0 (10), and its derivative
r_ddot = d sigma_r/dt + R dw1/dt = 0. The lock's constraint force is an internal force along
the axle, which is exactly what u is in (11): dw1/dt and d sigma_r/dt are affine in u and
dw2/dt, dw3/dt do not depend on it, so the u that keeps r fixed solves one linear equation,
u = -c(0) / (c(1) - c(0)) with c(u) = d sigma_r/dt + R dw1/dt (`locked_slider_force`). (11)
with that u (`locked_state_derivative`), started on the lock (`lock_slider`: r = 0,
sigma_r = -R w1), is the rigid rolling disc of mass m + m0 with the disc's inertia; its energy
(`analytic.equations.energy`) is conserved.

Linearised about straight rolling ((17) with r = 0, sigma_r = -R w1 and u eliminated by
r_ddot = 0): `locked_tilt_matrix`, whose critical speed is `locked_critical_speed`,
v = sqrt(g R (m + m0) / (3 m + 2 m0)), checked on the eigenvalues themselves by
`locked_critical_speed_from_eigenvalues`. SI units throughout.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

from analytic.equations import kinematics, pseudo_accelerations
from analytic.linear import pitch_rate, stability_boundary
from analytic.params import TABLE_1, Parameters
from analytic.state import State

LOCKED_TILT_STATES = ("w1", "w3", "tilt")
"""The state of `locked_tilt_matrix`, in its order."""


def lock_slider(x: State, p: Parameters = TABLE_1) -> State:
    """``x`` on the lock: r = 0 and sigma_r = -R w1, so that r_dot = sigma_r + R w1 = 0 (10)."""
    return x._replace(slider_pos=0.0, sigma_r=-p.radius * x.w1)


def locked_slider_force(x: State, p: Parameters = TABLE_1, lib: ModuleType = np) -> Any:
    """The axle force u [N] that keeps r_ddot = d sigma_r/dt + R dw1/dt = 0 in (11).

    (11) is affine in u, so u = -c(0) / (c(1) - c(0)) with c(u) = d sigma_r/dt + R dw1/dt.
    """

    def c(u: float) -> Any:
        dw1, _, _, dsr = pseudo_accelerations(x, u, p, lib)
        return dsr + p.radius * dw1

    c0 = c(0.0)
    return -c0 / (c(1.0) - c0)


def locked_pseudo_accelerations(
    x: State, p: Parameters = TABLE_1, lib: ModuleType = np
) -> tuple[Any, Any, Any, Any]:
    """(dw1, dw2, dw3, dsigma_r) of (11) at u = `locked_slider_force`; units as
    `analytic.equations.pseudo_accelerations`."""
    return pseudo_accelerations(x, locked_slider_force(x, p, lib), p, lib)


def locked_state_derivative(x: State, p: Parameters = TABLE_1, lib: ModuleType = np) -> State:
    """The right-hand side of (11) with the slider locked, as a `State` of time derivatives.

    r stays put when the start is on the lock (`lock_slider`).
    """
    return State(*locked_pseudo_accelerations(x, p, lib), *kinematics(x, p, lib))


def locked_tilt_matrix(speed: float, p: Parameters = TABLE_1) -> np.ndarray:
    """A (3x3) of the locked straight-rolling dynamics in `LOCKED_TILT_STATES` at speed v [m/s].

    From (17) with r = 0, sigma_r = -R w1 and u eliminated by r_ddot = 0:
    dw1 = [phi_dot_* (6 m + 4 m0) w3 + 4 g (m + m0) tilt / R] / (5 m + 4 m0), dw3 = -2 phi_dot_* w1.
    """
    m, R, m0, g = p.disc_mass, p.radius, p.point_mass, p.gravity
    w = pitch_rate(speed, p)
    den = 5 * m + 4 * m0
    return np.array(
        [
            [0.0, w * (6 * m + 4 * m0) / den, 4 * g * (m + m0) / (R * den)],
            [-2.0 * w, 0.0, 0.0],
            [1.0, 0.0, 0.0],
        ]
    )


def locked_critical_speed(p: Parameters = TABLE_1) -> float:
    """v_crit [m/s] with the slider locked at r = 0: sqrt(g R (m + m0) / (3 m + 2 m0)).

    On w3 = -2 phi_dot_* tilt, `locked_tilt_matrix` gives tilt'' = [4 g (m + m0) / R -
    2 phi_dot_*^2 (6 m + 4 m0)] tilt / (5 m + 4 m0), neutral at phi_dot_*^2 = g (m + m0) /
    (R (3 m + 2 m0)). For m0 = 0 this is the thin disc's sqrt(g R / 3); (18) (free mass) gives
    sqrt(g R / 2).
    """
    m, R, m0, g = p.disc_mass, p.radius, p.point_mass, p.gravity
    return math.sqrt(g * R * (m + m0) / (3 * m + 2 * m0))


def locked_critical_speed_from_eigenvalues(
    p: Parameters = TABLE_1, lo: float = 0.05, hi: float = 20.0, tol: float = 1e-12
) -> float:
    """The speed [m/s] where `locked_tilt_matrix` stops having an unstable eigenvalue.

    Bisection on the eigenvalues (a real part above 1e-7 1/s is unstable), independently of
    the closed form `locked_critical_speed`.
    """

    return stability_boundary(
        lambda v: float(np.linalg.eigvals(locked_tilt_matrix(v, p)).real.max()), lo, hi, tol
    )
