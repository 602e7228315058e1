"""Eigenvalues of MuJoCo's straight rolling, identified from its samples, beside the linear (17).

MuJoCo is started from straight rolling at u = 0 with a small tilt and slider offset, with
w3 = -2 phi_dot_* tilt so that the conserved quantity w3 + 2 phi_dot_* tilt of (17) is zero (its
zero eigenvalue is not excited); the run stops when |tilt| passes `TILT_STOP`, so it stays in
the linear range. Two fits of MuJoCo's samples:

* `fit_tilt_signal` fits the tilt alone with the modes of the linear solution (a growing or
  decaying pair or a slow oscillation, plus the fast oscillation; least squares) and gives
  lambda^2 of the pair that crosses zero at v_crit (the critical speed is where it changes sign);
* `identify_eigenvalues` fits a one-step map x_{k+1} = Phi x_k to (w1, sigma_r, tilt, r)
  (locked: (w1, tilt)) by least squares, lambda = log(eig Phi) / sample_dt: all real parts.

`identify_straight_rolling` does both at one speed (`Identification`); `critical_speed_runs`
locates MuJoCo's critical speed from several (`CriticalSpeedRuns`). Used by the crossval and
stability studies.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from analytic.linear import STATE_NAMES, critical_speed_from_eigenvalues, pitch_rate, state_matrices
from analytic.locked import (
    LOCKED_TILT_STATES,
    lock_slider,
    locked_critical_speed,
    locked_tilt_matrix,
)
from analytic.params import TABLE_1, Parameters
from analytic.state import State
from analytic.trajectory import Trajectory
from unicycle_mj.sim.model import DEFAULT_SETTINGS
from unicycle_mj.sim.open_loop import simulate_open_loop

PERTURBATION = 1e-3
"""Initial tilt [rad] and slider offset [m] of the identification runs."""
TILT_STOP = 0.03
"""An identification run stops when |tilt| passes this [rad] (linear range)."""
IDENT_DURATION = 8.0
"""Longest identification run [s]."""
FREE_STATES = ("w1", "sigma_r", "tilt", "slider_pos")
LOCKED_STATES = ("w1", "tilt")
FREE_SPEEDS = (1.15, 1.20, 1.23, 1.30)
"""Speeds [m/s] that bracket v_crit = 1.2131 m/s: 5 % and 1 % below, 1.4 % and 7 % above."""
CRITICAL_SPEED_TOL = 0.02
"""MuJoCo's critical speed agrees when within 2 % of the analytic one."""
SQ_RANGE = (-400.0, 400.0)
"""Search range of lambda^2 [1/s^2] in `fit_tilt_signal`."""
OMEGA_RANGE = (2.0, 60.0)
"""Search range of the second oscillation [rad/s] in `fit_tilt_signal` (it is 3.9-41 rad/s
over 0-8 m/s for Table 1; the lower bound keeps it apart from the critical pair)."""


def reduced_eigenvalues(speed: float, p: Parameters = TABLE_1, locked: bool = False) -> np.ndarray:
    """Eigenvalues [1/s] of the straight-rolling dynamics on w3 = -2 phi_dot_* tilt (u = 0).

    Free slider: the 4 nonzero eigenvalues of `analytic.linear.tilt_eigenvalues` (A of (20) on
    (w1, sigma_r, tilt, r) with the w3 column folded into tilt); locked: the 2 of
    `locked_tilt_matrix`. Sorted by decreasing real part, then imaginary part.
    """
    w = pitch_rate(speed, p)
    names: tuple[str, ...]
    order: tuple[str, ...]
    if locked:
        a, names, order = locked_tilt_matrix(speed, p), LOCKED_STATES, LOCKED_TILT_STATES
    else:
        a, names, order = state_matrices(w, p)[0], FREE_STATES, STATE_NAMES
    idx = [order.index(n) for n in names]
    red = a[np.ix_(idx, idx)].copy()
    red[:, names.index("tilt")] += -2 * w * a[idx, order.index("w3")]
    ev = np.linalg.eigvals(red)
    return ev[np.lexsort((ev.imag, -ev.real))]


def identify_eigenvalues(run: Trajectory, names: Sequence[str]) -> np.ndarray:
    """Eigenvalues [1/s] of the least-squares one-step map of the sampled signals ``names``.

    Fits x_{k+1} = Phi x_k (each signal scaled by its RMS) and returns log(eig Phi) / dt, sorted
    by decreasing real part, then imaginary part.
    """
    z = np.column_stack([np.asarray(getattr(run.state, n), dtype=float) for n in names])
    scale = np.sqrt(np.mean(z * z, axis=0))
    z = z / np.where(scale > 0, scale, 1.0)
    coef, *_ = np.linalg.lstsq(z[:-1], z[1:], rcond=None)
    dt = float(run.time[1] - run.time[0])
    lam = np.log(np.linalg.eigvals(coef.T).astype(complex)) / dt
    return lam[np.lexsort((lam.imag, -lam.real))]


def critical_square(eigenvalues: np.ndarray) -> float:
    """lambda^2 [1/s^2] of the pair that crosses zero at v_crit: a^2 > 0 below it (the largest
    positive real eigenvalue a), -omega^2 above it (the slowest oscillation omega)."""
    ev = np.asarray(eigenvalues, dtype=complex)
    real = ev.real[ev.imag == 0.0]
    if real.size and real.max() > 0:
        return float(real.max() ** 2)
    osc = np.abs(ev.imag[ev.imag != 0.0])
    return -float(osc.min() ** 2) if osc.size else float("nan")


def _pair_columns(sq: float, t: np.ndarray) -> list[np.ndarray]:
    """Columns C(t), S(t) of the pair with lambda^2 = sq (cosh/sinh, 1/t, or cos/sin, continuous
    in sq)."""
    if sq > 0:
        a = math.sqrt(sq)
        return [np.cosh(a * t), np.sinh(a * t) / a]
    if sq < 0:
        a = math.sqrt(-sq)
        return [np.cos(a * t), np.sin(a * t) / a]
    return [np.ones_like(t), t]


def _oscillation_columns(omega: float | None, t: np.ndarray) -> list[np.ndarray]:
    """Columns cos, sin of the oscillation omega [rad/s], none without it."""
    return [] if omega is None else [np.cos(omega * t), np.sin(omega * t)]


def _tilt_basis(sq: float, omega: float | None, t: np.ndarray) -> np.ndarray:
    """Columns C(t), S(t) of the pair with lambda^2 = sq, then cos, sin of the oscillation
    omega [rad/s] if given."""
    return np.column_stack(_pair_columns(sq, t) + _oscillation_columns(omega, t))


def _basis_residual(basis: np.ndarray, y: np.ndarray) -> float:
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    r = y - basis @ coef
    return float(r @ r)


def _tilt_residual(sq: float, omega: float | None, t: np.ndarray, y: np.ndarray) -> float:
    return _basis_residual(_tilt_basis(sq, omega, t), y)


def _grid_start(
    sq_grid: np.ndarray, om_grid: np.ndarray | list[None], t: np.ndarray, y: np.ndarray
) -> tuple[float, float, float | None]:
    """(residual, lambda^2, omega) of the least residual on the grid: `_tilt_residual` at each
    pair, each column computed once (the search's cost was recomputing them: 81 x 77 pairs)."""
    pairs = [_pair_columns(a, t) for a in sq_grid]
    oscillations = [_oscillation_columns(w, t) for w in om_grid]
    return min(
        (_basis_residual(np.column_stack(p + o), y), a, w)
        for a, p in zip(sq_grid, pairs, strict=True)
        for w, o in zip(om_grid, oscillations, strict=True)
    )


def _memoised(f: Callable[[np.ndarray], float]) -> Callable[[np.ndarray], float]:
    """``f`` of a point, each distinct point computed once. Nelder-Mead's simplex collapses onto
    one point in a few hundred evaluations and then, short of its tolerances, evaluates the same
    points again until ``maxiter`` (~15,000 evaluations, ~230 distinct, a fit of MuJoCo's tilt):
    the repeats are taken from here, the same floats."""
    seen: dict[tuple[float, ...], float] = {}

    def g(z: np.ndarray) -> float:
        key = tuple(float(c) for c in z)
        if key not in seen:
            seen[key] = f(z)
        return seen[key]

    return g


def fit_tilt_signal(run: Trajectory, oscillation: bool = True) -> tuple[float, float | None]:
    """Least-squares fit of the tilt signal alone: (lambda^2 [1/s^2], omega [rad/s]).

    Model (linear (17) on w3 + 2 phi_dot_* tilt = 0): tilt(t) = A C(t) + B S(t) +
    C cos(omega t) + D sin(omega t), with C, S = cosh, sinh(a t)/a for lambda^2 = a^2 > 0 (below
    v_crit) or cos, sin(w t)/w for lambda^2 = -w^2 < 0 (above); without ``oscillation`` (locked
    slider) only A, B. A, B, C, D by linear least squares, (lambda^2, omega) by a grid search then
    Nelder-Mead (variable projection). Above v_crit the slower of the two oscillations is taken
    as the critical pair.
    """
    from scipy.optimize import minimize

    t = np.asarray(run.time, dtype=float)
    y = np.asarray(run.state.tilt, dtype=float)
    sq_grid = np.linspace(-40.0, 40.0, 81)
    if oscillation:
        om_grid = np.linspace(OMEGA_RANGE[0], 40.0, 77)
        _, sq0, om0 = _grid_start(sq_grid, om_grid, t, y)
        res = minimize(
            _memoised(lambda z: _tilt_residual(z[0], z[1], t, y)),
            [sq0, om0],
            method="Nelder-Mead",
            bounds=[SQ_RANGE, OMEGA_RANGE],
            options={"xatol": 1e-9, "fatol": 1e-24 * float(y @ y), "maxiter": 4000},
        )
        sq, om = float(res.x[0]), float(res.x[1])
        if sq < 0 and om * om < -sq:  # the slower oscillation is the critical pair
            sq, om = -om * om, math.sqrt(-sq)
        return sq, om
    _, sq0, _ = _grid_start(sq_grid, [None], t, y)
    res = minimize(
        _memoised(lambda z: _tilt_residual(z[0], None, t, y)),
        [sq0],
        method="Nelder-Mead",
        bounds=[SQ_RANGE],
        options={"xatol": 1e-10, "fatol": 1e-24 * float(y @ y), "maxiter": 2000},
    )
    return float(res.x[0]), None


def pair_rates(sq: float) -> tuple[float | None, float | None]:
    """(growth rate [1/s], frequency [rad/s]) of a pair with lambda^2 = sq; the other is None."""
    return (math.sqrt(sq), None) if sq > 0 else (None, math.sqrt(-sq))


def _pairs(ev: np.ndarray) -> list[list[float]]:
    return [[float(z.real), float(z.imag)] for z in ev]


@dataclass(frozen=True)
class Identification:
    """MuJoCo's straight rolling at one speed, identified two ways, beside (17). SI units.

    Attributes:
        speed: v [m/s]; locked: the slider welded at r = 0.
        samples: samples of the run.
        status: how the run ended: ``stopped`` when |tilt| passed `TILT_STOP` (the planned end
            of the linear range: the run's ``fell``), ``ok`` at the full duration, else the
            run's status kind.
        critical_square_mujoco, critical_square_analytic, critical_square_dmd: lambda^2
            [1/s^2] of the critical pair: tilt fit, (17), one-step map.
        growth_rate_*, frequency_*: the critical pair as a rate [1/s] (lambda^2 > 0) or a
            frequency [rad/s] (< 0); the other is None.
        fast_frequency_*: the fast oscillation [rad/s] (None with the slider locked).
        eigenvalues_mujoco: one-step map eigenvalues [1/s]; eigenvalues_analytic: of (17)
            (`reduced_eigenvalues`).
        max_real_part_dmd, max_real_part_analytic: their largest real parts [1/s].
    """

    speed: float
    locked: bool
    samples: int
    status: str
    critical_square_mujoco: float
    critical_square_analytic: float
    critical_square_dmd: float
    growth_rate_mujoco: float | None
    growth_rate_analytic: float | None
    frequency_mujoco: float | None
    frequency_analytic: float | None
    fast_frequency_mujoco: float | None
    fast_frequency_analytic: float | None
    eigenvalues_mujoco: np.ndarray
    eigenvalues_analytic: np.ndarray

    @property
    def max_real_part_dmd(self) -> float:
        return float(self.eigenvalues_mujoco.real.max())

    @property
    def max_real_part_analytic(self) -> float:
        return float(self.eigenvalues_analytic.real.max())

    def as_dict(self) -> dict:
        return {
            "speed": self.speed,
            "locked": self.locked,
            "samples": self.samples,
            "status": self.status,
            "critical_square_mujoco": self.critical_square_mujoco,
            "critical_square_analytic": self.critical_square_analytic,
            "critical_square_dmd": self.critical_square_dmd,
            "growth_rate_mujoco": self.growth_rate_mujoco,
            "growth_rate_analytic": self.growth_rate_analytic,
            "frequency_mujoco": self.frequency_mujoco,
            "frequency_analytic": self.frequency_analytic,
            "fast_frequency_mujoco": self.fast_frequency_mujoco,
            "fast_frequency_analytic": self.fast_frequency_analytic,
            "eigenvalues_mujoco": _pairs(self.eigenvalues_mujoco),
            "eigenvalues_analytic": _pairs(self.eigenvalues_analytic),
            "max_real_part_dmd": self.max_real_part_dmd,
            "max_real_part_analytic": self.max_real_part_analytic,
        }


def identify_straight_rolling(
    speed: float,
    *,
    params: Parameters = TABLE_1,
    settings: Any = DEFAULT_SETTINGS,
    locked: bool = False,
    perturbation: float = PERTURBATION,
    duration: float = IDENT_DURATION,
    runner: Callable[..., Trajectory] = simulate_open_loop,
) -> Identification:
    """MuJoCo's uncontrolled (u = 0) straight rolling at ``speed`` [m/s], identified two ways.

    Started from straight rolling with tilt = r = ``perturbation`` and w3 = -2 phi_dot_* tilt.
    `fit_tilt_signal` of the tilt alone gives lambda^2 of the critical pair and the fast
    oscillation; `identify_eigenvalues` of (w1, sigma_r, tilt, r) (locked: (w1, tilt)) gives all
    eigenvalues. Both beside the linear values on the same subspace (`reduced_eigenvalues`).

    ``runner`` is the open-loop run (`unicycle_mj.sim.open_loop.simulate_open_loop`, or another
    model's with the same arguments, ``settings`` then being its settings: the ``*_mujoco``
    fields are then that model's).
    """
    w = pitch_rate(speed, params)
    d = perturbation
    x0 = State(w2=w, w3=-2.0 * w * d, tilt=d, slider_pos=d)
    if locked:
        x0 = lock_slider(x0, params)
    run = runner(
        x0, duration, params=params, settings=settings, locked=locked, tilt_limit=TILT_STOP
    )
    lam = identify_eigenvalues(run, LOCKED_STATES if locked else FREE_STATES)
    ref = reduced_eigenvalues(speed, params, locked)
    sq, fast = fit_tilt_signal(run, oscillation=not locked)
    sq_ref = critical_square(ref)
    ref_fast = np.abs(ref.imag[ref.imag > 0])
    growth, freq = pair_rates(sq)
    growth_ref, freq_ref = pair_rates(sq_ref)
    return Identification(
        speed=float(speed),
        locked=locked,
        samples=len(run.time),
        status="stopped" if run.status.kind == "fell" else run.status.kind,
        critical_square_mujoco=sq,
        critical_square_analytic=sq_ref,
        critical_square_dmd=critical_square(lam),
        growth_rate_mujoco=growth,
        growth_rate_analytic=growth_ref,
        frequency_mujoco=freq,
        frequency_analytic=freq_ref,
        fast_frequency_mujoco=fast,
        fast_frequency_analytic=float(ref_fast.max()) if not locked else None,
        eigenvalues_mujoco=lam,
        eigenvalues_analytic=ref,
    )


def interpolate_critical_speed(speeds: Sequence[float], squares: Sequence[float]) -> float:
    """The speed [m/s] where lambda^2 of the critical pair crosses zero (+ to -), by linear
    interpolation between the bracketing speeds; nan if no bracket."""
    pairs = sorted(zip(speeds, squares, strict=True))
    for (v0, s0), (v1, s1) in zip(pairs[:-1], pairs[1:], strict=True):
        if s0 > 0 >= s1:
            return float(v0 + (v1 - v0) * s0 / (s0 - s1))
    return float("nan")


@dataclass(frozen=True)
class CriticalSpeedRuns:
    """MuJoCo's critical speed [m/s] from identification runs, beside the analytic ones.

    Attributes:
        runs: one `Identification` per speed.
        critical_speed: exact: eigenvalue bisection (free slider) or `locked_critical_speed`.
        critical_speed_interpolated: (17)'s lambda^2 interpolated to zero at the same speeds
            (the interpolation's own error).
        critical_speed_mujoco: the tilt fits' lambda^2 interpolated to zero;
            critical_speed_mujoco_dmd: the one-step maps'.
    """

    runs: list[Identification]
    critical_speed: float
    critical_speed_interpolated: float
    critical_speed_mujoco: float
    critical_speed_mujoco_dmd: float

    @property
    def relative_error(self) -> float:
        """|v_mujoco - v_crit| / v_crit."""
        return abs(self.critical_speed_mujoco - self.critical_speed) / self.critical_speed

    @property
    def within_tolerance(self) -> bool:
        """Within `CRITICAL_SPEED_TOL`."""
        v_mj, v_ref = self.critical_speed_mujoco, self.critical_speed
        return bool(abs(v_mj - v_ref) <= CRITICAL_SPEED_TOL * v_ref)


def critical_speed_runs(
    speeds: Sequence[float] = FREE_SPEEDS,
    *,
    params: Parameters = TABLE_1,
    settings: Any = DEFAULT_SETTINGS,
    locked: bool = False,
    duration: float = IDENT_DURATION,
    runner: Callable[..., Trajectory] = simulate_open_loop,
    identified: Mapping[float, Identification] | None = None,
) -> CriticalSpeedRuns:
    """Identify MuJoCo (or ``runner``'s model, see `identify_straight_rolling`) at ``speeds``
    [m/s], runs of at most ``duration`` [s], and locate its critical speed [m/s].

    ``identified``: identifications by speed [m/s] already made with these same arguments
    (the run and its fits are deterministic), taken instead of being made again."""
    known = identified or {}
    rows = [
        known.get(float(v)) or identify_straight_rolling(
            v, params=params, settings=settings, locked=locked, duration=duration, runner=runner
        )
        for v in speeds
    ]
    v_ref = locked_critical_speed(params) if locked else critical_speed_from_eigenvalues(params)
    return CriticalSpeedRuns(
        runs=rows,
        critical_speed=v_ref,
        critical_speed_interpolated=interpolate_critical_speed(
            speeds, [r.critical_square_analytic for r in rows]
        ),
        critical_speed_mujoco=interpolate_critical_speed(
            speeds, [r.critical_square_mujoco for r in rows]
        ),
        critical_speed_mujoco_dmd=interpolate_critical_speed(
            speeds, [r.critical_square_dmd for r in rows]
        ),
    )
