"""Stability study: critical speeds, the analytic lines, MuJoCo-identified rates, the chart."""

from __future__ import annotations

import numpy as np
import pytest

from analytic.params import TABLE_1
from unicycle_mj.identify import FREE_SPEEDS
from unicycle_mj.studies.stability import StabilityResult, log_stability, stability_report
from unicycle_mj.view.readback import read_rrd
from unicycle_mj.view.sinks import file_recording


@pytest.fixture(scope="module")
def report() -> StabilityResult:
    return stability_report(mujoco=True, speeds=(0.5, 1.0, 1.15, 2.0, 5.0))


def test_analytic_only():
    r = stability_report(mujoco=False)
    assert r.mujoco is None
    d = r.as_dict()
    assert {"critical_speed", "critical_speed_formula", "analytic"} <= set(d)
    assert "critical_speed_mujoco" not in d and "mujoco" not in d
    assert r.critical_speed == pytest.approx(TABLE_1.critical_speed, rel=1e-9)
    assert r.critical_speed == pytest.approx(1.2130, abs=1e-4)
    an = r.analytic
    assert np.shape(an.real) == np.shape(an.imag) == (len(an.speeds), 5)
    for v, g in zip(an.speeds, an.max_growth_rate, strict=True):
        if v < 0.99 * r.critical_speed:
            assert g > 0.1
        elif v > 1.01 * r.critical_speed:
            assert abs(g) < 1e-6


def test_mujoco_column(report):
    vc = report.critical_speed
    mj = report.mujoco
    assert mj is not None
    assert mj.critical.critical_speed_mujoco == pytest.approx(vc, rel=0.02)
    assert mj.critical.relative_error < 0.02
    assert mj.speeds == [0.5, 1.0, 1.15, 2.0, 5.0]
    rows = zip(mj.speeds, mj.growth_rate, mj.growth_rate_tilt_fit, mj.growth_rate_analytic,
               strict=True)  # fmt: skip
    for v, g, gt, ga in rows:
        if v < vc:
            assert g == pytest.approx(ga, rel=0.01)
            assert gt == pytest.approx(ga, rel=0.01)
        else:
            assert abs(g) < 0.01
            assert gt is None
    assert np.shape(mj.real) == (5, 4)
    d = report.as_dict()
    assert d["critical_speed_mujoco"] == mj.critical.critical_speed_mujoco
    assert d["mujoco"]["growth_rate"] == mj.growth_rate
    runs = d["mujoco"]["critical_speed_runs"]
    assert [r["speed"] for r in runs] == list(FREE_SPEEDS)
    # the identification runs stop at the end of the linear range, or run their full length
    assert {r["status"] for r in runs} <= {"ok", "stopped"}
    assert "stopped" in {r["status"] for r in runs}
    # 1.15 m/s is one of FREE_SPEEDS: identified once, the same run in both lists
    assert mj.critical.runs[FREE_SPEEDS.index(1.15)] is mj.identifications[2]
    assert [r.speed for r in mj.critical.runs] == list(FREE_SPEEDS)


def test_format_and_log(report, tmp_path):
    assert "MuJoCo" in report.text()
    rrd = tmp_path / "stability.rrd"
    with file_recording(rrd) as rec:
        log_stability(report, rec)
    data = read_rrd(rrd)
    an = report.analytic
    re_sorted = np.sort(np.asarray(an.real, dtype=float), axis=1)[:, ::-1]
    for k in range(re_sorted.shape[1]):  # every analytic line, value by value
        np.testing.assert_array_equal(
            data[f"/stability/real/analytic/{k}"]["Scalars:scalars"], re_sorted[:, k]
        )
    mj = np.asarray(report.mujoco.real, dtype=float)
    np.testing.assert_array_equal(data["/stability/real/mujoco/0"]["Scalars:scalars"], mj[:, 0])
    assert "/stability/summary" in data


def test_tilt_fit_computes_each_point_once(monkeypatch):
    """`fit_tilt_signal`'s Nelder-Mead, short of its tolerances on samples with a mode outside
    its model, evaluates its collapsed simplex again until maxiter (~15,000 evaluations): the
    memo computes each point once (the same deterministic residual, so the same fit)."""
    from types import SimpleNamespace

    from unicycle_mj import identify

    t = np.linspace(0.0, 3.0, 200)
    sq, om = 1.5, 12.0  # lambda^2 [1/s^2] of a growing pair, the fast oscillation [rad/s]
    # a 1 % mode outside the fit's model, as MuJoCo's samples have: the fit runs to maxiter
    tilt = 1e-3 * (np.cosh(np.sqrt(sq) * t) + np.sin(om * t) + 0.01 * np.sin(37.0 * t))
    run = SimpleNamespace(time=t, state=SimpleNamespace(tilt=tilt))
    points: list[tuple[float, float | None]] = []
    residual = identify._tilt_residual

    def counted(a: float, w: float | None, *rest):
        points.append((a, w))
        return residual(a, w, *rest)

    monkeypatch.setattr(identify, "_tilt_residual", counted)
    assert identify.fit_tilt_signal(run) == pytest.approx((sq, om), rel=1e-3)
    assert 100 < len(points) == len(set(points))  # each point computed once
