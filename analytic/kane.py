"""A second, independent derivation of the equations of motion by Kane's method, SI units.

`sympy.physics.mechanics.KanesMethod` builds the equations from the bodies alone: a thin disc
(mass m, radius R, inertia m R^2/4, m R^2/2, m R^2/4 about x2, y2, z2) oriented by yaw psi
about z0, tilt about x1 and pitch phi about y2; its centre G at (x_G, y_G, R cos(tilt)) (the
geometric constraint (7)); the point mass m0 at A = G + r y2 (8); gravity g along -z0 on both;
the internal force u on A along y2 and -u on the disc at G. sympy differentiates the positions
and orientations itself. Nothing is taken from `analytic.derivation` (Gibbs-Appell) or
`analytic.equations` (the code of (11)) except the names of the plain symbols the results are
written in, so that the two can be compared.

Generalised speeds: the paper's pseudo velocities (10) w1, w2, w3, sigma_r are the independent
speeds (kinematic differential equations tilt_dot = w1, phi_dot + psi_dot sin(tilt) = w2,
psi_dot cos(tilt) = w3, r_dot - R tilt_dot = sigma_r), and v_x = x_G_dot, v_y = y_G_dot are
dependent speeds bound by the rolling constraints: the velocity of the disc's material point at
the contact, v_P = v_G + omega x r_GP (3), has zero horizontal components (2). Kane's method
then gives M(q) [u_dot; v_dot] = f(q, u) with the two differentiated constraints as its last
rows; eliminating the dependent accelerations leaves the 4x4 `KaneEquations.mass_matrix` and
`KaneEquations.forcing` over (dw1, dw2, dw3, dsigma_r), the pseudo accelerations of (11).

The locked slider (`kane_equations(locked=True)`) is its own Kane model: the point mass is a
particle at G, there is no r and no u, and the speeds are w1, w2, w3.

`kane_linearisation` linearises about straight rolling along x0 at the pitch rate
phi_dot_* (17) in the state of (19); the path-frame coordinates (s, eps, theta) of a straight
path along x0 are the contact point P' = G - R z2 (x and y in F0, differentiated by sympy) and
psi. `kane_critical_pitch_rate` finds where the tilt block of that A gains a second zero root.

All results are cached (`functools.cache`); `build_seconds` reports what they cost.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, wraps
from types import SimpleNamespace
from typing import Any, Protocol, TypeVar

import mpmath
import numpy as np
import sympy as sp
from sympy.physics import mechanics as me

from analytic import derivation as d
from analytic.linear import stability_boundary
from analytic.params import TABLE_1, Parameters
from analytic.symbolic import jacobian_at

PARAMETER_SYMBOLS = (d.m, d.R, d.m0, d.g)
"""(m, R, m0, g): disc mass [kg], radius [m], point mass [kg], gravity [m/s^2]."""
FREE_SPEEDS = (d.w1, d.w2, d.w3, d.sigma_r)
LOCKED_SPEEDS = (d.w1, d.w2, d.w3)
LOCKED_LINEAR_STATE = (d.w1, d.w2hat, d.w3, d.tilt, d.phi, d.s, d.eps, d.theta)
"""State of the locked linear model: (19) without sigma_r and r."""
FREE_TILT_BLOCK = (d.w1, d.w3, d.sigma_r, d.tilt, d.r)
LOCKED_TILT_BLOCK = (d.w1, d.w3, d.tilt)
"""The u = 0 tilt dynamics of straight rolling; the other states only integrate them."""

_SECONDS: dict[str, float] = {}


T = TypeVar("T")
T_co = TypeVar("T_co", covariant=True)


class _PerModel(Protocol[T_co]):
    """A cached Kane result of one model: ``locked`` False for the free slider, True locked."""

    def __call__(self, locked: bool = False) -> T_co: ...


def _cache_per_model(build: Callable[[bool], T]) -> _PerModel[T]:
    """`functools.cache` keyed on the model alone (``locked``), however it is passed.

    A plain cache keys ``f()``, ``f(False)`` and ``f(locked=False)`` apart, and the audit's
    callers use all three, so the free model's linearisation was built twice.
    """
    cached = cache(build)

    @wraps(build)
    def per_model(locked: bool = False) -> T:
        return cached(bool(locked))

    return per_model


@dataclass(frozen=True)
class KaneEquations:
    """Kane's equations M(q) a = f(q, speeds, u) over the independent speeds, in plain symbols.

    Attributes:
        speeds: the independent generalised speeds (w1, w2, w3[, sigma_r]) (10).
        mass_matrix: M, symmetric positive definite, dependent accelerations eliminated.
        forcing: f; a = M^-1 f are the pseudo accelerations (dw1, dw2, dw3[, dsigma_r]).
        rates: time derivatives of the coordinates (tilt, [r,] psi, phi, x_G, y_G) in the speeds.
        contact_rates: (x_P'_dot, y_P'_dot) of the contact point P' = G - R z2 in F0.
        locked: True for the slider locked at r = 0.
    """

    speeds: tuple[sp.Symbol, ...]
    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    rates: dict[sp.Symbol, sp.Expr]
    contact_rates: tuple[sp.Expr, sp.Expr]
    locked: bool


@_cache_per_model
def kane_equations(locked: bool = False) -> KaneEquations:
    """Build the unicycle's equations with `KanesMethod` (about 0.4 s; cached)."""
    t0 = time.perf_counter()
    m, R, m0, g, u = d.m, d.R, d.m0, d.g, d.u
    ds = me.dynamicsymbols
    x_G, y_G, psi, tilt, phi = ds("x_G y_G psi vartheta varphi")
    w1, w2, w3, v_x, v_y = ds("omega_1 omega_2 omega_3 v_x v_y")
    r, sigma_r = ds("r sigma_r")

    ground = me.ReferenceFrame("F0")
    yawed = ground.orientnew("F1", "Axis", (psi, ground.z))
    axle = yawed.orientnew("F2", "Axis", (tilt, yawed.x))
    disc_frame = axle.orientnew("D", "Axis", (phi, axle.y))
    origin = me.Point("O")
    origin.set_vel(ground, 0)
    centre = origin.locatenew("G", x_G * ground.x + y_G * ground.y + R * sp.cos(tilt) * ground.z)
    centre.set_vel(ground, centre.pos_from(origin).dt(ground))
    contact = centre.locatenew("P", -R * axle.z)  # the disc's material point at the contact
    contact.v2pt_theory(centre, ground, disc_frame)

    kd = [
        tilt.diff() - w1,
        phi.diff() + psi.diff() * sp.sin(tilt) - w2,
        psi.diff() * sp.cos(tilt) - w3,
        x_G.diff() - v_x,
        y_G.diff() - v_y,
    ]
    coords = [x_G, y_G, psi, tilt, phi]
    speeds = [w1, w2, w3]
    disc = me.RigidBody(
        "disc",
        centre,
        disc_frame,
        m,
        (me.inertia(axle, m * R**2 / 4, m * R**2 / 2, m * R**2 / 4), centre),
    )
    loads: list[tuple[me.Point, me.Vector]] = [(centre, -m * g * ground.z)]
    if locked:
        mass = me.Particle("point_mass", centre, m0)
        loads.append((centre, -m0 * g * ground.z))
    else:
        kd.append(r.diff() - R * tilt.diff() - sigma_r)
        coords.append(r)
        speeds.append(sigma_r)
        slider = centre.locatenew("A", r * axle.y)
        slider.set_vel(ground, slider.pos_from(origin).dt(ground))
        mass = me.Particle("point_mass", slider, m0)
        loads += [(slider, -m0 * g * ground.z + u * axle.y), (centre, -u * axle.y)]

    qdot = sp.solve(kd, [q.diff() for q in coords], dict=True)[0]
    rolling = [me.msubs(contact.vel(ground).dot(e), qdot) for e in (ground.x, ground.y)]
    kane = me.KanesMethod(
        ground,
        q_ind=coords,
        u_ind=speeds,
        kd_eqs=kd,
        u_dependent=[v_x, v_y],
        velocity_constraints=rolling,
    )
    kane.kanes_equations([disc, mass], loads)
    n = len(speeds)
    full_m, full_f = kane.mass_matrix, kane.forcing
    # The last two rows are the differentiated constraints, a_dep = f_dep - M_dep,ind a_ind,
    # with an identity block on the dependent accelerations.
    if full_m[n:, n:] != sp.eye(2):
        raise AssertionError("unexpected layout of KanesMethod's constraint rows")
    mass_matrix = full_m[:n, :n] - full_m[:n, n:] * full_m[n:, :n]
    forcing = full_f[:n, :] - full_m[:n, n:] * full_f[n:, :]

    dependent = sp.solve(rolling, [v_x, v_y], dict=True)[0]
    plain = {w1: d.w1, w2: d.w2, w3: d.w3, tilt: d.tilt, psi: d.psi, phi: d.phi}
    plain |= {x_G: d.x_G, y_G: d.y_G, r: d.r, sigma_r: d.sigma_r}

    def to_plain(e: sp.Expr | sp.Matrix) -> sp.Expr | sp.Matrix:
        return me.msubs(me.msubs(e, dependent), plain)

    rates = {plain[q]: to_plain(qdot[q.diff()]) for q in coords}
    p_prime = centre.pos_from(origin) - R * axle.z  # P' is fixed in F2, not in the disc
    contact_rates = tuple(
        to_plain(me.msubs(p_prime.dot(e).diff(me.dynamicsymbols._t), qdot))
        for e in (ground.x, ground.y)
    )
    eqs = KaneEquations(
        speeds=FREE_SPEEDS if not locked else LOCKED_SPEEDS,
        mass_matrix=to_plain(mass_matrix).applyfunc(_factored_mass_entry),
        forcing=to_plain(forcing),
        rates=rates,
        contact_rates=contact_rates,
        locked=locked,
    )
    leftover = (eqs.mass_matrix.free_symbols | eqs.forcing.free_symbols) - _plain_symbols()
    if leftover:
        raise AssertionError(f"Kane's equations still hold {leftover}")
    _SECONDS[f"kane_equations(locked={locked})"] = time.perf_counter() - t0
    return eqs


def _plain_symbols() -> set[sp.Symbol]:
    return {*PARAMETER_SYMBOLS, d.u, *FREE_SPEEDS, d.tilt, d.r, d.psi, d.phi, d.x_G, d.y_G}


def build_seconds() -> dict[str, float]:
    """Wall-clock seconds each cached Kane result took to build in this process."""
    return dict(_SECONDS)


# --- (11): Kane against a given set of pseudo accelerations ---------------------------------

_SIN_T, _COS_T, _SIN_P, _COS_P = sp.symbols("S_vartheta C_vartheta S_psi C_psi", real=True)
_TRIG_SYMBOLS = {
    sp.sin(d.tilt): _SIN_T,
    sp.cos(d.tilt): _COS_T,
    sp.sin(d.psi): _SIN_P,
    sp.cos(d.psi): _COS_P,
}


def _in_sin_cos_symbols(expr: sp.Expr) -> sp.Expr:
    """``expr`` with tan -> sin/cos and sin, cos of tilt and yaw as the symbols S, C."""
    e = sp.sympify(expr).replace(sp.tan, lambda z: sp.sin(z) / sp.cos(z))
    return e.subs(_TRIG_SYMBOLS)


def _pythagorean_remainder(poly: sp.Expr) -> sp.Expr:
    """The expanded polynomial ``poly`` in S, C (and other symbols) reduced modulo
    S^2 + C^2 - 1 for tilt and yaw: a Groebner basis (the leading monomials, the two S^2, are
    coprime), so the remainder is zero exactly when ``poly`` vanishes identically, and it is
    of degree at most 1 in each S."""
    num = sp.expand(poly)
    if num == 0:
        return num
    gens = [_SIN_T, _SIN_P, _COS_T, _COS_P]
    others = sorted(num.free_symbols - set(gens), key=str)
    _, rem = sp.reduced(
        num, [_SIN_T**2 + _COS_T**2 - 1, _SIN_P**2 + _COS_P**2 - 1], *gens, *others, order="lex"
    )
    return rem


def vanishes_identically(expr: sp.Expr) -> bool:
    """True if ``expr`` is identically zero as a function of its symbols.

    tan -> sin/cos; sin, cos of tilt and yaw become symbols S, C; the numerator over a common
    denominator is expanded and reduced modulo S^2 + C^2 - 1 (`_pythagorean_remainder`), so a
    zero remainder is a proof. Much faster than `sp.simplify` on these expressions (about
    0.3 s per line of (11)).
    """
    e = _in_sin_cos_symbols(expr)
    if e.has(sp.sin, sp.cos, sp.tan):
        raise ValueError(f"trigonometric functions of other arguments remain in {e}")
    return bool(_pythagorean_remainder(sp.fraction(sp.together(e))[0]) == 0)


def _factored_mass_entry(expr: sp.Expr) -> sp.Expr:
    """``factor(trigsimp(expr))`` for an entry of Kane's mass matrix, at a tenth of its cost.

    The entries depend on the parameters and r alone (the inertia of (11) in F2), but sympy
    writes them with sin and cos of tilt and yaw that cancel by S^2 + C^2 = 1. Numerator and
    denominator reduced modulo those (`_pythagorean_remainder`) are then free of S and C, a
    rational function of the other symbols, which factor writes in one form: the form
    trigsimp's trig-free result factors to. An entry that keeps S or C after the reduction
    goes the trigsimp way.
    """
    e = _in_sin_cos_symbols(expr)
    if not e.has(sp.sin, sp.cos, sp.tan):
        num, den = (_pythagorean_remainder(p) for p in sp.fraction(sp.together(e)))
        if not (num.free_symbols | den.free_symbols) & set(_TRIG_SYMBOLS.values()):
            return sp.factor(num / den)
    return sp.factor(sp.trigsimp(expr))


def residual_lines(accelerations: tuple[sp.Expr, ...], locked: bool = False) -> sp.Matrix:
    """M a - f of Kane's equations for the candidate pseudo accelerations ``a``.

    Zero line by line (`vanishes_identically`) means ``a`` solves Kane's equations; M is
    positive definite, so then ``a`` is Kane's M^-1 f.
    """
    eqs = kane_equations(locked)
    return eqs.mass_matrix * sp.Matrix(accelerations) - eqs.forcing


def numeric_pseudo_accelerations(
    locked: bool = False,
) -> Callable[..., np.ndarray]:
    """f(m, R, m0, g, u, w1, w2, w3, sigma_r, tilt, r, psi) -> M^-1 f as a numpy array.

    Solves M a = f numerically (no symbolic inverse), for spot checks at random states.
    """
    eqs = kane_equations(locked)
    args = (*PARAMETER_SYMBOLS, d.u, *FREE_SPEEDS, d.tilt, d.r, d.psi)
    fm = sp.lambdify(args, eqs.mass_matrix, "numpy")
    ff = sp.lambdify(args, eqs.forcing, "numpy")

    def accelerations(*values: float) -> np.ndarray:
        return np.linalg.solve(np.array(fm(*values), float), np.array(ff(*values), float))[:, 0]

    return accelerations


# --- (17)-(21): linearisation about straight rolling ----------------------------------------


@_cache_per_model
def kane_linearisation(locked: bool = False) -> tuple[sp.Matrix, sp.Matrix]:
    """(A, B) about straight rolling along x0 at the pitch rate phi_dot_* (symbol
    `analytic.derivation.pitch_rate`), in the state of (19) (`analytic.derivation.LINEAR_STATE`;
    locked: `LOCKED_LINEAR_STATE`, and B is empty).

    The operating point is w2 = phi_dot_*, every other state 0, u = 0; there Kane's forcing
    vanishes (checked), so the dynamic rows of A are M^-1 df/dx at that point. s, eps, theta
    are x_P', y_P', psi of the contact point (straight path along x0, so psi_des = 0).
    """
    t0 = time.perf_counter()
    eqs = kane_equations(locked)
    state = LOCKED_LINEAR_STATE if locked else d.LINEAR_STATE
    # (19): w2 = phi_dot_* + w2hat; along the straight path s = x_P', eps = y_P', theta = psi.
    shift = {d.w2: d.pitch_rate + d.w2hat, d.psi: d.theta}
    at = {x: 0 for x in state} | {d.u: 0}
    forcing = eqs.forcing.subs(shift)
    if forcing.subs(at).applyfunc(sp.simplify) != sp.zeros(*forcing.shape):
        raise AssertionError("straight rolling is not a steady motion of Kane's equations")
    m_inv = eqs.mass_matrix.subs(shift).subs(at).inv()
    dyn_a = m_inv * jacobian_at(forcing, state, at)
    dyn_b = m_inv * jacobian_at(forcing, (d.u,), at)
    rates = eqs.rates
    kin = {
        d.tilt: rates[d.tilt],
        d.r: rates.get(d.r, sp.Integer(0)),
        d.phi: rates[d.phi],
        d.s: eqs.contact_rates[0],
        d.eps: eqs.contact_rates[1],
        d.theta: rates[d.psi],
    }
    n = len(state)
    a = sp.zeros(n, n)
    b = sp.zeros(n, 1)
    dyn_rows = [d.w1, d.w2hat, d.w3] + ([] if locked else [d.sigma_r])
    for k, x in enumerate(dyn_rows):
        a[state.index(x), :] = dyn_a[k, :]
        b[state.index(x), 0] = dyn_b[k, 0]
    for x in state:
        if x in kin:
            row = jacobian_at(sp.Matrix([kin[x]]).subs(shift), state, at)
            a[state.index(x), :] = row
    out = a.applyfunc(sp.simplify), b.applyfunc(sp.simplify)
    _SECONDS[f"kane_linearisation(locked={locked})"] = time.perf_counter() - t0
    return out


def tilt_block(locked: bool = False) -> sp.Matrix:
    """The rows and columns of Kane's A on the tilt dynamics (`FREE_TILT_BLOCK` or
    `LOCKED_TILT_BLOCK`), with u = 0."""
    a, _ = kane_linearisation(locked)
    state = LOCKED_LINEAR_STATE if locked else d.LINEAR_STATE
    idx = [state.index(x) for x in (LOCKED_TILT_BLOCK if locked else FREE_TILT_BLOCK)]
    return a.extract(idx, idx)


@_cache_per_model
def tilt_characteristic_polynomial(locked: bool = False) -> sp.Poly:
    """det(lam I - A_tilt) of Kane's tilt block, a polynomial in lam (`analytic.derivation.lam`)."""
    blk = tilt_block(locked)
    return sp.Poly(sp.expand((d.lam * sp.eye(blk.rows) - blk).det(method="berkowitz")), d.lam)


@_cache_per_model
def kane_critical_pitch_rate(locked: bool = False) -> sp.Expr:
    """phi_dot_crit from Kane's linearisation: the positive phi_dot_* at which the tilt block's
    characteristic polynomial gains a second zero root (its lam^1 coefficient vanishes; the
    lam^0 one is identically 0, the conserved w3 + 2 phi_dot_* tilt)."""
    coeffs = tilt_characteristic_polynomial(locked).all_coeffs()
    if sp.simplify(coeffs[-1]) != 0:
        raise AssertionError("the tilt block has no structural zero root")
    roots = sp.solve(sp.factor(coeffs[-2]), d.pitch_rate)
    (crit,) = [q for q in roots if q.is_positive]
    return sp.simplify(crit)


def _values(p: Parameters) -> dict[sp.Symbol, float]:
    return dict(zip(PARAMETER_SYMBOLS, (p.disc_mass, p.radius, p.point_mass, p.gravity),
                    strict=True))


def exact_parameters(p: Parameters) -> dict[sp.Symbol, sp.Rational]:
    """The parameters as exact rationals of their decimal repr (Table 1: 10, 3/10, 5, 981/100)."""
    return {s: sp.Rational(repr(v)) for s, v in _values(p).items()}


def kane_critical_speed(p: Parameters = TABLE_1, locked: bool = False) -> float:
    """v_crit = R phi_dot_crit [m/s] from `kane_critical_pitch_rate`."""
    return float((d.R * kane_critical_pitch_rate(locked)).subs(_values(p)))


@_cache_per_model
def _numeric_tilt_block(locked: bool) -> Callable[..., object]:
    block: Callable[..., object] = sp.lambdify((*PARAMETER_SYMBOLS, d.pitch_rate),
                                               tilt_block(locked), "numpy")
    return block


def kane_tilt_matrix(speed: float, p: Parameters = TABLE_1, locked: bool = False) -> np.ndarray:
    """Kane's tilt block at the straight-rolling speed v = R phi_dot_* [m/s], as floats."""
    vals = _values(p)
    f = _numeric_tilt_block(locked)
    return np.array(f(*vals.values(), speed / p.radius), dtype=float)


def kane_critical_speed_from_eigenvalues(
    p: Parameters = TABLE_1, locked: bool = False, lo: float = 0.05, hi: float = 20.0
) -> float:
    """The speed [m/s] where Kane's tilt block stops having an unstable eigenvalue (bisection,
    `analytic.linear.stability_boundary`)."""
    return stability_boundary(
        lambda v: float(np.linalg.eigvals(kane_tilt_matrix(v, p, locked)).real.max()), lo, hi
    )


def symbolic_parameters() -> SimpleNamespace:
    """The parameters as symbols, for the code of (11) evaluated symbolically."""
    return SimpleNamespace(disc_mass=d.m, radius=d.R, point_mass=d.m0, gravity=d.g)


def relative_difference(a: float, b: float) -> float:
    """|a - b| / max(|a|, |b|), 0 when both vanish."""
    scale = max(abs(a), abs(b))
    return abs(a - b) / scale if scale > 0 else 0.0



# --- steady turns -----------------------------------------------------------------------------

_SPEED, _RADIUS = sp.symbols("v rho", real=True)


@cache
def _steady_forcing() -> Callable[..., list[Any]]:
    """Kane's forcing at w1 = sigma_r = 0 (steady: then M a = f with a = 0 means f = 0), with
    w2, w3 of a contact-point circle of speed v and radius rho, as an mpmath function of
    (m, R, m0, g, v, rho, tilt, r, u). psi = 0: (a) shows f = M a(11) is free of psi."""
    eqs = kane_equations()
    yaw_rate = _SPEED / _RADIUS
    f = eqs.forcing.subs(
        {
            d.w1: 0,
            d.sigma_r: 0,
            d.psi: 0,
            d.w2: _SPEED / d.R + yaw_rate * sp.sin(d.tilt),
            d.w3: yaw_rate * sp.cos(d.tilt),
        }
    )
    rows: Callable[..., list[Any]] = sp.lambdify(
        (*PARAMETER_SYMBOLS, _SPEED, _RADIUS, d.tilt, d.r, d.u), list(f), "mpmath")
    return rows


def kane_steady_turn(
    speed: float,
    radius: float,
    slider: str,
    p: Parameters = TABLE_1,
    digits: int = 30,
) -> dict[str, Any]:
    """The steady turn of Kane's equations at contact speed v [m/s] on a circle of radius rho [m]
    (``slider`` "free": u = 0, solve tilt and r; "centred": r = 0, solve tilt and u), by mpmath
    Newton at ``digits`` significant digits, started like `analytic.steady.steady_turn_of_radius`
    (lean -atan(v^2 / (g rho)), r = u = 0). Returns mpmath numbers tilt, slider_pos, force,
    w2, w3 and the largest |f| left in the four rows."""
    f = _steady_forcing()
    with mpmath.workdps(digits + 10):
        prm = [mpmath.mpf(repr(v)) for v in _values(p).values()]
        v, rho = mpmath.mpf(repr(speed)), mpmath.mpf(repr(radius))

        def split(tilt: Any, other: Any) -> tuple[Any, Any, Any]:  # mpmath numbers
            return (tilt, other, 0) if slider == "free" else (tilt, 0, other)

        def rows(tilt: Any, other: Any) -> list[Any]:
            out = f(*prm, v, rho, *split(tilt, other))
            return [out[0], out[3]]

        start = (-mpmath.atan(v**2 / (prm[3] * rho)), mpmath.mpf(0))
        tilt, other = mpmath.findroot(rows, start, tol=mpmath.mpf(10) ** (-2 * digits))
        tilt, r, u = split(tilt, other)
        left = max(abs(x) for x in f(*prm, v, rho, tilt, r, u))
        yaw_rate = v / rho
        return {
            "tilt": +tilt,
            "slider_pos": mpmath.mpf(r),
            "force": mpmath.mpf(u),
            "w2": v / prm[1] + yaw_rate * mpmath.sin(tilt),
            "w3": yaw_rate * mpmath.cos(tilt),
            "residual": left,
        }
