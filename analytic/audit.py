"""The audit: every printed equation against the independent derivation, and the code we
compute with against the derivation too.

Each row carries the equation number, a name, the worst relative residual over random samples
(states, parameters within a factor 2 of Table 1, stable poles), and a verdict: ``correct``, or
``erratum`` with the corrected expression. A ``code`` row checks that what the project computes
with equals the derivation; any mismatch there fails the audit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import sympy as sp

from analytic import derivation as d
from analytic import equations, kane, linear, locked, printed
from analytic.gains import closed_form
from analytic.params import TABLE_1, ExactParameters
from analytic.state import PathState, State
from analytic.symbolic import fixed_sympy_random

N_SAMPLES = 200
CODE_TOLERANCE = 1e-9  # relative; the code rows are exact up to rounding


@dataclass(frozen=True)
class AuditRow:
    equation: str
    name: str
    worst_residual: float
    verdict: str  # "correct" | "erratum" | "mismatch"
    printed: str = ""
    corrected: str = ""
    kind: str = "paper"  # "paper": printed vs derived; "code": computing code vs derived


def _samples(
    symbols: Sequence[sp.Symbol], n: int, rng: np.random.Generator
) -> dict[sp.Symbol, np.ndarray]:
    """Random values of each symbol: parameters near Table 1, a generic state, small kappa*eps.

    The symbols are drawn for in the given order (a sorted list, never a set: a set's order
    changes with PYTHONHASHSEED, and with it which draw each symbol gets)."""
    base = {
        d.m: TABLE_1.disc_mass,
        d.R: TABLE_1.radius,
        d.m0: TABLE_1.point_mass,
        d.g: TABLE_1.gravity,
    }
    poles = -rng.uniform(0.5, 10.0, size=(n, 6))  # drawn always: the later draws follow it
    lam: dict[sp.Symbol, np.ndarray] = {}
    if any(sym in d.Lam for sym in symbols):  # only the gains (26) need the Lambda_k
        coefficients = np.array([np.poly(p) for p in poles])  # once per pole set
        lam = {d.Lam[k]: np.array([_esym(c, k + 1) for c in coefficients]) for k in range(6)}
    out = {}
    for sym in symbols:
        if sym in base:
            out[sym] = base[sym] * rng.uniform(0.5, 2.0, n)
        elif sym in d.Lam:
            out[sym] = lam[sym]
        elif sym in (d.tilt,):
            out[sym] = rng.uniform(-0.6, 0.6, n)
        elif sym in (d.kappa,):
            out[sym] = rng.uniform(-0.5, 0.5, n)
        elif sym in (d.eps,):
            out[sym] = rng.uniform(-0.5, 0.5, n)
        elif sym == d.pitch_rate:
            out[sym] = rng.uniform(0.5, 30.0, n)
        else:
            out[sym] = rng.uniform(-2.0, 2.0, n)
    return out


def _esym(coefficients: np.ndarray, k: int) -> float:
    """The k-th elementary symmetric polynomial of the roots whose monic polynomial has
    ``coefficients`` (`np.poly`): (-1)^k times its k-th coefficient."""
    return float(coefficients[k] * (-1) ** k)


def residual(a: sp.Expr, b: sp.Expr, rng: np.random.Generator, n: int = N_SAMPLES) -> float:
    """max |a - b| / max(|a|, |b|) over random samples of their symbols (0 where both vanish)."""
    a, b = sp.sympify(a), sp.sympify(b)
    syms = sorted(a.free_symbols | b.free_symbols, key=str)
    vals = _samples(syms, n, rng)
    args = [vals[s] for s in syms]
    fa, fb = (f * np.ones(n) for f in sp.lambdify(syms, [a, b], "numpy")(*args))
    scale = np.maximum(np.abs(fa), np.abs(fb))
    rel = np.where(scale > 0, np.abs(fa - fb) / np.where(scale > 0, scale, 1.0), 0.0)
    return float(np.max(rel))


def _compare(
    equation: str,
    name: str,
    pr: sp.Expr,
    de: sp.Expr,
    rng: np.random.Generator,
    corrected: Callable[[], str] | None = None,
) -> AuditRow:
    res = residual(pr, de, rng)
    ok = d.equivalent(pr, de)
    return AuditRow(
        equation,
        name,
        res,
        "correct" if ok else "erratum",
        printed=str(pr) if not ok else "",
        corrected=(corrected() if corrected else str(de)) if not ok else "",
    )


def _matrix_row(
    eq: str, name: str, pr: sp.Matrix, de: sp.Matrix, rng: np.random.Generator
) -> AuditRow:
    """One row for a whole printed matrix: worst entry residual, exact symbolic equality."""
    worst = max(residual(pr[k], de[k], rng, 20) for k in range(len(pr)))
    same = (pr - de).applyfunc(sp.simplify) == sp.zeros(*pr.shape)
    return AuditRow(eq, name, worst, "correct" if same else "erratum")


def _symbolic_params() -> ExactParameters:
    return ExactParameters(disc_mass=d.m, radius=d.R, point_mass=d.m0, gravity=d.g)


def paper_rows(rng: np.random.Generator) -> list[AuditRow]:
    """Printed vs derived, equation by equation."""
    rows: list[AuditRow] = []
    names = ("omega_1 dot", "omega_2 dot", "omega_3 dot", "sigma_r dot")
    for n, pr, de in zip(
        names, printed.pseudo_accelerations(), d.derived_pseudo_accelerations(), strict=True
    ):
        rows.append(_compare("(11)", f"dynamics: {n}", pr, de, rng))
    e1 = next(e for e in d.errata() if e.key == "E1")
    rows.append(
        AuditRow(
            "(11)",
            "dynamics: order of the time derivative",
            0.0,
            "erratum",
            printed=e1.printed,
            corrected=e1.corrected,
        )
    )
    kin = ("tilt dot", "r dot", "psi dot", "phi dot", "x_G dot (6)", "y_G dot (6)")
    for n, pr, de in zip(kin, printed.kinematics(), d.derived_kinematics()[:6], strict=True):
        rows.append(_compare("(11)", f"kinematics: {n}", pr, de, rng))
    for n, pr, de in zip(
        ("x_P' dot", "y_P' dot"), printed.pole_velocity(), d.derived_pole_velocity(), strict=True
    ):
        rows.append(_compare("(14)", f"pole-changing velocity: {n}", pr, de, rng))
    pt = printed.path_transformation(d.POLE_VX, d.POLE_VY, d.PSI_DOT)
    for n, pr, de in zip(
        ("s dot", "eps dot", "theta dot"), pt, d.derived_path_transformation(), strict=True
    ):
        rows.append(_compare("(15)", f"path transformation: {n}", pr, de, rng))
    for n, pr, de in zip(
        ("s dot", "eps dot", "theta dot"),
        printed.path_frame_rates(),
        d.derived_path_frame_rates(),
        strict=True,
    ):
        rows.append(_compare("(16)", f"path frame: {n}", pr, de, rng))
    a_d, b_d = d.derived_linearisation()
    a_p, b_p = printed.a_matrix(), printed.b_matrix()
    for (i, j), _ in sorted(printed.a_entries().items()):
        rows.append(_compare("(21)", f"A_{i},{j}", a_p[i - 1, j - 1], a_d[i - 1, j - 1], rng))
    rows.append(_matrix_row("(20)", "A: all 100 entries", a_p, a_d, rng))
    rows.append(_matrix_row("(20)", "B", b_p, b_d, rng))
    rows.append(
        _compare(
            "(18)",
            "critical pitch rate",
            printed.critical_pitch_rate(),
            d.derived_critical_pitch_rate(),
            rng,
        )
    )
    derived_k = d.derived_gains()
    e2 = next(e for e in d.errata() if e.key == "E2")
    for k, pr in printed.gains().items():
        corr = (
            (lambda e=e2: f"{e.corrected}; in full: {e.corrected_expr}") if k == "P_tilt" else None
        )
        rows.append(_compare("(26)", f"gain {k}", pr, derived_k[k], rng, corr))
    rows.append(table_2_row())
    return rows


TABLE_2 = {
    1.0: (-1407.64, 2116.86, -8990.10, 11942.04, 4509.36, 3382.02),
    5.0: (105.36, 99.52, 723.17, 405.60, 180.37, 676.40),
}


def table_2_row() -> AuditRow:
    """Table 2 against the derived gains at all poles -8 (worst difference in units of 0.01)."""
    derived_k = d.derived_gains()
    lam = d.lambdas_from_roots((-8,) * 6)
    tab = {d.m: 10, d.R: sp.Rational(3, 10), d.m0: 5, d.g: sp.Rational(981, 100)}
    worst = 0.0
    for v, printed_row in TABLE_2.items():
        sub = {**tab, **lam, d.pitch_rate: sp.Rational(v) / tab[d.R]}
        for n, val in zip(d.GAIN_NAMES, printed_row, strict=True):
            worst = max(worst, abs(float(derived_k[n].subs(sub)) - val) / 0.01)
    return AuditRow(
        "Table 2",
        "gains at 1 and 5 m/s, poles -8 (residual in 0.01 units)",
        worst,
        "correct" if worst <= 0.5 + 1e-9 else "erratum",
    )


def code_rows(rng: np.random.Generator) -> list[AuditRow]:
    """What the project computes with, evaluated symbolically, against the derivation."""
    p = _symbolic_params()
    x = State(d.w1, d.w2, d.w3, d.sigma_r, d.tilt, d.r, d.psi, d.phi, d.x_G, d.y_G)
    rows = []
    code = equations.pseudo_accelerations(x, d.u, p, sp)
    for k, (c, de) in enumerate(zip(code, d.derived_pseudo_accelerations(), strict=True)):
        rows.append(
            _code_row("(11)", f"code: analytic.equations.pseudo_accelerations[{k}]", c, de, rng)
        )
    q = PathState(d.s, d.eps, d.theta)
    pf = equations.path_frame_rates(x, q, d.kappa, p, sp)
    for k, (c, de) in enumerate(zip(pf, d.derived_path_frame_rates(), strict=True)):
        rows.append(
            _code_row("(16)", f"code: analytic.equations.path_frame_rates[{k}]", c, de, rng)
        )
    kc = closed_form(d.Lam, d.pitch_rate, p)
    for n, c in zip(d.GAIN_NAMES, kc, strict=True):
        rows.append(
            _code_row("(26)", f"code: analytic.gains.closed_form {n}", c, d.derived_gains()[n], rng)
        )
    rows.append(_linear_code_row(rng))
    return rows


def _code_row(eq: str, name: str, c: sp.Expr, de: sp.Expr, rng: np.random.Generator) -> AuditRow:
    res = residual(c, de, rng)
    ok = d.equivalent(c, de) and res < CODE_TOLERANCE
    return AuditRow(eq, name, res, "correct" if ok else "mismatch", kind="code")


def _linear_code_row(rng: np.random.Generator) -> AuditRow:
    """analytic.linear.state_matrices (numeric) against the derived A, B at random pitch rates."""
    a_d, b_d = d.derived_linearisation()
    fa = sp.lambdify((d.m, d.R, d.m0, d.g, d.pitch_rate), a_d, "numpy")
    fb = sp.lambdify((d.m, d.R, d.m0, d.g, d.pitch_rate), b_d, "numpy")
    worst = 0.0
    for _ in range(20):
        prm = type(TABLE_1)(*(v * rng.uniform(0.5, 2.0) for v in (10.0, 0.3, 5.0, 9.81)))
        f = rng.uniform(-20, 20)
        a, b, _c = linear.state_matrices(f, prm)
        args = (prm.disc_mass, prm.radius, prm.point_mass, prm.gravity, f)
        worst = max(
            worst,
            float(np.max(np.abs(a - np.array(fa(*args), float)))),
            float(np.max(np.abs(b - np.array(fb(*args), float)))),
        )
    return AuditRow(
        "(20)-(21)",
        "code: analytic.linear.state_matrices",
        worst,
        "correct" if worst < CODE_TOLERANCE * 1e3 else "mismatch",
        kind="code",
    )


def kane_rows(rng: np.random.Generator) -> list[AuditRow]:
    """Kane's method (`analytic.kane`) as a second derivation beside Gibbs-Appell: (11), the
    linearisation (20)-(21) and the critical speeds, free and locked slider."""
    rows = []
    derived = d.derived_pseudo_accelerations()
    lines = kane.residual_lines(derived)
    args = (*kane.PARAMETER_SYMBOLS, d.u, *kane.FREE_SPEEDS, d.tilt, d.r, d.psi)
    f_ga = sp.lambdify(args, derived, "numpy")
    f_kane = kane.numeric_pseudo_accelerations()
    vals = _samples(args, N_SAMPLES, rng)  # in order: a set would follow the hash seed
    worst = np.zeros(4)
    for k in range(N_SAMPLES):
        point = [float(vals[a][k]) for a in args]
        ga, ka = np.array(f_ga(*point), float), f_kane(*point)
        worst = np.maximum(worst, np.abs(ga - ka) / np.maximum(np.abs(ga), np.abs(ka)))
    names = ("omega_1 dot", "omega_2 dot", "omega_3 dot", "sigma_r dot")
    for k, n in enumerate(names):
        ok = kane.vanishes_identically(lines[k]) and worst[k] < CODE_TOLERANCE
        rows.append(_kane_row("(11)", f"Kane vs Gibbs-Appell: {n}", float(worst[k]), ok))
    a_k, b_k = kane.kane_linearisation()
    a_d, b_d = d.derived_linearisation()
    for name, mk, md in (("A", a_k, a_d), ("B", b_k, b_d)):
        res = max(residual(mk[i], md[i], rng, 20) for i in range(len(mk)))
        same = (mk - md).applyfunc(sp.simplify) == sp.zeros(*mk.shape)
        rows.append(_kane_row("(20)-(21)", f"Kane vs Gibbs-Appell: {name}", res, same))
    crit_k, crit_d = kane.kane_critical_pitch_rate(), d.derived_critical_pitch_rate()
    rows.append(
        _kane_row(
            "(18)",
            "Kane vs Gibbs-Appell: critical pitch rate",
            residual(crit_k, crit_d, rng),
            d.equivalent(crit_k, crit_d),
        )
    )
    rows.append(_locked_kane_row(rng))
    return rows


def _kane_row(eq: str, name: str, res: float, ok: bool) -> AuditRow:
    return AuditRow(eq, name, res, "correct" if ok and res < CODE_TOLERANCE else "mismatch",
                    kind="kane")


def _locked_kane_row(rng: np.random.Generator) -> AuditRow:
    """Kane's own locked-slider model against `analytic.locked` (u eliminated from (11)): the
    tilt matrix and both critical speeds, at random parameters within a factor 2 of Table 1."""
    worst = 0.0
    for _ in range(20):
        prm = type(TABLE_1)(*(v * rng.uniform(0.5, 2.0) for v in (10.0, 0.3, 5.0, 9.81)))
        v = rng.uniform(0.0, 6.0)
        a_k = kane.kane_tilt_matrix(v, prm, locked=True)
        worst = max(worst, float(np.max(np.abs(a_k - locked.locked_tilt_matrix(v, prm)))
                                 / np.max(np.abs(a_k))))
        worst = max(
            worst,
            abs(kane.kane_critical_speed(prm, locked=True) - locked.locked_critical_speed(prm))
            / locked.locked_critical_speed(prm),
        )
    return _kane_row("(18), locked", "Kane locked model vs analytic.locked: A, v_crit", worst,
                     True)


def audit_rows(seed: int = 0) -> list[AuditRow]:
    """All rows: printed vs derived, code vs derived, then Kane vs Gibbs-Appell.

    sympy's own random choices (the evaluation points of multivariate factor, inside
    simplify and trigsimp too) come from a fixed seed (`fixed_sympy_random`), so that every
    run does the same symbolic work and costs the same.
    """
    rng = np.random.default_rng(seed)
    with fixed_sympy_random():
        return paper_rows(rng) + code_rows(rng) + kane_rows(rng)


NOTES: tuple[str, ...] = (
    *d.NOTES,
    "Sec. 4 remark: the closed loop shows sgn tilt = sgn r at 1 m/s and mostly sgn tilt = -sgn r "
    "at 5 m/s, as printed (tests/test_simulate.py). By (7)-(8) the point mass sits r sin(tilt) "
    "above G, so sgn tilt = sgn r puts it on the raised end of the axle, above the centre; the "
    "paper's words 'below the wheel' / 'above the wheel' read the other way round.",
)
"""Remarks that are not errata of a formula but matter for reading the paper."""


def as_dicts(rows: list[AuditRow]) -> list[dict[str, Any]]:
    return [asdict(r) for r in rows]
