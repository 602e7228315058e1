"""Tests of analytic.paths: geometry of the planned paths and the projection onto them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from analytic.errors import InvalidInputError
from analytic.paths import Circle, LaneChange, Path, StraightLine, wrap_angle

PATHS: list[Path] = [
    LaneChange(offset=3.5, length=30.0),
    LaneChange(offset=1.0, length=4.0, lead_in=0.0),
    LaneChange(offset=0.59 * 10.0, length=10.0, lead_in=5.0),  # peak heading close to pi/2
    LaneChange(offset=1e-6, length=20.0),
    Circle(2.0),
    Circle(-3.0, heading=0.7, origin=(1.0, -2.0)),
    StraightLine(heading=-2.0, origin=(3.0, 4.0)),
]
IDS = [repr(p) for p in PATHS]


def span(path: Path) -> tuple[float, float]:
    """An s range covering the designed part and some of the continuation [m]."""
    length = path.total_length if math.isfinite(path.total_length) else 10.0
    return -3.0, 1.2 * length + 3.0


def breaks(path: Path) -> list[float]:
    return list(getattr(path, "joints", []))


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_heading_is_integral_of_curvature(path: Path) -> None:
    a, b = span(path)
    for s in np.linspace(a, b, 9):
        integral, _ = quad(path.curvature, a, s, points=breaks(path) or None, limit=200)
        assert path.heading(s) - path.heading(a) == pytest.approx(integral, abs=1e-10)


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_point_derivative_is_unit_tangent(path: Path) -> None:
    a, b = span(path)
    s, h = np.linspace(a, b, 301), 1e-5
    (x1, y1), (x0, y0) = path.point(s + h), path.point(s - h)
    tx, ty = path.tangent(s)
    np.testing.assert_allclose((x1 - x0) / (2 * h), tx, atol=1e-8)
    np.testing.assert_allclose((y1 - y0) / (2 * h), ty, atol=1e-8)
    nx, ny = path.normal(s)
    np.testing.assert_allclose(nx * tx + ny * ty, 0.0, atol=1e-15)
    np.testing.assert_allclose(nx * ty - ny * tx, -1.0, atol=1e-15)  # normal is to the left


@pytest.mark.parametrize("path", PATHS[:4], ids=IDS[:4])
def test_lane_change_positions_match_quadrature(path: LaneChange) -> None:
    """The Fresnel positions against an independent quadrature of (cos psi, sin psi)."""
    pts = [0.0, *path.joints[1:]]
    for s in np.linspace(0.0, path.total_length, 7)[1:]:
        inside = [p for p in pts if p < s]
        x = sum(quad(lambda u: math.cos(path.heading(u)), p, q, epsabs=1e-14)[0]
                for p, q in zip(inside, [*inside[1:], s], strict=True))
        y = sum(quad(lambda u: math.sin(path.heading(u)), p, q, epsabs=1e-14)[0]
                for p, q in zip(inside, [*inside[1:], s], strict=True))
        px, py = path.point(s)
        assert (px, py) == pytest.approx((x, y), abs=1e-9)


@pytest.mark.parametrize("path", PATHS[:4], ids=IDS[:4])
def test_lane_change_offset_and_straight_ends(path: LaneChange) -> None:
    L0, L = path.lead_in, path.total_length
    assert L == path.lead_in + path.length
    x_end, y_end = path.point(L)
    assert y_end == pytest.approx(path.offset, abs=1e-9)
    assert path.heading(L) == 0.0 and path.curvature(L) == 0.0
    s = np.array([-50.0, -1.0, 0.0, L0])  # lead-in and its backward extension
    np.testing.assert_array_equal(path.point(s)[1], 0.0)
    np.testing.assert_allclose(path.point(s)[0], s, atol=1e-15)
    s = L + np.array([0.0, 1.0, 1e3])  # lead-out, forever
    np.testing.assert_allclose(path.point(s)[0], x_end + s - L, rtol=1e-15)
    np.testing.assert_allclose(path.point(s)[1], y_end, rtol=1e-15)
    assert path.max_feasible_lateral_error() == pytest.approx(1.0 / path.kmax)
    s = np.concatenate([np.linspace(-1.0, L + 1.0, 4001), path.joints])
    assert path.max_curvature == pytest.approx(np.abs(path.curvature(s)).max(), rel=1e-12)


@pytest.mark.parametrize("path", PATHS[:4], ids=IDS[:4])
def test_lane_change_curvature_is_continuous_at_joints(path: LaneChange) -> None:
    joints = np.array(path.joints)
    np.testing.assert_allclose(
        path.curvature(joints), [0.0, 0.0, path.kmax, -path.kmax, 0.0], atol=1e-12 * path.kmax
    )
    d = 1e-9 * path.total_length
    for f, tol in ((path.curvature, 1e-6 * path.kmax), (path.heading, 1e-9)):
        np.testing.assert_allclose(f(joints - d), f(joints + d), atol=tol)
    assert path.heading(path.lead_in + path.length / 2) == pytest.approx(path.kmax * path.length / 4)


def _round_trip(path: Path, rng: np.random.Generator, n: int = 200) -> None:
    a, b = span(path)
    s = rng.uniform(a, b, n)
    eps = rng.uniform(-0.5, 0.5, n) * min(path.max_feasible_lateral_error(), 5.0)
    x, y = path.point(s)
    nx, ny = path.normal(s)
    px, py = x + eps * nx, y + eps * ny
    if isinstance(path, Circle):  # one lap is one arc length: without a hint, s in [0, lap)
        s_global = np.mod(s, path.total_length)
        s_global = np.where(np.isclose(s_global, path.total_length), 0.0, s_global)
    else:
        s_global = s
    for hint, expected in ((None, s_global), (s + rng.uniform(-0.05, 0.05, n), s)):
        s2, eps2 = path.project(px, py, hint)  # vectorised
        d = np.abs(s2 - expected)
        if isinstance(path, Circle):
            d = np.minimum(d, np.abs(d - path.total_length))  # s = 0 and s = lap are the same
        assert d.max() < 1e-9 and np.abs(eps2 - eps).max() < 1e-9
        for i in range(0, n, 20):  # scalar calls give floats, same answers
            si, ei = path.project(px[i], py[i], None if hint is None else hint[i])
            assert isinstance(si, float) and isinstance(ei, float)
            assert si == pytest.approx(s2[i], abs=1e-9) and ei == pytest.approx(eps2[i], abs=1e-9)


@pytest.mark.parametrize("path", PATHS, ids=IDS)
def test_projection_round_trip(path: Path) -> None:
    _round_trip(path, np.random.default_rng(1))


def test_projection_shapes_and_hints_follow_the_previous_sample() -> None:
    path = LaneChange(2.0, 12.0)
    s = np.linspace(-1.0, 20.0, 24).reshape(4, 6)
    x, y = path.point(s)
    s2, eps2 = path.project(x, y)
    assert s2.shape == eps2.shape == (4, 6)
    np.testing.assert_allclose(s2, s, atol=1e-9)
    prev = -1.0  # a driver loop: each step hinted by the previous one
    for si in np.linspace(-1.0, 20.0, 2001):
        px, py = path.point(si)
        prev, eps = path.project(px, py, s_hint=prev)
        assert prev == pytest.approx(si, abs=1e-9) and abs(eps) < 1e-9
    state = path.path_state(*path.point(7.0), psi=path.heading(7.0) + 2 * math.pi + 0.1)
    assert state.s == pytest.approx(7.0) and state.heading_error == pytest.approx(0.1)


def test_circle_laps_and_right_turn() -> None:
    c = Circle(-2.0)
    assert c.curvature(1.0) == -0.5 and c.max_feasible_lateral_error() == 2.0
    assert c.point(math.pi)[1] == pytest.approx(-2.0)  # half a lap: 2 |R| to the right
    lap = c.total_length
    x, y = c.point(2 * lap + 1.0)
    assert c.project(x, y, s_hint=2 * lap)[0] == pytest.approx(2 * lap + 1.0)
    assert c.project(x, y)[0] == pytest.approx(1.0)
    assert c.heading(lap) == pytest.approx(-2 * math.pi)  # not wrapped
    assert c.project(0.0, -1.5)[1] == pytest.approx(-1.5)


def test_wrap_angle() -> None:
    a = np.array([-math.pi, math.pi, 3 * math.pi, -3 * math.pi, 0.0, -1e-20, 7.0, -7.0])
    w = wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert wrap_angle(-math.pi) == math.pi and isinstance(wrap_angle(1.0), float)
    assert wrap_angle(-1e-20) == -1e-20 and wrap_angle(2 * math.pi + 1e-3) == pytest.approx(1e-3)
    assert wrap_angle(np.array([1e-20]))[0] == 1e-20


@settings(max_examples=40, deadline=None)
@given(
    ratio=st.floats(0.001, 0.59),
    length=st.floats(0.5, 100.0),
    lead_in=st.floats(0.0, 10.0),
    u=st.floats(-0.2, 1.2),
    e=st.floats(-0.5, 0.5),
    seed=st.integers(0, 2**32 - 1),
)
def test_lane_change_properties(
    ratio: float, length: float, lead_in: float, u: float, e: float, seed: int
) -> None:
    path = LaneChange(ratio * length, length, lead_in)
    assert path.point(path.total_length)[1] == pytest.approx(ratio * length, abs=1e-9)
    assert 0.0 <= path.heading(path.lead_in + length / 2) <= math.pi / 2
    s = lead_in + u * length
    eps = e * min(path.max_feasible_lateral_error(), 5.0)
    (x, y), (nx, ny) = path.point(s), path.normal(s)
    for hint in (None, s + 0.01 * length):
        s2, eps2 = path.project(x + eps * nx, y + eps * ny, hint)
        assert s2 == pytest.approx(s, abs=1e-9) and eps2 == pytest.approx(eps, abs=1e-9)
    _round_trip(path, np.random.default_rng(seed), n=20)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: LaneChange(0.0, 10.0), r"offset = 0\.0 is invalid; expected a positive"),
        (lambda: LaneChange(-1.0, 10.0), r"offset = -1\.0 is invalid"),
        (lambda: LaneChange(math.nan, 10.0), r"offset = nan is invalid"),
        (lambda: LaneChange(1.0, 0.0), r"length = 0\.0 is invalid; expected a positive"),
        (lambda: LaneChange(1.0, math.inf), r"length = inf is invalid"),
        (lambda: LaneChange(1.0, "x"), r"length = 'x' is not a number"),
        (lambda: LaneChange(1.0, 10.0, -0.5), r"lead_in = -0\.5 is invalid; expected a non-neg"),
        (lambda: LaneChange(1.0, 10.0, math.nan), r"lead_in = nan is invalid"),
        (lambda: LaneChange(6.0, 10.0), r"offset = 6\.0 is too large for length = 10\.0.*pi/2"),
        (lambda: Circle(0.0), r"radius = 0\.0 is invalid; expected a nonzero finite radius"),
        (lambda: Circle(math.inf), r"radius = inf is invalid"),
        (lambda: Circle(1.0, origin=(0.0,)), r"origin = \(0\.0,\) is invalid"),
        (lambda: StraightLine(heading=math.nan), r"heading = nan is invalid"),
        (lambda: LaneChange(1.0, 10.0).project(math.nan, 0.0), r"x = nan is invalid"),
        (lambda: LaneChange(1.0, 10.0).project([0.0, 1.0], [0.0, math.inf]), r"y\[1\] = inf is invalid"),
        (lambda: LaneChange(1.0, 10.0).curvature(math.inf), r"s = inf is invalid"),
    ],
)
def test_invalid_inputs_are_named(make: object, match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        make()  # type: ignore[operator]


def test_max_offset_is_the_feasibility_limit() -> None:
    limit = LaneChange.max_offset(10.0)
    path = LaneChange(limit, 10.0)  # peak heading exactly pi/2
    assert path.heading(path.lead_in + 5.0) == pytest.approx(math.pi / 2)
    assert path.point(path.total_length)[1] == pytest.approx(limit, abs=1e-9)
    with pytest.raises(InvalidInputError, match="too large"):
        LaneChange(limit * (1 + 1e-9), 10.0)


@pytest.mark.parametrize("path", [LaneChange(1.0, 10.0), Circle(2.0), StraightLine(0.3)])
def test_locate_is_path_state_for_one_point(path):
    rng = np.random.default_rng(5)
    s_prev = 0.5
    for s in np.linspace(0.5, 9.0, 40):
        x, y = path.point(s)
        nx, ny = path.normal(s)
        e = rng.uniform(-0.2, 0.2)
        psi = rng.uniform(-4, 4)
        fast = path.locate(x + e * nx, y + e * ny, psi, s_prev)
        ref = path.path_state(x + e * nx, y + e * ny, psi, s_prev)
        assert np.allclose(fast, ref, rtol=0, atol=1e-12)
        s_prev = fast.s
