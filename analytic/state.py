"""Named state vectors of the analytic model.

`State` holds the four pseudo velocities (10) and the six generalized coordinates (9) of the
Appellian model (11); `PathState` holds the path-frame coordinates of (16). Both are NamedTuples,
so the equations accept floats, numpy arrays (one value per sample) or sympy symbols alike.
"""

from __future__ import annotations

from typing import Any, NamedTuple


class State(NamedTuple):
    """State of eq. (11), SI units.

    Attributes:
        w1: omega_1 = tilt rate [rad/s], eq. (10).
        w2: omega_2 = phi_dot + psi_dot sin(tilt) [rad/s], eq. (10).
        w3: omega_3 = psi_dot cos(tilt) [rad/s], eq. (10).
        sigma_r: sigma_r = r_dot - tilt_dot R [m/s], velocity of the point mass along the axle.
        tilt: vartheta, tilt of the disc plane from the vertical [rad].
        slider_pos: r, position of the point mass along the axle from the centre G [m].
        psi: yaw [rad].
        phi: pitch (spin) angle of the disc [rad].
        x_G: x coordinate of the disc centre G in the earth frame F0 [m].
        y_G: y coordinate of the disc centre G [m].
    """

    w1: Any = 0.0
    w2: Any = 0.0
    w3: Any = 0.0
    sigma_r: Any = 0.0
    tilt: Any = 0.0
    slider_pos: Any = 0.0
    psi: Any = 0.0
    phi: Any = 0.0
    x_G: Any = 0.0
    y_G: Any = 0.0


class PathState(NamedTuple):
    """Path-frame coordinates of the contact point P', eq. (16).

    Attributes:
        s: arc length of the closest path point D [m].
        lateral_error: epsilon, signed distance of P' from the path, positive to the left [m].
        heading_error: theta = psi - psi_des(s) [rad].
    """

    s: Any = 0.0
    lateral_error: Any = 0.0
    heading_error: Any = 0.0


N_STATE = len(State._fields)
N_PATH = len(PathState._fields)
