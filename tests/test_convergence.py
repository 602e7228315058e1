"""Convergence study: quick levels, both control modes, tolerances, the hold's own effect."""

from __future__ import annotations

import math

import numpy as np
import pytest

from unicycle_mj.studies.convergence import (
    MODES,
    SIGNALS,
    ConvergenceResult,
    convergence_study,
    format_convergence,
    log_convergence,
    observed_orders,
)
from unicycle_mj.targets import (
    MEASURED_DEFAULT,
    PRESET_TARGETS,
    TARGETS,
    TOLERANCES,
    tolerance_from,
)
from unicycle_mj.view.readback import read_rrd
from unicycle_mj.view.sinks import file_recording


@pytest.fixture(scope="module")
def slow(quick_study) -> ConvergenceResult:
    """The quick study (both presets; paper-slow's part is the run of presets=("paper-slow",)
    value for value): the session's, which the contract test checks."""
    return quick_study("convergence")


@pytest.fixture(scope="module")
def fast() -> ConvergenceResult:
    return convergence_study(levels=(1e-3, 5e-4), presets=("paper-fast",), quick=True)


def test_tolerances_follow_from_the_measurement():
    for mode, presets in MEASURED_DEFAULT.items():
        assert set(presets) == {"paper-slow", "paper-fast"}
        for name, measured in presets.items():
            for s in SIGNALS:
                tol = TOLERANCES[mode][name][s]
                assert tol == tolerance_from(measured[s], s)
                # a margin of 2.5x, or the target where 3x would pass it
                assert tol >= min(2.5 * measured[s], PRESET_TARGETS.get(s, math.inf))
            for s, target in PRESET_TARGETS.items():
                assert measured[s] <= TOLERANCES[mode][name][s] <= target <= TARGETS[s]


def test_observed_orders():
    assert observed_orders([4.0, 2.0, 1.0], [2e-3, 1e-3, 5e-4]) == pytest.approx([1.0, 1.0])
    assert observed_orders([4.0, 1.0], [4.0, 2.0]) == pytest.approx([2.0])
    assert observed_orders([1.0, 0.0], [2.0, 1.0]) == [None]


@pytest.mark.parametrize("mode", MODES)
def test_slow_sits_on_the_contact_geometry_floor(slow, mode):
    pr = slow.preset(mode, "paper-slow")
    tied = pr.sweeps["tied"]
    assert tied.levels == [2e-3, 1e-3, 5e-4]
    # neither dt nor tc (tied) lowers it: orders ~0 (measured 0.03, -0.18 continuous)
    assert all(o is not None and abs(o) < 0.3 for o in tied.orders["lateral_error"])
    assert tied.floor["lateral_error"].reached
    assert all(r.status == "ok" for r in tied.rows)
    assert pr.limit.limited_by == "contact_geometry"
    assert pr.default is not None
    for s in SIGNALS:
        assert pr.default[s] == pytest.approx(MEASURED_DEFAULT[mode]["paper-slow"][s], rel=0.01)
    assert pr.within_tolerances is not None and all(pr.within_tolerances.values())
    assert pr.within_targets is not None and all(pr.within_targets.values())


@pytest.mark.parametrize("mode", MODES)
def test_fast_is_limited_by_the_contact_softness(fast, mode):
    pr = fast.preset(mode, "paper-fast")
    assert pr.default is not None
    for s in SIGNALS:
        assert pr.default[s] == pytest.approx(MEASURED_DEFAULT[mode]["paper-fast"][s], rel=0.01)
    # first order in the contact time constant (tied to dt: 0.94 measured), dt alone nothing
    tied = pr.sweeps["tied"].orders
    tc = pr.sweeps["timeconst"].orders
    dt = pr.sweeps["timestep"].orders
    for s in ("lateral_error", "heading_error", "tilt"):
        assert tied[s][0] == pytest.approx(1.0, abs=0.15)
        assert tc[s][0] == pytest.approx(1.0, abs=0.15)
        assert dt[s][0] is not None and abs(dt[s][0]) < 0.1
    assert pr.limit.limited_by == "contact_timeconst"
    assert pr.within_tolerances is not None and all(pr.within_tolerances.values())
    assert pr.within_targets is not None and all(pr.within_targets.values())


def test_the_hold_itself_is_first_order(fast):
    """Analytic held (T = dt) against analytic continuous: what the old comparison of a held
    MuJoCo with a continuous analytic model measured (0.25 mm, 0.37 mrad at 1 ms)."""
    tied = fast.preset("held", "paper-fast").sweeps["tied"]
    row = tied.rows[0]
    assert row.timestep == 1e-3
    assert row.hold_effect is not None and tied.orders_hold_effect is not None
    assert row.hold_effect["lateral_error"] == pytest.approx(2.5e-4, rel=0.05)
    assert row.hold_effect["heading_error"] == pytest.approx(3.7e-4, rel=0.05)
    assert tied.orders_hold_effect["lateral_error"][0] == pytest.approx(1.0, abs=0.05)
    # 50x the deviation that is left when both models hold u alike
    assert row.hold_effect["lateral_error"] > 40 * row.deviation["lateral_error"]
    # the continuous rows have no hold of their own
    assert fast.preset("continuous", "paper-fast").sweeps["tied"].orders_hold_effect is None


def test_format_and_log(slow, tmp_path):
    text = format_convergence(slow)
    assert "paper-slow" in text and "(tied)" in text and "TOLERANCES" in text
    assert "control continuous" in text and "control held" in text
    rrd = tmp_path / "conv.rrd"
    with file_recording(rrd) as rec:
        log_convergence(slow, rec)
    data = read_rrd(rrd)
    assert "paper-slow" in str(data["/convergence/table"])
    n_series = 0
    for mode, name, pr in slow.each():
        for sweep, sw in pr.sweeps.items():
            for s in SIGNALS:
                got = data[f"/convergence/{mode}/{name}/{sweep}/{s}"]["Scalars:scalars"]
                want = np.log10([r.deviation[s] for r in sw.rows])
                np.testing.assert_array_equal(got, want)
                n_series += 1
    assert n_series >= 2 * len(SIGNALS)  # both modes


def test_json_layout(slow):
    """The JSON keeps its layout: keys in order, the hold's effect only where it was measured."""
    d = slow.as_dict()
    assert list(d) == [
        "levels", "timestep_fixed", "timeconst_fixed", "half_thickness_levels", "quick", "modes",
        "targets", "tolerances", "tolerance_margin", "runtime_s",
    ]  # fmt: skip
    pr = d["modes"]["held"]["presets"]["paper-slow"]
    assert list(pr) == ["sweeps", "default", "within_tolerances", "within_targets", "limit"]
    assert list(pr["limit"]) == ["timestep", "levels", "limited_by", "text"]
    tied = pr["sweeps"]["tied"]
    assert list(tied) == [
        "description", "parameter", "levels", "rows", "orders", "floor", "orders_hold_effect",
    ]  # fmt: skip
    assert list(tied["floor"]["tilt"]) == ["min", "at_level", "last_order", "reached"]
    assert list(tied["rows"][0]) == [
        "timestep", "timeconst", "half_thickness", "deviation", "slip_max", "status", "runtime_s",
        "hold_effect",
    ]  # fmt: skip
    assert "hold_effect" not in pr["sweeps"]["timestep"]["rows"][0]
    cont = d["modes"]["continuous"]["presets"]["paper-slow"]["sweeps"]["tied"]
    assert "orders_hold_effect" not in cont and "hold_effect" not in cont["rows"][0]
    assert d["modes"]["continuous"]["presets"]["paper-slow"]["limit"]["text"] == (
        slow.preset("continuous", "paper-slow").limit.text
    )
