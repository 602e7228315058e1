"""Planned paths in the ground plane (paper Sec. 3), SI units (m, rad, 1/m).

A path is parametrised by its arc length s [m]: desired heading psi_des(s) [rad], signed curvature
kappa(s) = d psi_des / ds [1/m] (kappa > 0 turns left) and position (x(s), y(s)) [m].
`Path.project` finds the closest path point D of a ground point (the contact point P'): its arc
length s and the signed lateral error epsilon of eq. (16), positive to the left of the direction
of travel, so that (x, y) = point(s) + epsilon * normal(s).

Beyond the designed part [0, total_length] a `LaneChange` continues as straight lines (the lead-in
extended backwards, the lead-out forever), a `CurvatureProfile` (and a `DoubleLaneChange`) with
its first and last curvature held constant (arcs or straights), a `Circle` repeats itself (s is
not wrapped) and a `StraightLine` has no ends, so s may be any real number.

Every path describes itself as plain data (`Path.describe`, a dict with its `PATH_TYPES` name
under ``type``); `path_from_dict` rebuilds it exactly.
"""

from __future__ import annotations

import cmath
import inspect
import itertools
import math
from abc import ABC, abstractmethod
from bisect import bisect_right as _bisect_right
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
from scipy.special import fresnel

try:  # scipy's own Fresnel integrals for one float (no ufunc machinery: ~5x faster)
    from scipy.special.cython_special import _fresnel_pywrap as _fresnel_scalar
except ImportError:  # pragma: no cover - another scipy: the ufunc, same values

    def _fresnel_scalar(x: float) -> tuple[float, float]:
        S, C = fresnel(x)
        return float(S), float(C)

from analytic.errors import InvalidInputError
from analytic.params import require_positive_finite
from analytic.state import PathState

Array = npt.NDArray[np.float64]
FloatOrArray = Any  # float for a scalar argument, ndarray (same shape) for an array argument

NEWTON_TOL = 1e-12
"""The projection's Newton iteration stops at |(P' - D) . tangent| <= NEWTON_TOL (1 + |x| + |y|) [m]."""
NEWTON_MAX_ITER = 30
_MIN_DENOMINATOR = 0.1  # floor of 1 - kappa eps in the Newton step (points near the evolute)
_cos, _sin = math.cos, math.sin
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(24)
_FRESNEL_CONDITION = 100.0  # a clothoid piece is integrated by quadrature beyond this (see below)
# (node on [0, 1], weight) of the same rule, as floats for the scalar path
_GAUSS_UNIT = tuple(zip((0.5 * (_GAUSS_X + 1.0)).tolist(), _GAUSS_W.tolist(), strict=True))


def wrap_scalar(a: float) -> float:
    """`wrap_angle` of one float [rad], to (-pi, pi] (the fast path of control loops)."""
    if -math.pi < a <= math.pi:
        return a
    a = math.pi - (math.pi - a) % (2.0 * math.pi)
    return a + 2.0 * math.pi if a <= -math.pi else a


def wrap_angle(angle: FloatOrArray) -> FloatOrArray:
    """``angle`` [rad] wrapped to (-pi, pi] (values already there unchanged); float or ndarray."""
    if np.ndim(angle) == 0:
        return wrap_scalar(float(angle))
    a = np.asarray(angle, dtype=float)
    w = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    w = np.where(w <= -np.pi, w + 2.0 * np.pi, w)
    return np.where((a > -np.pi) & (a <= np.pi), a, w)


def _finite(name: str, value: Any, expected: str = "a finite number") -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{name} = {value!r} is not a number; expected {expected}"
        ) from None
    if not math.isfinite(x):
        raise InvalidInputError(f"{name} = {value!r} is invalid; expected {expected}")
    return x


def _finite_array(name: str, value: Any) -> Array:
    a = np.asarray(value, dtype=float)
    bad = ~np.isfinite(a)
    if bad.any():
        i = tuple(int(j) for j in np.argwhere(bad)[0])
        where = ", ".join(map(str, i))
        raise InvalidInputError(
            f"{name}[{where}] = {float(a[i])!r} is invalid; expected finite numbers"
        )
    return a


def _origin(value: Any) -> tuple[float, float]:
    try:
        x, y = value
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"origin = {value!r} is invalid; expected a pair (x, y) [m]"
        ) from None
    return _finite("origin x", x), _finite("origin y", y)


class Path(ABC):
    """A planned path in the ground plane, parametrised by arc length s [m].

    Every method is vectorised: a float argument gives a float, an array gives arrays of its shape.
    """

    total_length: float
    """Length of the designed part of the path [m] (inf when it has no end)."""

    type_name: ClassVar[str]
    """The path's name in `PATH_TYPES` (the ``type`` of its `describe` dict)."""

    # -- to be provided by a concrete path ------------------------------------------------------

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """``{"type": type_name, ...}`` with every constructor argument (plain floats and lists):
        `path_from_dict` rebuilds the same path from it."""

    @property
    @abstractmethod
    def max_curvature(self) -> float:
        """max |kappa(s)| over all s [1/m]."""

    @abstractmethod
    def _frame(self, s: Array) -> tuple[Array, Array, Array, Array]:
        """(x [m], y [m], psi_des [rad], kappa [1/m]) at the arc lengths ``s`` (a 1-D array)."""

    def _frame_scalar(self, s: float) -> tuple[float, float, float, float]:
        """`_frame` for one float s; override with a faster scalar version."""
        x, y, psi, kappa = self._frame(np.array([s]))
        return float(x[0]), float(y[0]), float(psi[0]), float(kappa[0])

    def _global_project(self, px: Array, py: Array) -> tuple[Array, Array]:
        """(s, eps) of the globally closest path points of the 1-D arrays of points (px, py)."""
        raise NotImplementedError

    def curvature_scalar(self, s: float) -> float:
        """kappa(s) [1/m] for one float s, unvalidated (the fast path of right-hand sides)."""
        return self._frame_scalar(s)[3]

    def piece_table(self) -> tuple[list[float], list[_Clothoid]] | None:
        """(starts, pieces) of a path made of `_Clothoid` pieces (see `_Piecewise`); None for
        other paths."""
        return None

    # -- the public interface -----------------------------------------------------------------

    def max_feasible_lateral_error(self) -> float:
        """1 / max|kappa| [m] (inf if straight): eq. (16) is singular where 1 - kappa eps = 0."""
        k = self.max_curvature
        return math.inf if k == 0.0 else 1.0 / k

    def _evaluate(self, s: FloatOrArray) -> tuple[Any, Any, Any, Any]:
        if np.ndim(s) == 0:
            return self._frame_scalar(_finite("s", s))
        a = _finite_array("s", s)
        return tuple(v.reshape(a.shape) for v in self._frame(a.ravel()))  # type: ignore[return-value]

    def curvature(self, s: FloatOrArray) -> FloatOrArray:
        """kappa(s) [1/m], positive for a left turn."""
        return self._evaluate(s)[3]

    def heading(self, s: FloatOrArray) -> FloatOrArray:
        """psi_des(s) [rad], not wrapped (continuous in s)."""
        return self._evaluate(s)[2]

    def point(self, s: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray]:
        """(x(s), y(s)) [m]."""
        x, y, _, _ = self._evaluate(s)
        return x, y

    def tangent(self, s: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray]:
        """Unit tangent (cos psi_des, sin psi_des) = d point / ds."""
        psi = self.heading(s)
        return np.cos(psi), np.sin(psi)

    def normal(self, s: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray]:
        """Unit left normal (-sin psi_des, cos psi_des)."""
        psi = self.heading(s)
        return -np.sin(psi), np.cos(psi)

    def heading_error(self, psi: FloatOrArray, s: FloatOrArray) -> FloatOrArray:
        """theta = psi - psi_des(s) wrapped to (-pi, pi] [rad]; ``psi`` is the yaw [rad]."""
        if np.ndim(psi) == 0 and np.ndim(s) == 0:
            return wrap_angle(_finite("psi", psi) - self.heading(s))
        return wrap_angle(_finite_array("psi", psi) - self.heading(s))

    def project(
        self, x: FloatOrArray, y: FloatOrArray, s_hint: FloatOrArray | None = None
    ) -> tuple[FloatOrArray, FloatOrArray]:
        """(s [m], eps [m]) of the path point D closest to the ground point (x, y) [m].

        With ``s_hint`` (e.g. the previous sample's s) a few Newton iterations on
        f(s) = (P' - point(s)) . tangent(s) = 0 start from it and find the nearby closest point
        (falling back to the global search if they do not converge); without it the global
        closest point is found. Arrays of points (and hints) are projected elementwise.
        """
        if np.ndim(x) == 0 and np.ndim(y) == 0 and np.ndim(s_hint) == 0:
            px, py = _finite("x", x), _finite("y", y)
            hint = None if s_hint is None else _finite("s_hint", s_hint)
            return self._project_scalar(px, py, hint)
        ax, ay = np.broadcast_arrays(_finite_array("x", x), _finite_array("y", y))
        px, py = ax.ravel(), ay.ravel()
        hint = None
        if s_hint is not None:
            hint = np.broadcast_to(_finite_array("s_hint", s_hint), ax.shape).ravel()
        s, eps = self._project_array(px, py, hint)
        return s.reshape(ax.shape), eps.reshape(ax.shape)

    def path_state(
        self,
        x: FloatOrArray,
        y: FloatOrArray,
        psi: FloatOrArray,
        s_hint: FloatOrArray | None = None,
    ) -> PathState:
        """PathState(s, eps, theta) of eq. (16) for the contact point (x, y) [m] and yaw psi [rad]."""
        s, eps = self.project(x, y, s_hint)
        return PathState(s, eps, self.heading_error(psi, s))

    def locate(self, x: float, y: float, psi: float, s_hint: float | None = None) -> PathState:
        """`path_state` for one point: the fast path of control loops (no input validation).

        (x, y) [m] is the contact point, ``psi`` the yaw [rad], ``s_hint`` a guess of s [m]
        (the previous sample's s, or better an extrapolation of it).
        """
        s, eps, psi_des = self._locate_scalar(x, y, s_hint)
        return PathState(s, eps, wrap_scalar(psi - psi_des))

    # -- the projection machinery -------------------------------------------------------------

    def _project_scalar(self, px: float, py: float, hint: float | None) -> tuple[float, float]:
        s, eps, _ = self._locate_scalar(px, py, hint)
        return s, eps

    def _locate_scalar(
        self, px: float, py: float, hint: float | None
    ) -> tuple[float, float, float]:
        """(s, eps, psi_des(s)): Newton from ``hint``, else (or if it fails) the global search."""
        if hint is not None:
            s, tol = hint, NEWTON_TOL * (1.0 + abs(px) + abs(py))
            frame, cos, sin, floor = self._frame_scalar, _cos, _sin, _MIN_DENOMINATOR  # once
            for _ in range(NEWTON_MAX_ITER):
                x0, y0, psi, kappa = frame(s)
                dx, dy = px - x0, py - y0
                c, sn = cos(psi), sin(psi)
                along, eps = dx * c + dy * sn, dy * c - dx * sn
                if abs(along) <= tol:
                    return s, eps, psi  # psi is psi_des at the returned s: no extra evaluation
                den = 1.0 - kappa * eps  # max(den, _MIN_DENOMINATOR), without the call
                s += along / (floor if floor > den else den)
        s_arr, eps_arr = self._project_array(np.array([px]), np.array([py]), None)
        s = float(s_arr[0])
        return s, float(eps_arr[0]), self._frame_scalar(s)[2]

    def _project_array(self, px: Array, py: Array, hint: Array | None) -> tuple[Array, Array]:
        if hint is None:
            return self._global_project(px, py)
        s, eps, ok = self._newton(px, py, hint.astype(float, copy=True))
        if not ok.all():
            s[~ok], eps[~ok] = self._global_project(px[~ok], py[~ok])
        return s, eps

    def _newton(
        self,
        px: Array,
        py: Array,
        s: Array,
        lo: float = -math.inf,
        hi: float = math.inf,
        max_step: FloatOrArray = math.inf,
    ) -> tuple[Array, Array, Array]:
        """Vectorised Newton iteration for f(s) = 0 from ``s``, kept in [lo, hi].

        Steps are clipped to ``max_step`` (a float, or one per point) where kappa != 0 (on
        straight pieces a step is exact).
        Returns (s, eps, done); done is False where it did not converge; it is True at a bound
        that the iteration pushes against.
        """
        tol = NEWTON_TOL * (1.0 + np.abs(px) + np.abs(py))
        for it in range(NEWTON_MAX_ITER + 1):
            x0, y0, psi, kappa = self._frame(s)
            dx, dy = px - x0, py - y0
            c, sn = np.cos(psi), np.sin(psi)
            along, eps = dx * c + dy * sn, dy * c - dx * sn
            done = (np.abs(along) <= tol) | ((s <= lo) & (along < 0)) | ((s >= hi) & (along > 0))
            if done.all() or it == NEWTON_MAX_ITER:
                break
            step = along / np.maximum(1.0 - kappa * eps, _MIN_DENOMINATOR)
            step = np.where(kappa == 0.0, step, np.clip(step, -max_step, max_step))
            s = np.clip(np.where(done, s, s + step), lo, hi)
        return s, eps, done


class StraightLine(Path):
    """The straight line through ``origin`` (x, y) [m] with heading ``heading`` [rad]; no ends."""

    total_length = math.inf
    type_name = "straight"

    def __init__(self, heading: float = 0.0, origin: tuple[float, float] = (0.0, 0.0)) -> None:
        self.psi0 = _finite("heading", heading, "a finite angle [rad]")
        self.origin = _origin(origin)

    def describe(self) -> dict[str, Any]:
        return {"type": self.type_name, "heading": self.psi0, "origin": list(self.origin)}

    def __repr__(self) -> str:
        return f"StraightLine(heading={self.psi0!r}, origin={self.origin!r})"

    @property
    def max_curvature(self) -> float:
        return 0.0

    def _frame(self, s: Array) -> tuple[Array, Array, Array, Array]:
        x0, y0 = self.origin
        return (
            x0 + s * math.cos(self.psi0),
            y0 + s * math.sin(self.psi0),
            np.full_like(s, self.psi0),
            np.zeros_like(s),
        )

    def _frame_scalar(self, s: float) -> tuple[float, float, float, float]:
        x0, y0 = self.origin
        return x0 + s * math.cos(self.psi0), y0 + s * math.sin(self.psi0), self.psi0, 0.0

    def curvature_scalar(self, s: float) -> float:
        return 0.0

    def _locate_scalar(
        self, px: float, py: float, hint: float | None
    ) -> tuple[float, float, float]:
        s, eps = self._project_scalar(px, py, hint)
        return s, eps, self.psi0

    def _project_scalar(self, px: float, py: float, hint: float | None) -> tuple[float, float]:
        dx, dy = px - self.origin[0], py - self.origin[1]
        c, sn = math.cos(self.psi0), math.sin(self.psi0)
        return dx * c + dy * sn, dy * c - dx * sn

    def _project_array(self, px: Array, py: Array, hint: Array | None) -> tuple[Array, Array]:
        return self._global_project(px, py)

    def _global_project(self, px: Array, py: Array) -> tuple[Array, Array]:
        dx, dy = px - self.origin[0], py - self.origin[1]
        c, sn = math.cos(self.psi0), math.sin(self.psi0)
        return dx * c + dy * sn, dy * c - dx * sn


class Circle(Path):
    """A circle of signed ``radius`` [m] starting at ``origin`` with heading ``heading`` [rad].

    radius > 0 turns left (kappa = 1 / radius > 0), radius < 0 turns right. The circle repeats:
    s is not wrapped (heading keeps growing); `total_length` is one lap, 2 pi |radius|.
    A projection without hint returns s in [0, total_length); with a hint, the lap nearest to it.
    """

    type_name = "circle"

    def __init__(
        self, radius: float, heading: float = 0.0, origin: tuple[float, float] = (0.0, 0.0)
    ) -> None:
        r = _finite("radius", radius, "a nonzero finite radius [m] (negative turns right)")
        if r == 0.0:
            raise InvalidInputError(
                f"radius = {radius!r} is invalid; expected a nonzero finite radius [m] "
                "(negative turns right)"
            )
        self.radius = r
        self.psi0 = _finite("heading", heading, "a finite angle [rad]")
        self.origin = _origin(origin)
        self.total_length = 2.0 * math.pi * abs(r)
        # centre = origin + radius * left normal at s = 0
        self.centre = (
            self.origin[0] - r * math.sin(self.psi0),
            self.origin[1] + r * math.cos(self.psi0),
        )

    def __repr__(self) -> str:
        return f"Circle(radius={self.radius!r}, heading={self.psi0!r}, origin={self.origin!r})"

    def describe(self) -> dict[str, Any]:
        return {
            "type": self.type_name,
            "radius": self.radius,
            "heading": self.psi0,
            "origin": list(self.origin),
        }

    @property
    def max_curvature(self) -> float:
        return 1.0 / abs(self.radius)

    def _frame(self, s: Array) -> tuple[Array, Array, Array, Array]:
        r, (cx, cy) = self.radius, self.centre
        psi = self.psi0 + s / r
        return cx + r * np.sin(psi), cy - r * np.cos(psi), psi, np.full_like(s, 1.0 / r)

    def _frame_scalar(self, s: float) -> tuple[float, float, float, float]:
        r, (cx, cy) = self.radius, self.centre
        psi = self.psi0 + s / r
        return cx + r * math.sin(psi), cy - r * math.cos(psi), psi, 1.0 / r

    def curvature_scalar(self, s: float) -> float:
        return 1.0 / self.radius

    def _closed_form(self, px: Any, py: Any, hint: Any) -> tuple[Any, Any]:
        # P' = centre - (radius - eps) * normal(s): the direction of P' from the centre gives s.
        r, (cx, cy), lap = self.radius, self.centre, self.total_length
        dx, dy = px - cx, py - cy
        sign = math.copysign(1.0, r)
        eps = r - sign * np.hypot(dx, dy)
        s = np.mod(r * (np.arctan2(sign * dx, -sign * dy) - self.psi0), lap)
        s = np.where(s >= lap, s - lap, s)
        if hint is not None:
            s = s + lap * np.round((hint - s) / lap)
        return s, eps

    def _locate_scalar(
        self, px: float, py: float, hint: float | None
    ) -> tuple[float, float, float]:
        s, eps = self._project_scalar(px, py, hint)
        return s, eps, self._frame_scalar(s)[2]

    def _project_scalar(self, px: float, py: float, hint: float | None) -> tuple[float, float]:
        # `_closed_form` in plain float arithmetic (the compiled MuJoCo loop repeats it)
        r, (cx, cy), lap = self.radius, self.centre, self.total_length
        dx, dy = px - cx, py - cy
        sign = math.copysign(1.0, r)
        eps = r - sign * math.sqrt(dx * dx + dy * dy)
        s = (r * (math.atan2(sign * dx, -sign * dy) - self.psi0)) % lap
        if s >= lap:
            s = s - lap
        if hint is not None:
            k = (hint - s) / lap  # laps to the hint, rounded half to even as np.round
            s = s + lap * (round(k) if math.isfinite(k) else k)
        return s, eps

    def _project_array(self, px: Array, py: Array, hint: Array | None) -> tuple[Array, Array]:
        return self._closed_form(px, py, hint)

    def _global_project(self, px: Array, py: Array) -> tuple[Array, Array]:
        return self._closed_form(px, py, None)


class _Clothoid:
    """A piece with kappa = k0 + c u and psi = psi0 + k0 u + c u^2 / 2 for u = s - s0 >= 0.

    Position: exact, via Fresnel integrals (c != 0) or the arc / line formula (c == 0).
    Given its ``length``, a piece on which the Fresnel form is ill-conditioned (a nearly circular
    clothoid, far from its inflection point: the two Fresnel values nearly cancel and
    scipy.special.fresnel returns 1/2 beyond 36974) is integrated instead by composite 24-point
    Gauss-Legendre quadrature of (cos psi, sin psi), each sub-interval turning by at most 1 rad
    (accurate to rounding: the integrand is entire and the rule's error ~ 2^-48 / 48!).
    """

    def __init__(
        self, s0: float, z0: complex, psi0: float, k0: float, c: float, length: float | None = None
    ) -> None:
        self.s0, self.z0, self.psi0, self.k0, self.c = s0, z0, psi0, k0, c
        self._nodes: tuple[float, npt.NDArray[np.complex128]] | None = None
        if c != 0.0:
            # psi = sg (phi0 + pi/2 tau^2) with tau = a (u + k0 / c): int e^{i psi} du in Fresnel form
            self.sg = math.copysign(1.0, c)
            self.a = math.sqrt(abs(c) / math.pi)
            self.shift = k0 / c
            phi0 = self.sg * psi0 - k0 * k0 / (2.0 * abs(c))
            self.factor = math.sqrt(math.pi / abs(c)) * cmath.exp(1j * self.sg * phi0)
            self.S0, self.C0 = (float(v) for v in fresnel(self.a * self.shift))
            # The Fresnel route's rounding error is ~ eps min(1 / a, |shift| + length) [m]:
            # beyond _FRESNEL_CONDITION * length, quadrature is the accurate route.
            if length is not None and min(1.0 / self.a, abs(self.shift) + length) > (
                _FRESNEL_CONDITION * length
            ):
                turning = max(abs(k0), abs(k0 + c * length)) * length
                m = max(1, math.ceil(turning))
                h = length / m
                z = [complex(z0)]
                for j in range(m):
                    z.append(z[-1] + complex(self._quadrature(np.array(j * h), np.array(h))))
                self._nodes = (h, np.array(z))
        # the same numbers as plain floats, for the scalar path of control loops
        z0c = complex(z0)
        self.x0, self.y0 = z0c.real, z0c.imag
        if c != 0.0:
            self.factor_re, self.factor_im = self.factor.real, self.factor.imag
        if self._nodes is not None:
            self.node_xy = [(complex(v).real, complex(v).imag) for v in self._nodes[1]]

    def _quadrature(self, t0: Array, du: Array) -> Array:
        """int_{t0}^{t0 + du} e^{i psi(t)} dt by 24-point Gauss-Legendre (arrays of one shape)."""
        t = t0[..., None] + du[..., None] * (0.5 * (_GAUSS_X + 1.0))
        integrand = np.exp(1j * (self.psi0 + t * (self.k0 + 0.5 * self.c * t)))
        return 0.5 * du * np.sum(_GAUSS_W * integrand, axis=-1)

    def evaluate_scalar(self, u: float) -> tuple[float, float, float, float]:
        """(x [m], y [m], psi [rad], kappa [1/m]) at one u = s - s0, in plain float arithmetic
        (`evaluate`'s formulas; the compiled MuJoCo loop repeats them operation by operation)."""
        k0, c = self.k0, self.c
        psi = self.psi0 + u * (k0 + 0.5 * c * u)
        kappa = k0 + c * u
        if self._nodes is not None:
            h = self._nodes[0]
            qu = u / h  # the node before u (the first for u <= 0 or not finite)
            j = min(int(qu), len(self.node_xy) - 2) if qu > 0.0 and math.isfinite(qu) else 0
            t0, du = j * h, u - j * h
            acc_c = acc_s = 0.0
            for xg, wg in _GAUSS_UNIT:
                t = t0 + du * xg
                ang = self.psi0 + t * (k0 + 0.5 * c * t)
                acc_c += wg * math.cos(ang)
                acc_s += wg * math.sin(ang)
            xj, yj = self.node_xy[j]
            return xj + 0.5 * du * acc_c, yj + 0.5 * du * acc_s, psi, kappa
        if c != 0.0:
            S, C = _fresnel_scalar(self.a * (u + self.shift))
            wr, wi = C - self.C0, self.sg * (S - self.S0)
            fr, fi = self.factor_re, self.factor_im
            return self.x0 + (fr * wr - fi * wi), self.y0 + (fr * wi + fi * wr), psi, kappa
        if k0 != 0.0:  # circular arc, written without cancellation for small k0 u
            ang, v = self.psi0 + 0.5 * k0 * u, k0 * u / (2.0 * math.pi)
            sinc = 1.0 if v == 0.0 else math.sin(math.pi * v) / (math.pi * v)
            return self.x0 + u * math.cos(ang) * sinc, self.y0 + u * math.sin(ang) * sinc, psi, kappa
        return self.x0 + u * math.cos(self.psi0), self.y0 + u * math.sin(self.psi0), psi, kappa

    def evaluate(self, u: Any) -> tuple[Any, Any, Any]:
        """(z = x + i y [m], psi [rad], kappa [1/m]) at u = s - s0 (float or ndarray)."""
        k0, c = self.k0, self.c
        psi = self.psi0 + u * (k0 + 0.5 * c * u)
        kappa = k0 + c * u
        if self._nodes is not None:
            h, z = self._nodes
            ua = np.asarray(u, dtype=float)
            j = np.clip(np.floor(ua / h), 0, len(z) - 2).astype(int)
            return z[j] + self._quadrature(j * h, ua - j * h), psi, kappa
        if c != 0.0:
            S, C = fresnel(self.a * (u + self.shift))
            dz = self.factor * ((C - self.C0) + 1j * self.sg * (S - self.S0))
        elif k0 != 0.0:  # circular arc, written without cancellation for small k0 u
            dz = u * np.exp(1j * (self.psi0 + 0.5 * k0 * u)) * np.sinc(k0 * u / (2.0 * math.pi))
        else:
            dz = u * cmath.exp(1j * self.psi0)
        return self.z0 + dz, psi, kappa


class _Piecewise:
    """The scalar evaluation of a path made of `_Clothoid` pieces ``_pieces`` starting at
    ``_starts`` (sorted): at s, the last piece starting at or before s (the first piece for s
    before every start). The compiled MuJoCo loop evaluates such a path from `piece_table`."""

    _starts: list[float]
    _pieces: list[_Clothoid]

    def _frame_scalar(self, s: float) -> tuple[float, float, float, float]:
        i = _bisect_right(self._starts, s)  # the piece: i - 1, or 0 before every start
        seg = self._pieces[i - 1 if i else 0]  # max(i - 1, 0), without the call
        return seg.evaluate_scalar(s - seg.s0)

    def curvature_scalar(self, s: float) -> float:
        i = _bisect_right(self._starts, s)
        seg = self._pieces[i - 1 if i else 0]
        return seg.k0 + seg.c * (s - seg.s0)

    def piece_table(self) -> tuple[list[float], list[_Clothoid]]:
        return self._starts, self._pieces


def _lane_change_ratio(a: float) -> float:
    """Y / Lc of the three-clothoid lane change with kmax Lc = a, by 24-point Gauss-Legendre.

    With v = u / Lc the heading is a h(v): h = 2 v^2 on [0, 1/4], 1/8 + w - 2 w^2 (w = v - 1/4)
    on [1/4, 1/2], and symmetric about v = 1/2; so Y / Lc = 2 int_0^(1/2) sin(a h(v)) dv.
    (Independent of the Fresnel positions; accurate to machine precision for a <= 2 pi.)
    """
    v = 0.125 * (_GAUSS_X + 1.0)  # nodes on [0, 1/4], weights * 1/8
    first = np.sum(_GAUSS_W * np.sin(a * 2.0 * v * v))
    second = np.sum(_GAUSS_W * np.sin(a * (0.125 + v - 2.0 * v * v)))
    return float(2.0 * 0.125 * (first + second))


_MAX_RATIO = _lane_change_ratio(2.0 * math.pi)  # Y / Lc where the peak heading reaches pi/2


class LaneChange(_Piecewise, Path):
    """Lane change of the paper (Sec. 3) starting at the origin with heading +x.

    A straight lead-in of length ``lead_in`` L0 [m]; three clothoids of lengths Lc/4, Lc/2, Lc/4
    (Lc = ``length`` [m]) whose curvature runs linearly 0 -> kmax -> -kmax -> 0; then a straight
    lead-out with heading 0 at lateral offset y = ``offset`` Y [m] (Y > 0: to the left).
    kmax [1/m] is solved (brentq) so the offset is Y; the peak heading, kmax Lc / 4 at the middle,
    must stay <= pi/2, hence Y <= 0.5953 Lc (`max_offset`). Positions are exact (Fresnel
    integrals, scipy.special.fresnel): error ~1e-15 relative to the path length (tested < 1e-9 m).
    """

    type_name = "lane_change"

    def __init__(self, offset: float, length: float, lead_in: float = 2.0) -> None:
        self.offset = require_positive_finite("offset", offset)
        self.length = require_positive_finite("length", length)
        self.lead_in = _finite("lead_in", lead_in, "a non-negative finite length [m]")
        if self.lead_in < 0.0:
            raise InvalidInputError(
                f"lead_in = {lead_in!r} is invalid; expected a non-negative finite length [m]"
            )
        ratio = self.offset / self.length
        if ratio > _MAX_RATIO:
            raise InvalidInputError(
                f"offset = {offset!r} is too large for length = {length!r}: a three-clothoid lane "
                f"change needs offset <= {_MAX_RATIO:.6f} * length = {self.max_offset(self.length):.6g}"
                " m (otherwise the heading would exceed pi/2); lengthen it or reduce the offset"
            )
        from scipy.optimize import brentq  # here: scipy.optimize costs ~0.1-0.3 s to import

        a = brentq(
            lambda a: _lane_change_ratio(a) - ratio,
            0.0,
            2.0 * math.pi,
            xtol=1e-300,
            rtol=4.0 * np.finfo(float).eps,
            maxiter=200,
        )
        self.kmax = float(a) / self.length
        """Peak curvature [1/m]."""
        self.total_length = self.lead_in + self.length
        L0, Lc, k = self.lead_in, self.length, self.kmax
        pieces = [
            (L0, 0.0, 0.0),
            (Lc / 4, 0.0, 4 * k / Lc),
            (Lc / 2, k, -4 * k / Lc),
            (Lc / 4, -k, 4 * k / Lc),
        ]
        self._pieces: list[_Clothoid] = []
        s0, z0, psi0 = 0.0, 0j, 0.0
        for n, k0, c in pieces:
            seg = _Clothoid(s0, z0, psi0, k0, c)
            self._pieces.append(seg)
            z0, psi0, _ = seg.evaluate(n)
            s0 += n
        self._pieces.append(_Clothoid(s0, complex(z0), 0.0, 0.0, 0.0))  # lead-out, heading 0
        self._starts = [p.s0 for p in self._pieces]
        self.joints = tuple(self._starts)
        """Arc lengths [m] where the pieces meet: 0, L0, L0 + Lc/4, L0 + 3 Lc/4, L0 + Lc."""
        n_grid = max(65, math.ceil(Lc * k / 0.02) + 1)  # spacing <= 0.02 / kmax
        self._grid_s = np.linspace(L0, self.total_length, n_grid)
        gx, gy, _, _ = self._frame(self._grid_s)
        self._grid_xy = (gx, gy)

    def __repr__(self) -> str:
        return (
            f"LaneChange(offset={self.offset!r}, length={self.length!r}, lead_in={self.lead_in!r})"
        )

    def describe(self) -> dict[str, Any]:
        return {
            "type": self.type_name,
            "offset": self.offset,
            "length": self.length,
            "lead_in": self.lead_in,
        }

    @staticmethod
    def max_offset(length: float) -> float:
        """Largest offset Y [m] feasible for a lane change of ``length`` Lc [m] (heading <= pi/2)."""
        return _MAX_RATIO * require_positive_finite("length", length)

    @property
    def max_curvature(self) -> float:
        return self.kmax

    def _frame(self, s: Array) -> tuple[Array, Array, Array, Array]:
        idx = np.maximum(np.searchsorted(self._starts, s, side="right") - 1, 0)
        x, y, psi, kappa = (np.empty_like(s) for _ in range(4))
        for i, seg in enumerate(self._pieces):
            m = idx == i
            if m.any():
                z, psi[m], kappa[m] = seg.evaluate(s[m] - seg.s0)
                x[m], y[m] = np.real(z), np.imag(z)
        return x, y, psi, kappa


    def _global_project(self, px: Array, py: Array) -> tuple[Array, Array]:
        L0, L = self.lead_in, self.total_length
        end_x, end_y = self._pieces[-1].z0.real, self._pieces[-1].z0.imag
        # the half-lines s <= L0 (heading 0 from the origin) and s >= L (heading 0 from the end)
        s_in = np.minimum(px, L0)
        s_out = L + np.maximum(px - end_x, 0.0)
        d_in = (px - s_in) ** 2 + py**2
        d_out = (px - end_x - (s_out - L)) ** 2 + (py - end_y) ** 2
        # the clothoids [L0, L]: nearest grid point, then Newton kept inside
        gx, gy = self._grid_xy
        j = np.empty(px.shape, dtype=int)
        chunk = max(1, 2_000_000 // gx.size)
        for a in range(0, px.size, chunk):
            b = a + chunk
            d2 = (px[a:b, None] - gx) ** 2 + (py[a:b, None] - gy) ** 2
            j[a:b] = np.argmin(d2, axis=1)
        h = self._grid_s[1] - self._grid_s[0]
        s_mid, _, _ = self._newton(px, py, self._grid_s[j], lo=L0, hi=L, max_step=2.0 * h)
        mx, my, _, _ = self._frame(s_mid)
        d_mid = (px - mx) ** 2 + (py - my) ** 2
        s = np.where(d_in <= d_mid, s_in, s_mid)
        s = np.where(d_out < np.minimum(d_in, d_mid), s_out, s)
        x0, y0, psi, _ = self._frame(s)
        return s, (py - y0) * np.cos(psi) - (px - x0) * np.sin(psi)


def _profile_points(points: Any) -> tuple[tuple[float, float], ...]:
    """The validated breakpoints (s_i [m], kappa_i [1/m]) of a `CurvatureProfile`."""
    expected = "a sequence of (s [m], kappa [1/m]) pairs with s strictly increasing from 0"
    if isinstance(points, str | bytes | Mapping):
        raise InvalidInputError(f"points = {points!r} is invalid; expected {expected}")
    try:
        items = list(points)
    except TypeError:
        raise InvalidInputError(f"points = {points!r} is invalid; expected {expected}") from None
    if not items:
        raise InvalidInputError(
            f"points = {points!r} is invalid; expected at least one (s [m], kappa [1/m]) pair, "
            "the first at s = 0"
        )
    out: list[tuple[float, float]] = []
    for i, item in enumerate(items):
        try:
            s_raw, k_raw = item
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"points[{i}] = {item!r} is invalid; expected a pair (s [m], kappa [1/m])"
            ) from None
        s = _finite(f"points[{i}] s", s_raw, "a finite arc length [m]")
        k = _finite(f"points[{i}] kappa", k_raw, "a finite curvature [1/m]")
        if i == 0 and s != 0.0:
            raise InvalidInputError(
                f"points[0] s = {s_raw!r} is invalid; expected 0 (a profile starts at s = 0 m)"
            )
        if i > 0 and s <= out[-1][0]:
            raise InvalidInputError(
                f"points[{i}] s = {s_raw!r} is invalid; expected > points[{i - 1}] s = "
                f"{out[-1][0]!r} (s strictly increasing)"
            )
        out.append((0.0 if i == 0 else s, k))
    return tuple(out)


def _chain(points: Sequence[tuple[float, float]]) -> tuple[list[_Clothoid], complex, float]:
    """The clothoid pieces between consecutive breakpoints, from the origin with heading 0,
    and the end position z = x + i y [m] and heading [rad] of the last one."""
    pieces: list[_Clothoid] = []
    z, psi = 0j, 0.0
    for (sa, ka), (sb, kb) in itertools.pairwise(points):
        n = sb - sa
        seg = _Clothoid(sa, z, psi, ka, (kb - ka) / n, n)  # c = 0 exactly when ka == kb
        pieces.append(seg)
        end, psi_end, _ = seg.evaluate(n)
        z, psi = complex(end), float(psi_end)
    return pieces, z, psi


_TIE_TOL = 1e-9
"""Global projection: candidates within _TIE_TOL (1 + |x| + |y|) [m] of the closest count as
equally close; the one nearest the designed part [0, total_length] wins."""


class CurvatureProfile(_Piecewise, Path):
    """A path given by its curvature kappa(s) [1/m], starting at the origin with heading +x.

    kappa is piecewise linear between the breakpoints ``points`` = ((s_0, kappa_0), ...,
    (s_n, kappa_n)) [m, 1/m], s strictly increasing from s_0 = 0, so each piece is a clothoid
    (kappa linear in s), a circular arc (constant kappa != 0) or a straight (kappa = 0), and
    kappa is continuous. psi_des(s) = int_0^s kappa and the position is int_0^s (cos, sin)
    psi_des, evaluated exactly piece by piece (Fresnel integrals; arcs and straights in closed
    form; nearly circular clothoids by quadrature, see `_Clothoid`).

    Beyond the breakpoints the curvature stays constant: kappa_n for s > s_n (an arc or a
    straight continued forever) and kappa_0 for s < 0 (the first arc or straight continued
    backwards), so a single breakpoint (0, 0) is a straight line and (0, k) a circle of radius
    1 / k. `total_length` is s_n (the designed part; 0 for a single breakpoint).

    A projection without hint returns the closest point of the designed part and of the
    continuations, a continued arc (which repeats every lap, 2 pi / |kappa|) searched for half a
    lap: s in [s_n, s_n + lap / 2] after the designed part, in [-lap / 2, 0] before it (so the
    single breakpoint (0, k) gives s in (-lap / 2, lap / 2]). Among points equally close (to
    1e-9 m), the one nearest the designed part. With a hint, s follows the hint, any lap.
    """

    type_name = "curvature_profile"

    def __init__(self, points: Sequence[tuple[float, float]]) -> None:
        self.points = _profile_points(points)
        """The breakpoints (s_i [m], kappa_i [1/m]) as floats."""
        k_first, (s_last, k_last) = self.points[0][1], self.points[-1]
        self.total_length = s_last
        pieces, z_end, psi_end = _chain(self.points)
        self._pieces = [
            _Clothoid(0.0, 0j, 0.0, k_first, 0.0),  # s < 0: kappa_0 continued backwards
            *pieces,
            _Clothoid(s_last, z_end, psi_end, k_last, 0.0),  # s >= s_n: kappa_n forever
        ]
        self._starts = [-math.inf, *(p.s0 for p in self._pieces[1:])]
        self.joints = tuple(s for s, _ in self.points)
        """Arc lengths [m] of the breakpoints, where the pieces meet."""
        self._kmax = max(abs(k) for _, k in self.points)
        # the continuations as whole circles or lines (closed-form starts for the projection)
        self._before = (k_first, 0.0, (0.0, 0.0))
        self._after = (k_last, psi_end, (z_end.real, z_end.imag))
        if s_last > 0.0:
            # grid for the global search: spacing <= 0.02 / |kappa| on each piece and <= s_n / 256
            grid = []
            for (sa, ka), (sb, kb) in itertools.pairwise(self.points):
                k = max(abs(ka), abs(kb))
                h = min(0.02 / k if k > 0.0 else math.inf, s_last / 256.0)
                grid.append(np.linspace(sa, sb, max(1, math.ceil((sb - sa) / h)) + 1)[:-1])
            self._grid_s = np.append(np.concatenate(grid), s_last)
            gaps = np.diff(self._grid_s)
            self._grid_step = 2.0 * np.maximum(np.append(gaps, gaps[-1]), np.append(gaps[0], gaps))
            gx, gy, _, _ = self._frame(self._grid_s)
            from scipy.spatial import KDTree

            self._tree = KDTree(np.column_stack([gx, gy]))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(points={[list(p) for p in self.points]!r})"

    def describe(self) -> dict[str, Any]:
        return {"type": self.type_name, "points": [[s, k] for s, k in self.points]}

    @property
    def max_curvature(self) -> float:
        return self._kmax

    def _frame(self, s: Array) -> tuple[Array, Array, Array, Array]:
        idx = np.searchsorted(self._starts, s, side="right") - 1
        x, y, psi, kappa = (np.empty_like(s) for _ in range(4))
        for i in np.unique(idx):
            seg, m = self._pieces[i], idx == i
            z, psi[m], kappa[m] = seg.evaluate(s[m] - seg.s0)
            x[m], y[m] = np.real(z), np.imag(z)
        return x, y, psi, kappa


    @staticmethod
    def _continuation(
        end: tuple[float, float, tuple[float, float]], px: Array, py: Array, forward: bool
    ) -> tuple[Array, float]:
        """Where the continued arc or line at ``end`` is searched: the start u [m] (signed, from
        the end) of the closest point in the window, and the window's length [m] (inf for a
        line, half a lap for an arc: it cannot come back near the designed part's end)."""
        k, psi, (x0, y0) = end
        if k == 0.0:
            along = (px - x0) * math.cos(psi) + (py - y0) * math.sin(psi)
            return (np.maximum(along, 0.0) if forward else np.minimum(along, 0.0)), math.inf
        circle = Circle(1.0 / k, psi, (x0, y0))
        lap = circle.total_length
        u, _ = circle._closed_form(px, py, None)  # the closest point of the whole circle, [0, lap)
        if not forward:
            u = np.where(u > 0.0, lap - u, 0.0)  # now measured backwards
        # outside the window, its nearer end (the distance grows with the angle from u)
        u = np.where(u <= 0.5 * lap, u, np.where(u < 0.75 * lap, 0.5 * lap, 0.0))
        return (u if forward else -u), 0.5 * lap

    def _global_project(self, px: Array, py: Array) -> tuple[Array, Array]:
        L = self.total_length
        # candidates (start, lo, hi, max Newton step): designed part, after it, before it
        starts = []
        if L > 0.0:
            _, j = self._tree.query(np.column_stack([px, py]))
            starts.append((self._grid_s[j], 0.0, L, self._grid_step[j]))
        u, window = self._continuation(self._after, px, py, True)
        starts.append((L + u, L, L + window, math.inf))
        u, window = self._continuation(self._before, px, py, False)
        starts.append((u, -window, 0.0, math.inf))
        cand_s, dist, outside = [], [], []
        for s0, lo, hi, step in starts:
            s, _, _ = self._newton(px, py, s0, lo=lo, hi=hi, max_step=step)
            x, y, _, _ = self._frame(s)
            cand_s.append(s)
            dist.append(np.hypot(px - x, py - y))
            outside.append(np.maximum(np.maximum(-s, s - L), 0.0))
        d = np.array(dist)
        near = d <= d.min(axis=0) + _TIE_TOL * (1.0 + np.abs(px) + np.abs(py))
        best = np.argmin(np.where(near, np.array(outside), math.inf), axis=0)  # first on ties
        s = np.array(cand_s)[best, np.arange(px.size)]
        x0, y0, psi, _ = self._frame(s)
        return s, (py - y0) * np.cos(psi) - (px - x0) * np.sin(psi)


def _non_negative(name: str, value: Any) -> float:
    x = _finite(name, value, "a non-negative finite length [m]")
    if x < 0.0:
        raise InvalidInputError(
            f"{name} = {value!r} is invalid; expected a non-negative finite length [m]"
        )
    return x


def _lane_change_points(
    start: float, length: float, clothoid: float, k: float
) -> list[tuple[float, float]]:
    """Breakpoints of one lane change over [start, start + length] [m] after a straight:
    clothoid 0 -> k, arc k, clothoid k -> -k (twice as long), arc -k, clothoid -k -> 0, each
    clothoid ``clothoid`` [m] long and each arc (length - 4 clothoid) / 2 (none at length / 4)."""
    offsets = (clothoid, length / 2 - clothoid, length / 2 + clothoid, length - clothoid, length)
    return [(start + o, kappa) for o, kappa in zip(offsets, (k, k, -k, -k, 0.0), strict=True)]


def _distinct(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """``points`` without those repeating the previous s (zero-length arcs or straights)."""
    out = [points[0]]
    for p in points[1:]:
        if p[0] > out[-1][0]:
            out.append(p)
    return out


class DoubleLaneChange(CurvatureProfile):
    """The ISO 3888-1 double lane change, built from clothoids, from the origin heading +x.

    ISO 3888-1 (passenger cars, severe lane change) lays the course out in five sections:
    15 m entry lane, 30 m lateral offset change, 25 m side lane, 25 m return, 15 m exit lane,
    with a lateral offset of the side lane commonly 3.5 m for cars. Here the same five sections
    are, along the path's arc length s [m]:

    1. ``entry_length`` straight on y = 0;
    2. ``change_length``: a lane change to the left by ``offset`` Y [m]: clothoid 0 -> k1,
       arc k1, clothoid k1 -> -k1 (twice as long), arc -k1, clothoid -k1 -> 0, every clothoid
       ``clothoid_length`` [m] long, the arcs taking the rest ((length - 4 clothoid) / 2 each;
       none when clothoid_length = length / 4, the paper's three-clothoid lane change);
    3. ``side_length`` straight on y = Y;
    4. ``return_length``: the same shape with -k2, back to y = 0;
    5. ``exit_length`` straight on y = 0, continued forever.

    The peak curvatures k1, k2 [1/m] are solved (brentq, on the exact positions) so that the
    side lane is at y = Y and the exit at y = 0 (to ~1e-15 m), heading 0. kappa is continuous
    (clothoid transitions everywhere). The peak heading of a lane change, k (length / 2 -
    clothoid), must stay <= pi/2, which bounds Y for given section lengths.

    Defaults: the ISO section lengths scaled by 0.6 (9, 18, 15, 15, 9 m; 66 m in all) for a
    unicycle of wheel radius 0.3 m, the paper's lane-change offset Y = 1 m, and clothoids of
    3.75 m (= return_length / 4: the return is the paper's three-clothoid shape; the offset
    change has 1.5 m arcs). The paper's controller (poles -8) flies it on the analytic model at
    2-6.5 m/s (max|u| ~4 N at 5 m/s, falls at 7 m/s). The full-size course is
    ``DoubleLaneChange(3.5, 15, 30, 25, 25, 15, 6.25)`` (max|u| ~5 N at 5 m/s).
    """

    type_name = "double_lane_change"

    def __init__(
        self,
        offset: float = 1.0,
        entry_length: float = 9.0,
        change_length: float = 18.0,
        side_length: float = 15.0,
        return_length: float = 15.0,
        exit_length: float = 9.0,
        clothoid_length: float = 3.75,
    ) -> None:
        self.offset = require_positive_finite("offset", offset)
        self.entry_length = _non_negative("entry_length", entry_length)
        self.change_length = require_positive_finite("change_length", change_length)
        self.side_length = _non_negative("side_length", side_length)
        self.return_length = require_positive_finite("return_length", return_length)
        self.exit_length = _non_negative("exit_length", exit_length)
        self.clothoid_length = require_positive_finite("clothoid_length", clothoid_length)
        cl = self.clothoid_length
        shortest = min(self.change_length, self.return_length)
        if cl > shortest / 4:
            raise InvalidInputError(
                f"clothoid_length = {clothoid_length!r} is too large; expected <= "
                f"min(change_length, return_length) / 4 = {shortest / 4!r} m (four clothoids "
                "per lane change)"
            )
        a = self.entry_length
        b = a + self.change_length
        c = b + self.side_length
        d = c + self.return_length
        e = d + self.exit_length

        def change(k: float) -> list[tuple[float, float]]:
            return _lane_change_points(a, self.change_length, cl, k)

        def back(k: float) -> list[tuple[float, float]]:
            return [(c, 0.0), *_lane_change_points(c, self.return_length, cl, -k)]

        def points(k1: float, k2: float) -> list[tuple[float, float]]:
            return _distinct([(0.0, 0.0), (a, 0.0), *change(k1), *back(k2), (e, 0.0)])

        def lateral(pts: list[tuple[float, float]]) -> float:
            return _chain(pts)[1].imag

        # k1: the side lane at y = offset; the heading limit pi/2 bounds the reachable offset
        k1_top = 0.5 * math.pi / (self.change_length / 2 - cl)
        reach = lateral(_distinct([(0.0, 0.0), (a, 0.0), *change(k1_top)]))
        if self.offset > reach:
            raise InvalidInputError(
                f"offset = {offset!r} is too large for change_length = {change_length!r} and "
                f"clothoid_length = {clothoid_length!r}: expected <= {reach:.6g} m (otherwise "
                "the heading would exceed pi/2); lengthen the section or reduce the offset"
            )
        k1 = _solve(
            lambda k: lateral(_distinct([(0.0, 0.0), (a, 0.0), *change(k)])) - self.offset, k1_top
        )
        # k2: the exit at y = 0, solved on the whole chain so that its rounding is included
        k2_top = 0.5 * math.pi / (self.return_length / 2 - cl)
        if lateral(points(k1, k2_top)) > 0.0:
            raise InvalidInputError(
                f"offset = {offset!r} is too large for return_length = {return_length!r} and "
                f"clothoid_length = {clothoid_length!r}: the return would need a heading beyond "
                "pi/2; lengthen the section or reduce the offset"
            )
        self.peak_curvatures = (k1, _solve(lambda k: lateral(points(k1, k)), k2_top))
        """(k1, k2): the peak |kappa| [1/m] of the offset change and of the return."""
        super().__init__(points(*self.peak_curvatures))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.describe().items() if k != "type")
        return f"DoubleLaneChange({args})"

    def describe(self) -> dict[str, Any]:
        return {
            "type": self.type_name,
            "offset": self.offset,
            "entry_length": self.entry_length,
            "change_length": self.change_length,
            "side_length": self.side_length,
            "return_length": self.return_length,
            "exit_length": self.exit_length,
            "clothoid_length": self.clothoid_length,
        }


def _solve(f: Any, top: float) -> float:
    """The root k in [0, top] of the monotonic ``f`` (brentq to rounding)."""
    from scipy.optimize import brentq

    return float(brentq(f, 0.0, top, xtol=1e-300, rtol=4.0 * np.finfo(float).eps, maxiter=200))


PATH_TYPES: dict[str, type[Path]] = {
    cls.type_name: cls
    for cls in (StraightLine, Circle, LaneChange, DoubleLaneChange, CurvatureProfile)
}
"""Every path type by its `describe` name."""


def path_from_dict(d: Mapping[str, Any]) -> Path:
    """The path that `Path.describe` output ``d`` describes (``{"type": name, ...arguments}``)."""
    names = ", ".join(sorted(PATH_TYPES))
    if not isinstance(d, Mapping):
        raise InvalidInputError(
            f"path = {d!r} is invalid; expected a dict with a 'type' key (one of {names})"
        )
    if "type" not in d:
        raise InvalidInputError(
            f"path = {dict(d)!r} has no 'type' key; expected 'type' = one of {names}"
        )
    kind = d["type"]
    cls = PATH_TYPES.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise InvalidInputError(f"path type = {kind!r} is unknown; expected one of {names}")
    params = inspect.signature(cls).parameters
    for key in d:
        if key != "type" and key not in params:
            raise InvalidInputError(
                f"path key {key!r} is not valid for type {kind!r}; expected keys: type, "
                + ", ".join(params)
            )
    missing = [n for n, p in params.items() if p.default is inspect.Parameter.empty and n not in d]
    if missing:
        raise InvalidInputError(
            f"path key {missing[0]!r} is missing for type {kind!r}; required: "
            + ", ".join(n for n, p in params.items() if p.default is inspect.Parameter.empty)
        )
    return cls(**{k: v for k, v in d.items() if k != "type"})
