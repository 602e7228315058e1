"""Calculus helpers that both derivations use (`analytic.derivation`, Gibbs-Appell, and
`analytic.kane`, Kane's method): sympy manipulations only, no mechanics, so sharing them keeps
the two derivations independent."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager

import sympy as sp
from sympy.core import random as sympy_random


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


@contextmanager
def fixed_sympy_random(seed: int = 0) -> Iterator[None]:
    """sympy's random choices drawn from ``seed`` inside the block, its generator restored after.

    Multivariate `sp.factor` (Wang's algorithm) tries random evaluation points, and some make
    its Hensel lifting run for minutes: factoring the gain P_tilt of (26) ran past 3 s for one
    generator seed of 150 tried (seed 83; about 0.05 s for the others) and once held
    `unicycle-mj audit` for 700 s. The factored result is the same for every seed; a fixed
    seed makes its cost the same on every run.
    """
    state = sympy_random.rng.getstate()
    sympy_random.rng.seed(seed)
    try:
        yield
    finally:
        sympy_random.rng.setstate(state)
