"""Independent symbolic derivation (sympy) of the paper's equations, SI units.

Mechanical model (Sec. 2): thin disc (mass m, radius R, inertia m R^2/2 about the axle y2 and
m R^2/4 about a diameter) rolling without slipping and without drilling friction on flat
ground; point mass m0 at r_GA = [0 r 0]_F2 on the axle, pushed by the internal force u (and
-u on the disc); gravity g along -z0. Frames: F1 = yaw psi about z0, F2 = tilt about x1, the
disc pitches by phi about y2. Every vector is resolved in F2, which rotates with
Omega = [w1, w3 tan(tilt), w3]; the disc rotates with omega = [w1, w2, w3] (5), (10).

The dynamics follow from the Gibbs-Appell equations dS/d(dw_i) = Pi_i, with S the acceleration
energy written in the pseudo accelerations (dw1, dw2, dw3, dsigma_r) and Pi_i the coefficients
of the pseudo velocities in the power of the applied forces. Nothing here uses the printed
result; `analytic.printed` holds the transcription and `ERRATA` the differences found.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from analytic.symbolic import fixed_sympy_random, jacobian_at

# --- public symbols (others substitute into these) -------------------------------------------
m, R, m0, g = sp.symbols("m R m_0 g", positive=True)
"""Disc mass [kg], radius [m], point mass [kg], gravity [m/s^2]."""
u = sp.Symbol("u", real=True)
"""Internal force on the point mass along the axle [N]."""
w1, w2, w3, sigma_r = sp.symbols("omega_1 omega_2 omega_3 sigma_r", real=True)
"""Pseudo velocities (10) [rad/s, rad/s, rad/s, m/s]."""
tilt, r, psi, phi = sp.symbols("vartheta r psi varphi", real=True)
"""Tilt [rad], slider position [m], yaw [rad], pitch [rad]."""
x_G, y_G = sp.symbols("x_G y_G", real=True)
"""Disc centre in F0 [m]."""
s, eps, theta = sp.symbols("s varepsilon theta", real=True)
"""Path frame (15)-(16): arc length [m], lateral error [m], heading error psi - psi_des [rad]."""
kappa, psi_des = sp.symbols("kappa psi_des", real=True)
"""Path curvature [1/m] and desired yaw [rad] at the closest point D."""
pitch_rate = sp.Symbol("phidot_star", positive=True)
"""Steady straight-rolling pitch rate phi_dot_* [rad/s] of (17)."""
w2hat = sp.Symbol("hat_omega_2", real=True)
"""Deviation w2 - phi_dot_* [rad/s] of (17), (19)."""
dw1, dw2, dw3, dsigma_r = sp.symbols("domega_1 domega_2 domega_3 dsigma_r", real=True)
"""Pseudo accelerations, the unknowns of the Gibbs-Appell equations."""
lam = sp.symbols("lambda", complex=True)
"""Laplace variable of the characteristic polynomial (25)."""
Lam = sp.symbols("Lambda_1:7", real=True)
"""Elementary symmetric polynomials Lambda_1..Lambda_6 of the closed-loop roots (27)."""
K_SYMBOLS = sp.symbols("D_vartheta D_r P_vartheta P_r P_varepsilon P_theta", real=True)
"""Gains K = [D_tilt, D_r, P_tilt, P_r, P_eps, P_theta] of (24)."""
GAIN_NAMES = ("D_tilt", "D_r", "P_tilt", "P_r", "P_eps", "P_theta")
"""Keys of the gain dictionaries, in the order of (24)."""

PSEUDO_VELOCITIES = (w1, w2, w3, sigma_r)
PSEUDO_ACCELERATIONS = (dw1, dw2, dw3, dsigma_r)
LINEAR_STATE = (w1, w2hat, w3, sigma_r, tilt, r, phi, s, eps, theta)
"""State x of (19), in order."""
OUTPUTS = (w1, sigma_r, tilt, r, eps, theta)
"""Outputs y of (22), in order."""


def _vec(*c: sp.Expr) -> sp.Matrix:
    return sp.Matrix(c)


def _rates() -> dict[sp.Symbol, sp.Expr]:
    """Time derivatives of the configuration variables the F2 components depend on, (10)."""
    return {tilt: w1, r: R * w1 + sigma_r}


def _accel(v: sp.Matrix, omega_frame: sp.Matrix) -> sp.Matrix:
    """Absolute time derivative of a vector with F2 components v(w, sigma_r, tilt, r)."""
    rel = sum(
        (v.diff(q) * dq for q, dq in zip(PSEUDO_VELOCITIES, PSEUDO_ACCELERATIONS, strict=True)),
        sp.zeros(3, 1),
    )
    rel += sum((v.diff(q) * dq for q, dq in _rates().items()), sp.zeros(3, 1))
    return rel + omega_frame.cross(v)


@dataclass(frozen=True)
class Kinematics:
    """Velocities in F2 that the derivation builds on (5), (8), (10)."""

    omega: sp.Matrix  # disc angular velocity
    frame: sp.Matrix  # angular velocity Omega of F2
    v_G: sp.Matrix  # disc centre, from rolling (2)-(3)
    v_A: sp.Matrix  # point mass
    z0: sp.Matrix  # vertical unit vector
    y2: sp.Matrix  # axle


@cache
def kinematics_f2() -> Kinematics:
    """omega, Omega, v_G = -omega x r_GP (rolling (2)-(3)), v_A = v_G + d/dt(r y2), z0 in F2."""
    omega = _vec(w1, w2, w3)
    frame = _vec(w1, w3 * sp.tan(tilt), w3)
    r_GP = _vec(0, 0, -R)
    v_G = -omega.cross(r_GP)
    y2 = _vec(0, 1, 0)
    r_dot = _rates()[r]
    v_A = v_G + r_dot * y2 + frame.cross(r * y2)
    z0 = _vec(0, sp.sin(tilt), sp.cos(tilt))  # z0 = sin(tilt) y2 + cos(tilt) z2
    return Kinematics(omega, frame, v_G, v_A, z0, y2)


@cache
def acceleration_energy() -> sp.Expr:
    """Gibbs-Appell acceleration energy S (terms free of pseudo accelerations may be kept).

    S = m a_G^2/2 + alpha.I alpha/2 + alpha.(omega x I omega) + m0 a_A^2/2, where alpha is the
    disc's absolute angular acceleration; I = diag(mR^2/4, mR^2/2, mR^2/4) is constant in F2.
    """
    k = kinematics_f2()
    inertia = sp.diag(m * R**2 / 4, m * R**2 / 2, m * R**2 / 4)
    a_G = _accel(k.v_G, k.frame)
    a_A = _accel(k.v_A, k.frame)
    alpha = _accel(k.omega, k.frame)
    return (
        m * a_G.dot(a_G) / 2
        + alpha.dot(inertia * alpha) / 2
        + alpha.dot(k.omega.cross(inertia * k.omega))
        + m0 * a_A.dot(a_A) / 2
    )


@cache
def generalized_forces() -> tuple[sp.Expr, ...]:
    """Pi_i = d(power)/d(pseudo velocity i) for gravity and the internal force +-u.

    The reaction -u on the disc acts along the axle through G, so it has no moment about G.
    """
    k = kinematics_f2()
    power = (
        (-m * g * k.z0).dot(k.v_G)
        + (-m0 * g * k.z0 + u * k.y2).dot(k.v_A)
        + (-u * k.y2).dot(k.v_G)
    )
    power = sp.expand(power)
    return tuple(sp.simplify(power.diff(q)) for q in PSEUDO_VELOCITIES)


@cache
def derived_pseudo_accelerations() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """(dw1, dw2, dw3, dsigma_r) of (11) from the Gibbs-Appell equations dS/d(dw_i) = Pi_i."""
    S = sp.expand(acceleration_energy())
    eqs = [sp.Eq(S.diff(a), f) for a, f in zip(PSEUDO_ACCELERATIONS, generalized_forces(),
                                                strict=True)]
    sol = sp.solve(eqs, PSEUDO_ACCELERATIONS, dict=True)[0]
    # factor alone: it writes each rational function of the symbols and sin, cos, tan(tilt) in
    # one form; a `simplify` before it (three times factor's cost) left that form unchanged.
    with fixed_sympy_random():
        return tuple(sp.factor(sol[a]) for a in PSEUDO_ACCELERATIONS)


@cache
def derived_kinematics() -> tuple[sp.Expr, ...]:
    """(tilt_dot, r_dot, psi_dot, phi_dot, x_G_dot, y_G_dot, z_G_dot): the kinematic lines of
    (11) with (6)-(7), inverting (10) and rotating v_G from F2 to F0."""
    k = kinematics_f2()
    psi_dot = w3 / sp.cos(tilt)
    phi_dot = w2 - psi_dot * sp.sin(tilt)
    v0 = _f2_to_f0() * k.v_G
    return (w1, _rates()[r], psi_dot, phi_dot, *(sp.simplify(c) for c in v0))


def _f2_to_f0() -> sp.Matrix:
    """Rotation matrix taking F2 components to F0 components (yaw psi, then tilt about x1)."""
    cp, sn = sp.cos(psi), sp.sin(psi)
    ct, st = sp.cos(tilt), sp.sin(tilt)
    rz = sp.Matrix([[cp, -sn, 0], [sn, cp, 0], [0, 0, 1]])
    rx = sp.Matrix([[1, 0, 0], [0, ct, -st], [0, st, ct]])
    return rz * rx


@cache
def derived_contact_point() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """r_P' = r_G + r_GP in F0 (12), with z_G = R cos(tilt) from (7)."""
    r_G = _vec(x_G, y_G, R * sp.cos(tilt))
    p = r_G + _f2_to_f0() * _vec(0, 0, -R)
    return tuple(sp.simplify(c) for c in p)


@cache
def derived_pole_velocity() -> tuple[sp.Expr, sp.Expr]:
    """(x_P'_dot, y_P'_dot) of (14): time derivative of (12) along (6), (10)."""
    kin = derived_kinematics()
    rates = {tilt: kin[0], psi: kin[2], x_G: kin[4], y_G: kin[5]}
    p = derived_contact_point()
    out = [sum(c.diff(q) * dq for q, dq in rates.items()) for c in p[:2]]
    return tuple(sp.simplify(c) for c in out)


POLE_VX, POLE_VY, PSI_DOT = sp.symbols("xdot_Pprime ydot_Pprime psidot", real=True)
"""Stand-ins for x_P'_dot, y_P'_dot and psi_dot in `derived_path_transformation`."""


@cache
def derived_path_transformation() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(s_dot, eps_dot, theta_dot) of (15) in terms of POLE_VX, POLE_VY, PSI_DOT.

    P' = D(s) + eps n(s) with tangent t = (cos psi_des, sin psi_des), normal n = (-sin, cos),
    dt/ds = kappa n, dn/ds = -kappa t. Differentiating, v_P' = s_dot (1 - kappa eps) t +
    eps_dot n; theta = psi - psi_des(s) gives theta_dot = psi_dot - kappa s_dot.
    """
    sd, ed = sp.symbols("sdot epsdot", real=True)
    t = _vec(sp.cos(psi_des), sp.sin(psi_des))
    n = _vec(-sp.sin(psi_des), sp.cos(psi_des))
    v = sd * (1 - kappa * eps) * t + ed * n
    sol = sp.solve(list(v - _vec(POLE_VX, POLE_VY)), [sd, ed], dict=True)[0]
    s_dot, e_dot = sp.simplify(sol[sd]), sp.simplify(sol[ed])
    return s_dot, e_dot, PSI_DOT - kappa * s_dot


@cache
def derived_path_frame_rates() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(s_dot, eps_dot, theta_dot) of (16): (14) substituted into (15), psi = theta + psi_des."""
    vx, vy = derived_pole_velocity()
    subs = {POLE_VX: vx, POLE_VY: vy, PSI_DOT: derived_kinematics()[2]}
    out = [e.subs(subs).subs(psi, theta + psi_des) for e in derived_path_transformation()]
    return tuple(sp.simplify(sp.expand_trig(e)) for e in out)


@cache
def derived_nonlinear_path_system() -> tuple[sp.Expr, ...]:
    """Right-hand side for the state (19) with w2 = phi_dot_* + w2hat: (11) dynamics, the
    tilt/r/phi kinematics and (16)."""
    dyn = derived_pseudo_accelerations()
    kin = derived_kinematics()
    path = derived_path_frame_rates()
    rhs = (dyn[0], dyn[1], dyn[2], dyn[3], kin[0], kin[1], kin[3], *path)
    return tuple(e.subs(w2, pitch_rate + w2hat) for e in rhs)


@cache
def derived_linearisation() -> tuple[sp.Matrix, sp.Matrix]:
    """(A, B) of (20)-(21): Jacobians of the path-frame system at straight rolling, kappa = 0.

    The constant drifts phi_dot = s_dot/R = phi_dot_* of (17) are the equilibrium motion and do
    not enter A.
    """
    f = sp.Matrix(derived_nonlinear_path_system()).subs(kappa, 0)
    at = {x: 0 for x in LINEAR_STATE} | {u: 0}
    A = jacobian_at(f, LINEAR_STATE, at).applyfunc(sp.simplify)
    B = jacobian_at(f, (u,), at).applyfunc(sp.simplify)
    return A, B


def output_matrix() -> sp.Matrix:
    """C of (22): y = C x selects w1, sigma_r, tilt, r, eps, theta."""
    C = sp.zeros(len(OUTPUTS), len(LINEAR_STATE))
    for i, y in enumerate(OUTPUTS):
        C[i, LINEAR_STATE.index(y)] = 1
    return C


def conserved_row() -> sp.Matrix:
    """Left null vector l of A with l B = 0: c = w3 + 2 phi_dot_* tilt is constant in (17)."""
    row = sp.zeros(1, len(LINEAR_STATE))
    row[LINEAR_STATE.index(w3)] = 1
    row[LINEAR_STATE.index(tilt)] = 2 * pitch_rate
    return row


@cache
def reduced_lateral_system() -> tuple[sp.Matrix, sp.Matrix]:
    """(A_y, B_y): the linear dynamics of y (22) on the invariant plane c = 0 (w3 = -2 phi_* tilt).

    On that plane u = -K y is full-state feedback, so det(lam I - (A_y - B_y K)) is the part of
    (25) the gains can place; the remaining closed-loop roots of the 10x10 (25) are the fixed
    zero of c and the triple zero of (w2hat, phi, s).
    """
    A, B = derived_linearisation()
    idx = [LINEAR_STATE.index(y) for y in OUTPUTS]
    elim = {w3: -2 * pitch_rate * tilt}
    rows = []
    for i in idx:
        expr = sp.Add(*(A[i, j] * LINEAR_STATE[j] for j in range(len(LINEAR_STATE))))
        rows.append(sp.expand(expr.subs(elim)))
    A_y = sp.Matrix([[row.coeff(y) for y in OUTPUTS] for row in rows])
    B_y = B.extract(idx, [0])
    return A_y, B_y


def target_polynomial() -> sp.Expr:
    """prod(lam - lam_i) for six roots, written with Lambda_k of (27)."""
    return sp.expand(sum((-1) ** k * (Lam[k - 1] if k else 1) * lam ** (6 - k) for k in range(7)))


@cache
def derived_gains() -> dict[str, sp.Expr]:
    """K of (26), keyed by `GAIN_NAMES`: det(lam I - (A_y - B_y K)) = prod(lam - lam_i) matched
    coefficient by coefficient (25), (27). The coefficients are affine in K: a 6x6 linear solve.
    """
    A_y, B_y = reduced_lateral_system()
    K = sp.Matrix([K_SYMBOLS])
    cl = sp.Poly((lam * sp.eye(6) - (A_y - B_y * K)).det(method="berkowitz"), lam)
    tgt = sp.Poly(target_polynomial(), lam)
    eqs = [sp.expand(a - b) for a, b in zip(cl.all_coeffs(), tgt.all_coeffs(), strict=True)]
    sol = sp.solve(eqs[1:], K_SYMBOLS, dict=True)[0]
    # The gains are rational in the symbols, and factor writes a rational function in one form
    # whatever form it is given: a `simplify` before it could not change the result.
    with fixed_sympy_random():
        return {n: sp.factor(sol[k]) for n, k in zip(GAIN_NAMES, K_SYMBOLS, strict=True)}


def lambdas_from_roots(roots: list[complex] | tuple[float, ...]) -> dict[sp.Symbol, sp.Expr]:
    """{Lambda_k: e_k(roots)} of (27), the plain elementary symmetric sums (exact rationals)."""
    x = sp.Dummy("x")
    coeffs = sp.Poly(sp.prod([x - sp.nsimplify(q) for q in roots]), x).all_coeffs()
    return {Lam[k - 1]: (-1) ** k * coeffs[k] for k in range(1, 7)}


@cache
def derived_critical_pitch_rate() -> sp.Expr:
    """phi_dot_crit of (18) for u = 0: where a real open-loop root of the (w1, sigma_r, tilt, r)
    block of `reduced_lateral_system` crosses zero, i.e. where its determinant vanishes."""
    A_y, _ = reduced_lateral_system()
    roots = sp.solve(sp.factor(A_y.extract([0, 1, 2, 3], [0, 1, 2, 3]).det()), pitch_rate)
    (crit,) = [q for q in roots if q.is_positive]
    return crit


def equivalent(a: sp.Expr, b: sp.Expr) -> bool:
    """True if a - b is identically zero (tan -> sin/cos, cancel, then trigsimp if needed).

    cancel writes a rational function as p/q in lowest terms, so with no sin or cos left a
    nonzero p is a proof that a != b; only trigonometric identities need the trigsimp.
    """
    d = sp.sympify(a - b).replace(sp.tan, lambda z: sp.sin(z) / sp.cos(z))
    d = sp.cancel(sp.together(d))
    if d == 0:
        return True
    return bool(d.has(sp.sin, sp.cos) and sp.simplify(sp.trigsimp(d)) == 0)


# --- errata: printed vs derived ----------------------------------------------------------------


def corrected_p_tilt() -> sp.Expr:
    """P_tilt of (26) in the printed layout with the four wrong terms corrected (erratum E2)."""
    L1, L2, L3, L4, L5, L6 = Lam
    ps = pitch_rate
    den4 = 4 * m * g**2 + 48 * ps**2 * m * g * R + 32 * ps**2 * m0 * g * R
    return -m / den4 * (
        L6 * (25 * m * R**3 + 20 * R**3 * m0)
        + L4 * (25 * m * g * R**2 + 20 * m0 * g * R**2)
        + 20 * L2 * ((m + m0) * g**2 * R - ps**2 * (3 * m + 2 * m0) * g * R**2)
        + 48 * ps**4 * (3 * m + 2 * m0) * g * R**2
        - 24 * ps**2 * (4 * m + 3 * m0) * g**2 * R
        + (16 * m + 20 * m0) * g**3
    )


@dataclass(frozen=True)
class Erratum:
    """One difference between the printed paper and the derivation."""

    key: str
    equation: str
    name: str
    printed: str
    corrected: str
    corrected_expr: sp.Expr | sp.Tuple


@cache
def errata() -> tuple[Erratum, ...]:
    """The errata found; each is pinned by a test in tests/test_derivation.py."""
    t = sp.Symbol("t", real=True)
    rhs = derived_pseudo_accelerations()
    lhs = [sp.Derivative(sp.Function(f"omega_{i}")(t), t) for i in (1, 2, 3)]
    return (
        Erratum(
            "E1",
            "(11)",
            "double dots on the pseudo accelerations",
            "ddot(omega)_1 = ..., ddot(omega)_2 = ..., ddot(omega)_3 = ...",
            "dot(omega)_i = ... (first derivatives; the right-hand sides are correct as printed)",
            sp.Tuple(*(sp.Eq(a, b) for a, b in zip(lhs, rhs[:3], strict=True))),
        ),
        Erratum(
            "E2",
            "(26)",
            "P_vartheta: four wrong terms in the bracket",
            "20 L2 ((m+m0) g^2 R - phi*^2 (3m - 2m0) g^2 R) - 48 phi*^4 (3m+2m0) g R^2"
            " - 24 phi*^2 (4m - 3m0) g^2 R",
            "20 L2 ((m+m0) g^2 R - phi*^2 (3m + 2m0) g R^2) + 48 phi*^4 (3m+2m0) g R^2"
            " - 24 phi*^2 (4m + 3m0) g^2 R  (Table 2 values follow the corrected form)",
            corrected_p_tilt(),
        ),
    )


NOTES: tuple[str, ...] = (
    "(17)/(20): the phi and s lines of (17) carry the constant drifts phi*, R phi*, which (20) "
    "drops; in x of (19) phi and s are deviations from the steady motion.",
    "(25): the 10x10 closed loop has det = lam^4 prod(lam - lam_i): c = w3 + 2 phi* tilt is "
    "conserved for any K (zero root), and (w2hat, phi, s) give a triple zero root; only the six "
    "roots on the plane c = 0 are placed by (26).",
    "(18): phi_crit = sqrt(g/(2R)) is the divergence boundary of the uncontrolled linear model "
    "with the point mass free (u = 0); the classic thin-disc value sqrt(g/(3R)) applies to the "
    "disc alone.",
)
"""Remarks that are not errors but matter for reading the equations."""


def __getattr__(name: str) -> object:
    """Lazy module attribute ERRATA (building it runs the derivation, about 0.6 s)."""
    if name == "ERRATA":
        return list(errata())
    raise AttributeError(name)
