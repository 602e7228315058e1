"""Kane's method (analytic.kane) against (11), (20)-(21), (18) and the locked slider."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from analytic import derivation as d
from analytic import equations, kane, linear, printed
from analytic.locked import (
    lock_slider,
    locked_critical_speed,
    locked_critical_speed_from_eigenvalues,
    locked_pseudo_accelerations,
    locked_tilt_matrix,
)
from analytic.params import TABLE_1, Parameters
from analytic.state import State
from analytic.steady import steady_turn_of_radius
from helpers import random_state

X_SYM = State(d.w1, d.w2, d.w3, d.sigma_r, d.tilt, d.r, d.psi, d.phi, d.x_G, d.y_G)


def test_vanishes_identically_proves_and_refutes() -> None:
    t = d.tilt
    assert kane.vanishes_identically(sp.sin(t) ** 2 + sp.cos(t) ** 2 - 1)
    assert kane.vanishes_identically(sp.tan(t) * sp.cos(t) - sp.sin(t))
    assert kane.vanishes_identically(d.m * (sp.sin(d.psi) ** 2 + sp.cos(d.psi) ** 2) - d.m)
    assert not kane.vanishes_identically(sp.sin(t) - sp.cos(t) * sp.tan(t) + d.r * 1e-30)
    assert not kane.vanishes_identically(sp.sin(t) ** 2 - 1)


def test_mass_entries_lose_the_sin_cos_that_cancel() -> None:
    """A mass-matrix entry is factored free of sin, cos where S^2 + C^2 = 1 removes them, and
    goes the trigsimp way where it does not."""
    t, p = d.tilt, d.psi
    one = (sp.sin(t) ** 2 + sp.cos(t) ** 2) * (sp.sin(p) ** 2 + sp.cos(p) ** 2)
    entry = (4 * d.m * d.R**2 * one + 4 * d.m0 * d.r**2 * sp.cos(t) ** 2 * one
             + 4 * d.m0 * d.r**2 * sp.sin(t) ** 2) / 4
    assert kane._factored_mass_entry(entry) == d.m * d.R**2 + d.m0 * d.r**2
    kept = d.m * sp.sin(t) * sp.tan(t) + d.m * sp.cos(t)
    assert kane._factored_mass_entry(kept) == sp.factor(sp.trigsimp(kept))
    assert kane._factored_mass_entry(kept).has(sp.cos)


def test_mass_matrix_is_the_pseudo_velocity_inertia() -> None:
    """M over (w1, w2, w3, sigma_r): constant in the yaw, symmetric, positive definite."""
    mm = kane.kane_equations().mass_matrix
    assert mm.free_symbols == {d.m, d.R, d.m0, d.r}
    assert mm == mm.T
    expected = sp.Matrix(
        [
            [(5 * d.m * d.R**2 + 4 * d.m0 * d.r**2) / 4, 0, 0, 0],
            [0, d.R**2 * (3 * d.m + 2 * d.m0) / 2, -d.R * d.m0 * d.r, 0],
            [0, -d.R * d.m0 * d.r, (d.m * d.R**2 + 4 * d.m0 * d.r**2) / 4, 0],
            [0, 0, 0, d.m0],
        ]
    )
    assert (mm - expected).applyfunc(sp.simplify) == sp.zeros(4, 4)


def test_kane_equations_are_eq_11_symbolically() -> None:
    """(a) M a - f vanishes identically for a = (11) as the project computes it; M is
    invertible, so Kane's pseudo accelerations are (11)."""
    a = equations.pseudo_accelerations(X_SYM, d.u, kane.symbolic_parameters(), sp)
    lines = kane.residual_lines(a)
    assert all(kane.vanishes_identically(lines[k]) for k in range(4))
    # and a wrong candidate is caught: (11) with the sign of u flipped in dw1
    wrong = (a[0].subs(d.u, -d.u), *a[1:])
    assert not kane.vanishes_identically(kane.residual_lines(wrong)[0])


def test_kane_equations_are_eq_11_numerically() -> None:
    """(a) at 300 random states and parameters: relative difference below 1e-12."""
    rng = np.random.default_rng(1)
    f = kane.numeric_pseudo_accelerations()
    worst = 0.0
    for _ in range(300):
        p = Parameters(*(v * rng.uniform(0.5, 2.0) for v in (10.0, 0.3, 5.0, 9.81)))
        x = random_state(rng)
        u = rng.uniform(-20, 20)
        ka = f(p.disc_mass, p.radius, p.point_mass, p.gravity, u, *x[:6], x.psi)
        ref = np.array(equations.pseudo_accelerations(x, u, p, math))
        worst = max(worst, float(np.max(np.abs(ka - ref) / np.maximum(np.abs(ref), 1e-300))))
    assert worst < 1e-12


def test_locked_kane_model_is_analytic_locked() -> None:
    """Kane's locked model (a particle at G) has the accelerations of (11) with the lock's u."""
    rng = np.random.default_rng(2)
    f = kane.numeric_pseudo_accelerations(locked=True)
    for _ in range(100):
        x = lock_slider(random_state(rng))
        p = TABLE_1
        ka = f(p.disc_mass, p.radius, p.point_mass, p.gravity, 0.0, *x[:6], x.psi)
        ref = np.array(locked_pseudo_accelerations(x, p, math)[:3])
        assert ka == pytest.approx(ref, rel=1e-12, abs=1e-12)


def test_each_model_is_built_once_however_locked_is_passed() -> None:
    """The caches key on the model: f(), f(False) and f(locked=False) are one result."""
    for f in (kane.kane_equations, kane.kane_linearisation, kane.kane_critical_pitch_rate):
        assert f() is f(False) is f(locked=False)
        assert f(True) is f(locked=True) is not f()


def test_kane_linearisation_is_eqs_20_21() -> None:
    """(b) A and B of Kane's linearisation equal the printed (20)-(21) exactly, and the code."""
    a, b = kane.kane_linearisation()
    assert (a - printed.a_matrix()).applyfunc(sp.simplify) == sp.zeros(10, 10)
    assert (b - printed.b_matrix()).applyfunc(sp.simplify) == sp.zeros(10, 1)
    fa = sp.lambdify((*kane.PARAMETER_SYMBOLS, d.pitch_rate), a, "numpy")
    fb = sp.lambdify((*kane.PARAMETER_SYMBOLS, d.pitch_rate), b, "numpy")
    for pitch in (-7.0, 0.0, 3.3, 16.0):
        a_code, b_code, _ = linear.state_matrices(pitch, TABLE_1)
        args = (10.0, 0.3, 5.0, 9.81, pitch)
        assert np.array(fa(*args), float) == pytest.approx(a_code, rel=1e-14, abs=1e-14)
        assert np.array(fb(*args), float) == pytest.approx(b_code, rel=1e-14, abs=1e-14)


def test_locked_linearisation_is_locked_tilt_matrix() -> None:
    for v in (0.0, 0.7, 1.05, 4.0):
        assert kane.kane_tilt_matrix(v, locked=True) == pytest.approx(
            locked_tilt_matrix(v, TABLE_1), rel=1e-14, abs=1e-14
        )


def test_critical_speeds() -> None:
    """(c) free slider (18) = 1.213054 m/s and locked ~1.0505 m/s; closed forms and bisections
    of Kane's and the project's eigenvalues agree to 1e-10."""
    assert d.equivalent(kane.kane_critical_pitch_rate(), printed.critical_pitch_rate())
    free = kane.kane_critical_speed()
    assert free == pytest.approx(1.213054, abs=5e-7)
    for other in (
        TABLE_1.critical_speed,
        kane.kane_critical_speed_from_eigenvalues(),
        linear.critical_speed_from_eigenvalues(TABLE_1),
    ):
        assert abs(other - free) / free < 1e-10
    lock = kane.kane_critical_speed(locked=True)
    assert lock == pytest.approx(1.0505, abs=5e-5)
    for other in (
        locked_critical_speed(TABLE_1),
        kane.kane_critical_speed_from_eigenvalues(locked=True),
        locked_critical_speed_from_eigenvalues(TABLE_1),
    ):
        assert abs(other - lock) / lock < 1e-10


def test_kane_steady_turn_is_the_steady_turn_of_eq_11() -> None:
    a = steady_turn_of_radius(3.0, 5.0, "free")
    b = kane.kane_steady_turn(3.0, 5.0, "free")
    assert float(b["residual"]) < 1e-30
    for n in ("tilt", "slider_pos", "w2", "w3"):
        assert float(b[n]) == pytest.approx(getattr(a, n), rel=1e-13)
    assert b["force"] == 0
