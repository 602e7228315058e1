"""Symbolic audit: independent derivation vs equations.py (what we compute with) vs the print."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import sympy as sp

from analytic import derivation as d
from analytic import equations as eq
from analytic import printed as pr
from analytic.state import PathState, State
from analytic.symbolic import fixed_sympy_random, jacobian_at

P_SYM = SimpleNamespace(disc_mass=d.m, radius=d.R, point_mass=d.m0, gravity=d.g)
X_SYM = State(d.w1, d.w2, d.w3, d.sigma_r, d.tilt, d.r, d.psi, d.phi, d.x_G, d.y_G)
Q_SYM = PathState(d.s, d.eps, d.theta)
TABLE_1 = {d.m: 10, d.R: sp.Rational(3, 10), d.m0: 5, d.g: sp.Rational(981, 100)}


def assert_same(a: sp.Expr, b: sp.Expr) -> None:
    assert d.equivalent(a, b), sp.simplify(a - b)


def test_equivalent_proves_and_refutes() -> None:
    """Rational identities by cancel, trigonometric ones by trigsimp, and nonzero differences
    of either kind refuted."""
    t = d.tilt
    assert d.equivalent((d.m**2 - d.R**2) / (d.m - d.R), d.m + d.R)
    assert not d.equivalent(d.m / d.R, d.m / d.R + d.g * sp.Rational(1, 10**30))
    assert d.equivalent(sp.tan(t) * sp.cos(t), sp.sin(t))
    assert d.equivalent(sp.sin(t) ** 2 / (1 - sp.cos(t) ** 2), 1)
    assert not d.equivalent(sp.sin(t) ** 2, 1 + sp.cos(t) ** 2)


def test_jacobian_at_a_point_is_the_jacobian_there() -> None:
    """Column by column, each derivative after the other variables are put at the point: the
    Jacobian there, the same expressions."""
    t, r, w = d.tilt, d.r, d.w1
    f = sp.Matrix([sp.sin(t) * r + t**2 * w + d.m * r * w, sp.cos(t) * w / (1 + r) + d.g * t])
    point = {t: 0, r: 1, w: 0}
    assert jacobian_at(f, (t, r, w), point) == f.jacobian((t, r, w)).subs(point)
    assert jacobian_at(f, (t, r, w), point) == sp.Matrix([[1, 0, d.m], [d.g, 0, sp.Rational(1, 2)]])


def test_fixed_sympy_random_repeats_its_draws_and_restores_the_generator() -> None:
    """The same draws in every block (so multivariate factor tries the same points on every
    run), and sympy's generator left as it was found."""
    from sympy.core import random as sympy_random

    before = sympy_random.rng.getstate()
    draws = []
    for _ in range(2):
        with fixed_sympy_random():
            draws.append([sympy_random.randint(-(10**9), 10**9) for _ in range(3)])
    assert draws[0] == draws[1]
    assert sympy_random.rng.getstate() == before
    with fixed_sympy_random(1):
        assert [sympy_random.randint(-(10**9), 10**9) for _ in range(3)] != draws[0]


# --- (11) -------------------------------------------------------------------------------------


def test_dynamics_match_equations_py() -> None:
    """(i) the code we compute with equals the Gibbs-Appell derivation, line by line."""
    code = eq.pseudo_accelerations(X_SYM, d.u, P_SYM, lib=sp)
    for a, b in zip(d.derived_pseudo_accelerations(), code, strict=True):
        assert_same(a, b)


def test_kinematics_match_equations_py_and_print() -> None:
    derived = d.derived_kinematics()
    assert_same(derived[6], -d.R * d.w1 * sp.sin(d.tilt))  # z_G_dot of (7)
    for a, b, c in zip(derived[:6], eq.kinematics(X_SYM, P_SYM, lib=sp), pr.kinematics(),
                       strict=True):
        assert_same(a, b)
        assert_same(a, c)


def test_dynamics_match_print_up_to_erratum_e1() -> None:
    """(ii) the printed right-hand sides of (11) are right; only the double dots are wrong."""
    for a, b in zip(d.derived_pseudo_accelerations(), pr.pseudo_accelerations(), strict=True):
        assert_same(a, b)
    e1 = d.errata()[0]
    assert (e1.key, e1.equation) == ("E1", "(11)")
    assert all(isinstance(x.lhs, sp.Derivative) and x.lhs.derivative_count == 1
               for x in e1.corrected_expr)


def test_energy_balance() -> None:
    """Independent check of the derivation: d(T + V)/dt = u r_dot (the only non-conservative
    power), with T + V taken from equations.energy."""
    E = eq.energy(X_SYM, P_SYM, lib=sp)
    dyn = d.derived_pseudo_accelerations()
    kin = d.derived_kinematics()
    rates = dict(zip(d.PSEUDO_VELOCITIES, dyn, strict=True)) | {d.tilt: kin[0], d.r: kin[1]}
    dE = sum(E.diff(q) * dq for q, dq in rates.items())
    assert_same(dE, d.u * kin[1])


# --- (12), (14), (15), (16) ---------------------------------------------------------------------


def test_contact_point_and_pole_velocity() -> None:
    xp, yp, zp = d.derived_contact_point()
    assert zp == 0
    for a, b in zip((xp, yp), eq.contact_point(X_SYM, P_SYM, lib=sp), strict=True):
        assert_same(a, b)
    vel = d.derived_pole_velocity()
    for a, b, c in zip(vel, eq.contact_point_velocity(X_SYM, P_SYM, lib=sp), pr.pole_velocity(),
                       strict=True):
        assert_same(a, b)
        assert_same(a, c)


def test_path_transformation_matches_print() -> None:
    """(15) from P' = D(s) + eps n(s)."""
    printed = pr.path_transformation(d.POLE_VX, d.POLE_VY, d.PSI_DOT)
    for a, b in zip(d.derived_path_transformation(), printed, strict=True):
        assert_same(a, b)


def test_path_frame_rates() -> None:
    """(iii) derived (16) equals equations.path_frame_rates and the print."""
    code = eq.path_frame_rates(X_SYM, Q_SYM, d.kappa, P_SYM, lib=sp)
    for a, b, c in zip(d.derived_path_frame_rates(), code, pr.path_frame_rates(), strict=True):
        assert_same(a, b)
        assert_same(a, c)


# --- (17)-(22), (25) ----------------------------------------------------------------------------


def test_linearisation_matches_print() -> None:
    """(iv) A, B from the derived nonlinear model equal (20)-(21) and the lines of (17)."""
    A, B = d.derived_linearisation()
    assert (A - pr.a_matrix()).applyfunc(sp.simplify) == sp.zeros(10, 10)
    assert (B - pr.b_matrix()).applyfunc(sp.simplify) == sp.zeros(10, 1)
    x = sp.Matrix(d.LINEAR_STATE)
    drift = sp.zeros(10, 1)
    drift[d.LINEAR_STATE.index(d.phi)] = d.pitch_rate
    drift[d.LINEAR_STATE.index(d.s)] = d.R * d.pitch_rate
    assert (A * x + B * d.u + drift - sp.Matrix(pr.linear_system())).expand() == sp.zeros(10, 1)


def test_conserved_quantity_and_closed_loop_polynomial() -> None:
    """w3 + 2 phi* tilt is conserved for every K; det(25) = lam^4 prod(lam - lam_i)."""
    A, B = d.derived_linearisation()
    ell = d.conserved_row()
    assert (ell * A).expand() == sp.zeros(1, 10) and (ell * B)[0] == 0
    K = sp.Matrix([[d.derived_gains()[n] for n in d.GAIN_NAMES]])
    roots = (-1, -2, -3, -4, -5, -6)
    for v in (1, 5):  # exact rationals; generic symbols take ~25 s
        vals = d.lambdas_from_roots(roots) | {d.pitch_rate: sp.Rational(10, 3) * v}
        Acl = (A - B * K * d.output_matrix()).subs(vals)
        char = Acl.charpoly(d.lam).as_expr(d.lam)
        assert sp.expand(char - d.lam**4 * sp.prod([d.lam - q for q in roots])) == 0


def test_output_controllability() -> None:
    """rank M_oc = 6 (Sec. 4), at Table 1 values for both speeds of Table 2."""
    A, B = d.derived_linearisation()
    C = d.output_matrix()
    for v in (1, 5):
        sub = TABLE_1 | {d.pitch_rate: v / TABLE_1[d.R]}
        An, Bn = A.subs(sub), B.subs(sub)
        M = sp.Matrix.hstack(*[C * An**k * Bn for k in range(6)])
        assert M.rank() == 6


def test_critical_pitch_rate() -> None:
    """(18) is the divergence boundary with the point mass free; the disc alone has g/(3R)."""
    assert_same(d.derived_critical_pitch_rate(), pr.critical_pitch_rate())
    A_y, _ = d.reduced_lateral_system()
    assert_same(A_y[0, 2].subs(d.m0, 0), sp.Rational(4, 5) * d.g / d.R
                - sp.Rational(12, 5) * d.pitch_rate**2)


# --- (26), Table 2 ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["D_tilt", "D_r", "P_r", "P_eps", "P_theta"])
def test_gains_match_print(name: str) -> None:
    """(v) five of the six printed gains (26) are right."""
    assert_same(d.derived_gains()[name], pr.gains()[name])


def test_p_tilt_erratum_e2() -> None:
    """(v) printed P_tilt is wrong by exactly these terms; the corrected layout is right."""
    derived, printed = d.derived_gains()["P_tilt"], pr.gains()["P_tilt"]
    e2 = d.errata()[1]
    assert (e2.key, e2.equation) == ("E2", "(26)")
    assert_same(e2.corrected_expr, derived)
    ps, m, m0, g, R, L2 = d.pitch_rate, d.m, d.m0, d.g, d.R, d.Lam[1]
    den4 = 4 * m * g**2 + 48 * ps**2 * m * g * R + 32 * ps**2 * m0 * g * R
    wrong = (
        20 * L2 * ps**2 * ((3 * m + 2 * m0) * g * R**2 - (3 * m - 2 * m0) * g**2 * R)
        - 96 * ps**4 * (3 * m + 2 * m0) * g * R**2
        + 144 * ps**2 * m0 * g**2 * R
    )
    assert_same(printed - derived, -m / den4 * wrong)


@pytest.mark.parametrize("v", [1.0, 5.0])
def test_gains_reproduce_table_2(v: float) -> None:
    """Derived gains at all roots -8 1/s and Table 1 give Table 2 to its two decimals; the
    printed P_tilt does not."""
    sub = TABLE_1 | d.lambdas_from_roots([-8] * 6) | {d.pitch_rate: sp.nsimplify(v) / TABLE_1[d.R]}
    table = pr.TABLE_2[v]
    derived, printed = d.derived_gains(), pr.gains()
    for name in d.GAIN_NAMES:
        assert round(float(derived[name].subs(sub)), 2) == table[name], name
        hit = round(float(printed[name].subs(sub)), 2) == table[name]
        assert hit == (name != "P_tilt"), name
