"""Margins located by runs (unicycle_mj.robustness) and the robustness command: the envelope
rule on runs either side of the linear boundary, the staged bisection on a known threshold, the
JSON's margins against analytic.margins, the charts, bad input."""

import dataclasses
import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from analytic import margins
from analytic.controllers import PolePlacement
from analytic.params import TABLE_1
from analytic.paths import StraightLine
from analytic.scenario import Scenario
from helpers import refused
from unicycle_mj import robustness as rb

SHORT = rb.Window(6.0, 1.5)  # cheap runs; the poles at -8 are gone e^-12 before the windows
LAW = PolePlacement.design(1.0, TABLE_1)
BASE = Scenario(path=StraightLine(), speed=1.0, duration=1.0)
LIN_PM = margins.parameter_margin("point_mass", 1.0, LAW.gains, TABLE_1)


def _verdict(model: str, tilt_limit: float | None = None, **changes: float) -> rb.Verdict:
    sc = rb.perturbed_scenario(BASE, changes, SHORT)
    if tilt_limit is not None:
        sc = dataclasses.replace(sc, tilt_limit=tilt_limit)
    return rb.run_probe(rb.Probe(model, sc, LAW, None, SHORT))


def test_probe_is_straight_rolling_with_a_tilt_rate_kick():
    sc = rb.perturbed_scenario(BASE, {"speed": 1.3, "radius": 0.25}, SHORT)
    x0 = sc.initial_state()
    assert (x0.w1, x0.w2, x0.tilt, x0.w3) == (rb.KICK, 1.3 / 0.25, 0.0, 0.0)
    assert sc.speed == 1.3 and sc.params.radius == 0.25 and sc.t_end == pytest.approx(6.0)
    assert sc.tilt_limit == rb.PROBE_TILT_LIMIT
    held = rb.perturbed_scenario(BASE, {"period": 0.004}, SHORT)
    assert held.control.held and held.control.period == 0.004 and held.sample_dt == 0.004


@pytest.mark.parametrize("side", ["low", "high"])
def test_the_rule_reads_either_side_of_the_linear_boundary(side):
    b = getattr(LIN_PM, side).value
    inward = 1 if side == "low" else -1
    inside = _verdict("analytic", point_mass=b * (1 + inward * 0.01))
    outside = _verdict("analytic", point_mass=b * (1 - inward * 0.01))
    assert inside.stable and inside.growth < 1
    assert not outside.stable and outside.status == "ok"


def test_a_limit_cycle_counts_as_unstable():
    # 3 % beyond the fast pair's boundary the analytic model settles on a bounded oscillation
    # (|w1| about 4 rad/s) whose envelope neither grows nor decays
    v = _verdict("analytic", tilt_limit=1.0, point_mass=LIN_PM.high.value * 1.03)
    assert v.status == "ok" and v.peak > rb.PEAK_LIMIT and not v.stable
    # the probes' own tilt limit ends it as a fall
    v = _verdict("analytic", point_mass=LIN_PM.high.value * 1.03)
    assert v.status == "fell" and not v.stable


def test_the_nominal_decays_on_mujoco():
    v = _verdict("mujoco")
    assert v.stable and v.decay < 1e-6


def _threshold_runner(thresholds: dict[str, float], calls: list[int]):
    """A runner classifying point_mass probes by known thresholds (stable inside)."""

    def run(probes):
        calls.append(len(probes))
        out = []
        for p in probes:
            x = p.scenario.params.point_mass
            ok = thresholds["low"] < x < thresholds["high"]
            out.append(rb.Verdict(ok, "ok", None, None, None))
        return out

    return run


def test_bisection_brackets_known_thresholds_in_stages():
    lin = margins.LinearMargin("point_mass", "kg", 5.0, (0.5, 50.0),
                               margins.Crossing(4.0, "complex", 6.0),
                               margins.Crossing(6.5, "complex", 26.0))
    truth = {"low": 3.1, "high": 6.62}  # low far from its seed: the bracket must widen
    calls: list[int] = []
    found = rb.locate(BASE, LAW, {"point_mass": lin}, ["analytic", "mujoco"], {},
                      _threshold_runner(truth, calls))
    for model in ("analytic", "mujoco"):
        for side in ("low", "high"):
            loc = found["point_mass"][model][side]
            s, u = loc.bracket
            assert loc.found and abs(u - s) <= rb.RTOL * s
            assert min(s, u) <= truth[side] <= max(s, u)
            assert all(ok == (truth["low"] < x < truth["high"]) for x, ok in loc.trials)
    # each stage batches every open bracket: four at the first stage, two values each
    assert calls[0] == 8 and len(calls) < 4 * 12


def test_unbounded_side_is_probed_at_the_search_end():
    lin = margins.LinearMargin("point_mass", "kg", 5.0, (0.5, 50.0), None, None)
    calls: list[int] = []
    found = rb.locate(BASE, LAW, {"point_mass": lin}, ["analytic"], {},
                      _threshold_runner({"low": 0.1, "high": 20.0}, calls))
    low, high = found["point_mass"]["analytic"]["low"], found["point_mass"]["analytic"]["high"]
    assert low.bracket is None and low.found and low.trials == ((0.5, True),)
    assert high.bracket is not None and min(high.bracket) <= 20.0 <= max(high.bracket)


def test_runs_through_an_executor_confirm_the_linear_point_mass_range():
    with ThreadPoolExecutor(2) as ex:
        found = rb.locate(BASE, LAW, {"point_mass": LIN_PM}, ["analytic"], {},
                          rb.executor_runner(ex), SHORT)
    for side in ("low", "high"):
        s, u = found["point_mass"]["analytic"][side].bracket
        assert abs(u - s) <= rb.RTOL * s
        b = getattr(LIN_PM, side).value
        assert min(s, u) * 0.995 <= b <= max(s, u) * 1.005


def test_delay_margin_located_by_runs_where_the_simulators_fly_a_delay():
    """Runs with `ControlMode.delay` bracket the linear delay margin."""
    lin = margins.delay_margin(1.0, LAW.gains, TABLE_1)
    # the delay equation costs ~0.6 s per simulated second: short runs, a 2 % bracket
    with ThreadPoolExecutor(2) as ex:
        found = rb.locate(BASE, LAW, {"delay": lin}, ["analytic"], {},
                          rb.executor_runner(ex), rb.Window(4.0, 1.0), rtol=0.02)
    s, u = found["delay"]["analytic"]["high"].bracket
    assert s < u and abs(u - s) <= 0.02 * s
    assert s * 0.99 <= lin.high.value <= u * 1.01


@pytest.fixture(scope="module")
def slow_report(tmp_path_factory, quick_study):
    """``robustness --preset paper-slow --quick --models analytic`` in-process, once: its
    JSON, text, recording and figure. The command's run is the session's quick study (the
    contract's run, `quick_study`): the study's ``run`` is given it after checking that the
    command asks it for that same run (quick, in this process, the same maneuvers)."""
    import contextlib
    import io

    from unicycle_mj.cli import main
    from unicycle_mj.studies import STUDIES
    from unicycle_mj.studies import robustness as study

    contract = STUDIES["robustness"].quick_options
    assert contract is not None and contract["presets"] == ("paper-slow",)
    expected = study.check(None, jobs=contract["jobs"], models=contract["models"],
                           presets=contract["presets"])
    result = quick_study("robustness")
    asked: list[bool] = []

    def same(m):  # what the run flies (the command's spec also lists its --models; paths
        # compare by identity, their repr by value)
        spec = {k: v for k, v in m.spec.items() if k != "models"}
        settings = {k: v for k, v in m.settings.items() if k in m.models}
        return spec, m.models, repr(m.scenario), settings, m.controller

    def run(maneuvers=None, quick=False, jobs=None, progress=None, models=None,
            presets=study.PAPER_PRESETS):
        asked.append(True)
        assert quick is True and jobs == 1 and models is None
        got = study.check(maneuvers, jobs=jobs, models=models, presets=presets)
        assert [same(m) for m in got] == [same(m) for m in expected]
        return result

    d = tmp_path_factory.mktemp("robustness")
    out, fig, js = d / "r.rrd", d / "r.png", d / "r.json"
    text = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(text):
        mp.setattr(study, "run", run)
        rc = main(["robustness", "--preset", "paper-slow", "--quick", "--models", "analytic",
                   "--jobs", "1", "--json", str(js), "--out", str(out), "--figure", str(fig),
                   "--quiet"])
    assert rc == 0 and asked == [True]
    return json.loads(js.read_text()), text.getvalue(), out, fig


def test_json_margins_have_the_documented_shape_and_the_linear_values(slow_report):
    report, *_ = slow_report
    (run,) = report["runs"]
    m = run["margins"]
    lin = margins.linear_margins(1.0, LAW.gains, TABLE_1)
    assert set(m) == {"delay", "speed", "disc_mass", "point_mass", "radius"}  # continuous
    assert m["delay"]["unit"] == "s" and m["delay"]["linear"]["low"] is None
    assert m["delay"]["linear"]["high"] == pytest.approx(lin.delay.high.value)
    assert m["delay"]["frequency"] == pytest.approx(lin.delay.high.frequency)
    for q in ("speed", "disc_mass", "point_mass", "radius"):
        assert "frequency" not in m[q]
        ours = getattr(lin, q)
        assert m[q]["linear"]["low"] == pytest.approx(ours.low.value)
        assert m[q]["linear"]["high"] == pytest.approx(ours.high.value)
        for side in ("low", "high"):
            stable, unstable = m[q]["models"]["analytic"][side]
            b = getattr(ours, side).value
            assert abs(unstable - stable) <= 0.0101 * stable
            # the analytic model's boundary is the linear one within the bracket's width
            assert min(stable, unstable) * 0.99 <= b <= max(stable, unstable) * 1.01


def test_text_recording_and_figure(slow_report):
    report, text, out, fig = slow_report
    assert "point_mass" in text and "complex pair" in text and "[stable, unstable]" in text
    from PIL import Image

    from unicycle_mj.view.readback import read_rrd

    data = read_rrd(out)

    with Image.open(fig) as im:
        assert im.size[0] > 1000 and np.asarray(im.convert("L")).std() > 10
    charts = report["runs"][0]["charts"]
    assert [c["plane"] for c in charts] == ["delay", "point_mass"]
    pm = charts[1]
    # the linear high boundary at the design speed is the point-mass margin's
    i = int(np.argmin(np.abs(np.array(pm["speeds"]) - 1.0)))
    near = pm["speeds"][i]
    lin = margins.parameter_margin("point_mass", near, LAW.gains, TABLE_1)
    assert pm["curves"]["high boundary"][i] == pytest.approx(lin.high.value / 5.0 - 1)
    assert len(pm["points"]) == 9 and {p["model"] for p in pm["points"]} == {"analytic"}
    assert {p["speed"] for p in pm["points"] if p["value"] == 0.0} >= {1.0}  # the design
    # in Rerun: the curve's finite points (in %) and each grid point under its model and class
    base = "/robustness/paper-slow/point_mass"
    high = [100 * y for y in pm["curves"]["high boundary"] if y is not None]
    assert np.allclose(np.ravel(data[f"{base}/linear/1"]["Scalars:scalars"]), high)
    logged = sum(np.size(v["Scalars:scalars"]) for k, v in data.items()
                 if k.startswith(f"{base}/analytic/"))
    assert logged == 9
    stable = sum(p["stable"] for p in pm["points"])
    assert 0 < stable < 9


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--controller", "pi"], ["'pi'", "static output feedback"]),
        (["--figure", "x.txt"], ["--figure", ".png"]),
        (["--jobs", "0"], ["--jobs", "whole number"]),
        (["--models", "analytic,nosuch"], ["nosuch"]),
        (["--json", ""], ["--json ''", "file name"]),
    ],
)
def test_bad_input_is_one_line_before_any_work(capsys, tmp_path, argv, words, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(rb, "run_probe", lambda p: pytest.fail("a run started"))
    refused(capsys, ["robustness", "--preset", "paper-slow", "--quick", *argv], *words)
    assert not any(tmp_path.iterdir())


def test_a_registry_first_read_from_threads_at_once_is_whole():
    """Thread-pool probes read the simulators' registry concurrently: none may see it empty."""
    import threading

    from unicycle_mj.registry import Registry
    from unicycle_mj.simulators import SIMULATORS

    fresh = Registry(SIMULATORS.group, SIMULATORS.kind)
    start = threading.Barrier(4)

    def read(_):
        start.wait()
        return fresh["analytic"].name

    with ThreadPoolExecutor(4) as ex:
        assert list(ex.map(read, range(4))) == ["analytic"] * 4
