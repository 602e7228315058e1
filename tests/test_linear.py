"""The linear model (17)-(22) against a numerical Jacobian of the nonlinear model we simulate."""

import math

import numpy as np
import pytest

from analytic import equations as eq
from analytic.linear import (
    STATE_NAMES,
    critical_speed_from_eigenvalues,
    output_controllability_rank,
    pitch_rate,
    state_matrices,
    tilt_eigenvalues,
)
from analytic.state import PathState, State


def nonlinear_rhs(z: np.ndarray, u: float, pitch: float, params) -> np.ndarray:
    """The loop of (11) + (16) on a straight path (kappa = 0) in the coordinates (19)."""
    w1, w2h, w3, sr, tilt, r, phi, s, e, th = z
    x = State(w1, pitch + w2h, w3, sr, tilt, r, 0.0, phi, 0.0, 0.0)
    d = eq.state_derivative(x, u, params, math)
    q = eq.path_frame_rates(x, PathState(s, e, th), 0.0, params, math)
    # Coordinates (19): phi_dot - phi_dot_* is the linear model's phi rate, s likewise.
    return np.array(
        [
            d.w1,
            d.w2,
            d.w3,
            d.sigma_r,
            d.tilt,
            d.slider_pos,
            d.phi - pitch,
            q.s - pitch * params.radius,
            q.lateral_error,
            q.heading_error,
        ]
    )


@pytest.mark.parametrize("speed", [0.5, 1.0, 5.0, -2.0])
def test_matrices_are_the_jacobian_of_the_nonlinear_model(params, speed):
    pitch = pitch_rate(speed, params)
    a, b, _ = state_matrices(pitch, params)
    h = 1e-6
    jac = np.zeros((10, 10))
    for k in range(10):
        dz = np.zeros(10)
        dz[k] = h
        jac[:, k] = (nonlinear_rhs(dz, 0, pitch, params) - nonlinear_rhs(-dz, 0, pitch, params)) / (
            2 * h
        )
    jb = (
        nonlinear_rhs(np.zeros(10), h, pitch, params)
        - nonlinear_rhs(np.zeros(10), -h, pitch, params)
    ) / (2 * h)
    assert np.allclose(a, jac, atol=1e-7), STATE_NAMES
    assert np.allclose(b[:, 0], jb, atol=1e-9)


@pytest.mark.parametrize("speed", [0.3, 1.0, 5.0])
def test_output_controllable(params, speed):
    assert output_controllability_rank(pitch_rate(speed, params), params) == 6


def test_critical_speed_from_eigenvalues_matches_18(params):
    v = critical_speed_from_eigenvalues(params)
    assert v == pytest.approx(params.critical_speed, rel=1e-9)  # (18), (28)
    assert v == pytest.approx(1.21, abs=0.005)
    assert tilt_eigenvalues(0.99 * v, params).real.max() > 0.05
    assert tilt_eigenvalues(1.01 * v, params).real.max() < 1e-9
