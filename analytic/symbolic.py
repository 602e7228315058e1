"""Calculus helpers that both derivations use (`analytic.derivation`, Gibbs-Appell, and
`analytic.kane`, Kane's method): sympy manipulations only, no mechanics, so sharing them keeps
the two derivations independent."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import sympy as sp


def jacobian_at(
    f: sp.Matrix, variables: Sequence[sp.Symbol], point: Mapping[sp.Symbol, sp.Expr | int]
) -> sp.Matrix:
    """``f.jacobian(variables).subs(point)``, a column at a time: each variable's partial
    derivative is taken once the other variables of ``point`` are put there, so sympy
    differentiates the few terms that survive instead of all of ``f`` (for a linearisation
    about straight rolling, a sixth of the cost). Every variable must be a key of ``point``."""
    columns = []
    for x in variables:
        rest = {y: v for y, v in point.items() if y != x}
        columns.append(f.subs(rest).diff(x).subs(x, point[x]))
    return sp.Matrix.hstack(*columns)
