"""Linear model of straight rolling in the path frame, eqs. (17), (19)-(22), SI units.

The state (19) is x = [w1, w2_hat, w3, sigma_r, tilt, r, phi, s, eps, theta] (w2 = phi_dot_* +
w2_hat), the input is u [N] and the outputs (22) are y = [w1, sigma_r, tilt, r, eps, theta].
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from analytic.errors import InvalidInputError
from analytic.params import Parameters

STATE_NAMES = (
    "w1",
    "w2_hat",
    "w3",
    "sigma_r",
    "tilt",
    "slider_pos",
    "phi",
    "s",
    "lateral_error",
    "heading_error",
)
OUTPUT_NAMES = ("w1", "sigma_r", "tilt", "slider_pos", "lateral_error", "heading_error")
OUTPUT_INDEX = tuple(STATE_NAMES.index(n) for n in OUTPUT_NAMES)
# The loop that the six gains act on: x without w2_hat, phi and s (they decouple, eigenvalue 0).
LOOP_NAMES = ("w1", "w3", "sigma_r", "tilt", "slider_pos", "lateral_error", "heading_error")
LOOP_INDEX = tuple(STATE_NAMES.index(n) for n in LOOP_NAMES)


def pitch_rate(speed: float, p: Parameters) -> float:
    """phi_dot_* = v / R [rad/s] for a straight-rolling speed v [m/s] of the contact point."""
    v = float(speed)
    if not math.isfinite(v):
        raise InvalidInputError(f"speed = {speed!r} is not finite; expected a finite speed in m/s")
    return v / p.radius


def state_matrices(pitch: float, p: Parameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (10x10), B (10x1), C (6x10) of (20)-(22) at the pitch rate ``pitch`` = phi_dot_* [rad/s]."""
    m, R, m0, g = p.disc_mass, p.radius, p.point_mass, p.gravity
    a = np.zeros((10, 10))
    i = {n: k for k, n in enumerate(STATE_NAMES)}
    a[i["w1"], i["w3"]] = 6 / 5 * pitch  # A_13
    a[i["w1"], i["tilt"]] = 4 * g / (5 * R)  # A_15
    a[i["w1"], i["slider_pos"]] = -4 * m0 * g / (5 * m * R**2)  # A_16
    a[i["w3"], i["w1"]] = -2 * pitch  # A_31
    a[i["sigma_r"], i["w3"]] = -R * pitch  # A_43
    a[i["sigma_r"], i["tilt"]] = -g  # A_45
    a[i["tilt"], i["w1"]] = 1.0
    a[i["slider_pos"], i["w1"]] = R
    a[i["slider_pos"], i["sigma_r"]] = 1.0
    a[i["phi"], i["w2_hat"]] = 1.0
    a[i["s"], i["w2_hat"]] = R
    a[i["lateral_error"], i["heading_error"]] = R * pitch  # A_9,10
    a[i["heading_error"], i["w3"]] = 1.0
    b = np.zeros((10, 1))
    b[i["w1"], 0] = 4 / (5 * m * R)
    b[i["sigma_r"], 0] = 1 / m0
    c = np.zeros((6, 10))
    c[np.arange(6), OUTPUT_INDEX] = 1.0
    return a, b, c


def output_controllability_rank(pitch: float, p: Parameters) -> int:
    """rank of M_oc = [CB, CAB, ..., CA^5 B] (paper: 6 for any phi_dot_* != 0)."""
    a, b, c = state_matrices(pitch, p)
    cols = [c @ np.linalg.matrix_power(a, k) @ b for k in range(6)]
    return int(np.linalg.matrix_rank(np.hstack(cols)))


# The u = 0 tilt dynamics: (w1, w3, sigma_r, tilt, r). eps and theta only integrate w3.
TILT_INDEX = tuple(STATE_NAMES.index(n) for n in ("w1", "w3", "sigma_r", "tilt", "slider_pos"))


def tilt_eigenvalues(speed: float, p: Parameters) -> np.ndarray:
    """Eigenvalues [1/s] of the uncontrolled tilt dynamics at speed v [m/s].

    Below the critical speed a real pair +-a (one unstable), above it an imaginary pair; besides
    a second imaginary pair and the simple zero of the conserved w3 + 2 phi_dot_* tilt.
    """
    a, _, _ = state_matrices(pitch_rate(speed, p), p)
    ev = np.linalg.eigvals(a[np.ix_(TILT_INDEX, TILT_INDEX)])
    return ev[np.lexsort((ev.imag, -ev.real))]


def max_growth_rate(speed: float, p: Parameters) -> float:
    """The largest real part [1/s] of the uncontrolled eigenvalues at speed v [m/s]."""
    return float(np.max(tilt_eigenvalues(speed, p).real))


def critical_speed_from_eigenvalues(
    p: Parameters, lo: float = 0.05, hi: float = 20.0, tol: float = 1e-12
) -> float:
    """The speed [m/s] where straight rolling stops having an unstable eigenvalue (u = 0).

    Found by bisection on the eigenvalues themselves, independently of formula (18).
    """
    return stability_boundary(lambda v: max_growth_rate(v, p), lo, hi, tol)


def stability_boundary(
    growth_rate: Callable[[float], float], lo: float = 0.05, hi: float = 20.0, tol: float = 1e-12
) -> float:
    """The speed [m/s] in [lo, hi] where ``growth_rate(v)`` [1/s] stops being positive.

    Bisection; a rate below 1e-7 1/s counts as neutral (near the boundary the rate of a
    divergence goes as sqrt(v_crit - v), so this places it to about 1e-14 m/s).
    """

    def unstable(v: float) -> bool:
        return growth_rate(v) > 1e-7

    if not unstable(lo) or unstable(hi):
        raise InvalidInputError(f"no stability change between {lo} and {hi} m/s")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if unstable(mid) else (lo, mid)
    return 0.5 * (lo + hi)
