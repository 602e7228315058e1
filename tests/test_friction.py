"""Friction: MuJoCo's contact force against the analytic ground reaction on the presets, the slip
onset bracketed by bisection (on a short run), --friction reaching MuJoCo, bad values refused."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from analytic.errors import InvalidInputError
from analytic.presets import PRESETS, preset
from analytic.scenario import ControlMode
from analytic.trajectory import Status, Trajectory
from helpers import in_process
from unicycle_mj.deviation import REACTION_SETTLE, REACTION_SIGNALS
from unicycle_mj.report import dumps
from unicycle_mj.scenario_file import build, override, preset_spec, read_spec
from unicycle_mj.sim.model import DEFAULT_SETTINGS
from unicycle_mj.sim.simulate import simulate as simulate_mujoco
from unicycle_mj.studies import STUDIES
from unicycle_mj.studies.friction import (
    MU_FLOOR,
    ONSET_TARGET,
    SLIP_THRESHOLD,
    Trial,
    find_onset,
    friction_run,
    log,
    run,
    trial,
)
from unicycle_mj.studies.sweep import grid
from unicycle_mj.targets import MEASURED_REACTION, REACTION_TARGETS, REACTION_TOLERANCES
from unicycle_mj.view.readback import read_rrd
from unicycle_mj.view.sinks import file_recording

MODES = {"continuous": ControlMode(), "held": ControlMode("held", 1e-3)}


@pytest.fixture(scope="module")
def all_runs(preset_runs):
    assert {mode for _, mode in preset_runs} == set(MODES)
    return preset_runs


@pytest.fixture(scope="module")
def runs(all_runs):
    """The default control mode (continuous), by preset."""
    return {name: all_runs[(name, "continuous")] for name in PRESETS}


# ----------------------------------------------------------------------------- contact force
@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("name", sorted(PRESETS))
@pytest.mark.parametrize("signal", sorted(REACTION_SIGNALS))
def test_contact_force_deviation_within_tolerance(all_runs, name, mode, signal):
    """Tolerances: 3x the values `unicycle-mj friction` measured (targets.MEASURED_REACTION),
    in each control mode, the law applied alike on both models."""
    dev = all_runs[(name, mode)].deviations["mujoco"].signals[signal].max_abs
    measured = MEASURED_REACTION[mode][name][signal]
    assert dev <= REACTION_TOLERANCES[mode][name][signal], (dev, measured)
    assert dev == pytest.approx(measured, rel=0.1)


@pytest.mark.parametrize("mode", sorted(MODES))
@pytest.mark.parametrize("name", sorted(PRESETS))
def test_contact_force_within_the_relative_targets(all_runs, name, mode):
    c = all_runs[(name, mode)]
    a, b = c.runs["analytic"].reaction, c.runs["mujoco"].reaction
    dev = c.deviations["mujoco"].signals
    peak = float(np.max(a.tangential))
    assert dev["normal_force"].max_abs <= REACTION_TARGETS["normal_force"] * np.max(a.normal)
    for k in ("longitudinal_force", "lateral_force"):
        assert dev[k].max_abs <= REACTION_TARGETS[k] * peak
    # mu_required of both models: the same peak at the same sample (measured 2e-6 relative apart, fast)
    fa, fb = c.runs["analytic"].friction_summary(), c.runs["mujoco"].friction_summary()
    assert fb["mu_required"] == pytest.approx(fa["mu_required"], rel=1e-3)
    assert fb["mu_required_time"] == fa["mu_required_time"]
    # the series is whole: MuJoCo's contact starts unloaded (N = 0 at t = 0), which the
    # metrics skip (deviation.REACTION_SETTLE); by then it has settled to 0.02 %
    assert b.normal[0] == 0.0
    d = c.deviations["mujoco"].series["normal_force"]
    assert abs(d[0]) == pytest.approx(a.normal[0])
    late = c.deviations["mujoco"].time >= REACTION_SETTLE
    assert np.max(np.abs(d[late])) == dev["normal_force"].max_abs


def test_recording_the_contact_force_leaves_the_trajectory_bit_identical(monkeypatch):
    import mujoco

    import unicycle_mj.sim.contact as contact
    import unicycle_mj.sim.simulate as sim
    from analytic.reaction import GroundReaction

    sc = dataclasses.replace(preset("paper-fast"), duration=1.0)
    with_force = [simulate_mujoco(sc, loop=loop) for loop in ("compiled", "python")]

    # no force read: plain mj_step where the loop splits it (the C split is checked against
    # mj_step in tests/test_compiled.py), no reaction at the last sample
    def plain(m, d, reader=None):
        mujoco.mj_step(m, d)
        return GroundReaction(0.0, 0.0, 0.0)

    monkeypatch.setattr(sim, "split_step", plain)
    monkeypatch.setattr(contact.ContactReader, "reaction", lambda self, data: (0.0, 0.0, 0.0))
    without = simulate_mujoco(sc, loop="python")
    for tr in with_force:
        for x, y in zip(tr.state, without.state, strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(tr.force, without.force)
        assert np.any(tr.reaction.normal > 0) and not np.any(without.reaction.normal)


def test_a_model_without_reaction_gives_null_deviations(runs):
    from unicycle_mj.deviation import compare

    a = runs["paper-slow"].runs["analytic"]
    bare = dataclasses.replace(a, reaction=None)
    dev = compare(a, bare)
    assert all(math.isnan(dev.signals[k].max_abs) for k in REACTION_SIGNALS)
    assert json.loads(dumps(dev.as_dict()))["normal_force"]["max_abs"] is None
    assert dev.signals["lateral_error"].max_abs == 0.0
    assert bare.friction_summary()["mu_required"] is None


# ----------------------------------------------------------------------------- slip onset
def test_find_onset_brackets_a_known_threshold():
    calls = []

    def run_at(mu: float) -> Trial:
        calls.append(mu)
        ok = mu >= 0.3
        return Trial(mu, "ok", None, 0.0 if ok else 1.0, None if ok else 1.0, ok)

    onset = find_onset(run_at, 0.28, 1.0, rtol=0.005)
    lo, hi = onset.bracket
    assert lo < 0.3 <= hi and hi / lo - 1 <= 0.005 and onset.mu == hi
    assert len(calls) == len(set(calls))  # no mu run twice
    assert [t.mu for t in onset.trials] == sorted(t.mu for t in onset.trials)
    # a known trial is reused, not rerun
    calls.clear()
    find_onset(run_at, 0.28, 1.0, known=[run_at(1.0)])
    assert calls.count(1.0) == 1
    # slipping at the model's own friction: no onset; rolling down to the floor: none found
    assert find_onset(lambda mu: Trial(mu, "fell", 1.0, 2.0, 0.5, False), 0.2, 1.0).mu is None
    never = find_onset(lambda mu: Trial(mu, "ok", None, 0.0, None, True), 0.0, 1.0)
    assert never.bracket[0] is None and never.mu < 4 * MU_FLOOR


def test_trial_classifies_slip_and_failure():
    t = np.arange(4) * 0.01
    tr = Trajectory("mujoco", t, None, None, np.zeros(4), np.zeros((4, 2)),
                    extras={"slip_speed": np.array([0.0, 1e-5, 2e-3, 1e-5])})
    s = trial(0.2, tr, SLIP_THRESHOLD)
    assert not s.completed and s.slip_time == 0.02 and s.max_slip_speed == 2e-3
    tr.extras["slip_speed"] = np.array([0.0, 1e-5, np.nan, 1e-5])
    assert not trial(0.2, tr, SLIP_THRESHOLD).completed  # NaN counts as slipping
    tr.extras["slip_speed"] = np.full(4, 1e-5)
    assert trial(0.2, tr, SLIP_THRESHOLD).completed
    fell = dataclasses.replace(tr, status=Status("fell", 0.03, "fell"))
    assert not trial(0.2, fell, SLIP_THRESHOLD).completed


@pytest.fixture(scope="module")
def short_run():
    """paper-fast cut at 2.8 s (its friction peak is at 2.60 s): the study's run, quick."""
    spec = override(preset_spec("paper-fast"), {"duration": 2.8})
    return friction_run(build(spec, "test"), rtol=0.02)


def test_slip_onset_is_bracketed_near_mu_required(short_run):
    r = short_run
    lo, hi = r.slip_onset_bracket
    assert lo is not None and hi is not None and hi / lo - 1 <= 0.02
    by_mu = {t.mu: t for t in r.trials}
    assert by_mu[hi].completed and not by_mu[lo].completed
    assert by_mu[lo].max_slip_speed > SLIP_THRESHOLD
    # measured: mu_required 0.1818 at 2.60 s, onset 0.1818 (+0.0 %, full run and rtol 0.5 %)
    assert r.mu_required == pytest.approx(0.1818, abs=5e-4)
    assert abs(r.onset_vs_required) <= ONSET_TARGET
    assert r.within_targets == {
        "normal_force": True, "longitudinal_force": True, "lateral_force": True,
        "slip_onset": True,
    }
    # completing means slip below the threshold and status ok, whatever mu
    for t in r.trials:
        assert t.completed == (t.status == "ok" and t.max_slip_speed <= SLIP_THRESHOLD)
    # well below the onset MuJoCo slides (measured at 0.8 mu_required: 1.3 m/s from t = 1.25 s;
    # over the whole preset it falls at 3.58 s, after this cut)
    lowest = r.trials[0]
    assert lowest.mu < 0.85 * r.mu_required and lowest.max_slip_speed > 0.5


def test_study_json_and_rerun(short_run, tmp_path):
    from unicycle_mj.studies.friction import FrictionResult

    result = FrictionResult((short_run,), (), SLIP_THRESHOLD, 0.02, 0.0)
    rep = json.loads(dumps(result.as_dict()))
    r0 = rep["runs"][0]
    for key in ("mu_required", "mu_required_time", "slip_onset_mu", "slip_onset_bracket",
                "contact_force_deviation", "contact_force_relative", "below_onset", "trials"):
        assert key in r0, key
    assert set(r0["contact_force_deviation"]) == {*REACTION_SIGNALS, "tangential_force"}
    assert rep["slip_threshold"] == SLIP_THRESHOLD
    assert r0["control"] == {"mode": "continuous", "period": None, "delay": 0.0}
    assert "slip onset mu" in result.text()
    rrd = tmp_path / "f.rrd"
    with file_recording(rrd) as rec:
        log(result, rec)
    data = read_rrd(rrd)
    assert len(short_run.shown) == 3  # the lowest mu tried, below and at the onset
    for c in short_run.shown:
        mu = c.settings["mujoco"].friction
        tr = c.runs["mujoco"]
        hits = [e for e in data if e.endswith("/mujoco/reaction/normal_force")
                and len(data[e]["Scalars:scalars"]) == len(tr)
                and np.array_equal(data[e]["Scalars:scalars"], tr.reaction.normal)]
        assert hits, mu
        cone = [e for e in data if e.endswith("/mujoco/reaction/friction_cone")
                and np.allclose(data[e]["Scalars:scalars"], mu * tr.reaction.normal)]
        assert cone


def test_steady_circles_in_the_study_quick():
    # one circle (quick) on a run that ends at once: the validation part of the study
    spec = override(preset_spec("paper-slow"), {"duration": 0.05})
    result = run([build(spec, "test")], quick=True)
    (c,) = result.circles
    assert c.route_relative < 1e-6 and c.newton_euler_relative < 1e-6
    assert c.mujoco_relative["normal_force"] < 2e-4 and c.mujoco_relative["lateral_force"] < 2e-4


# ----------------------------------------------------------------------------- --friction
@pytest.mark.parametrize("value", ["0", "-0.5", "nan", "inf"])
@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--model", "mujoco", "--preset", "paper-slow"],
        ["compare", "--preset", "paper-slow"],
        ["sweep", "--speeds", "1"],
        ["friction", "--preset", "paper-slow"],
    ],
)
def test_bad_friction_is_refused_in_one_line(command, value, tmp_path, capsys, monkeypatch):
    from unicycle_mj.cli import main

    monkeypatch.chdir(tmp_path)
    assert main([*command, f"--friction={value}", "--json", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "friction = " in lines[0] and "positive finite" in lines[0], err
    assert list(tmp_path.iterdir()) == []


def test_bad_friction_in_a_scenario_file_and_a_sweep(tmp_path):
    from unicycle_mj.scenario_file import to_toml

    f = tmp_path / "s.toml"
    f.write_text(to_toml({**preset_spec("paper-slow"), "mujoco": {"friction": 0.0}}))
    r = in_process("simulate", "--model", "mujoco", "--scenario", str(f), cwd=tmp_path)
    assert r.returncode == 2 and "mujoco: friction = 0.0 is invalid" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    r = in_process("simulate", "--preset", "paper-slow", "--friction", "0.5")
    assert r.returncode == 2 and "--friction 0.5 is a mujoco setting" in r.stderr
    from analytic.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="friction = -0.1 is invalid"):
        grid(preset_spec("paper-slow"), {"mujoco.friction": [0.2, -0.1]})


def test_friction_reaches_mujoco_from_flag_file_and_sweep(tmp_path):
    from unicycle_mj.scenario_file import to_toml

    # below paper-fast's onset (0.18) MuJoCo slips and loses the maneuver (the point mass
    # thrown to the end of the axle on its way to the fall); the default (1) rolls
    r = in_process("simulate", "--model", "mujoco", "--preset", "paper-fast", "--friction", "0.15",
            "--json", "-")
    assert r.returncode == 0, r.stderr[-2000:]
    rep = json.loads(r.stdout)
    assert rep["status"] == "slider_limit" and rep["max_slip_speed"] > SLIP_THRESHOLD
    f = tmp_path / "s.toml"
    f.write_text(to_toml({**preset_spec("paper-fast"), "mujoco": {"friction": 0.15}}))
    man = build(read_spec(f))
    assert man.settings["mujoco"].friction == 0.15
    pts = grid(preset_spec("paper-fast"), {"mujoco.friction": [0.1, 0.3]})
    assert [p.maneuver.settings["mujoco"].friction for p in pts] == [0.1, 0.3]
    assert DEFAULT_SETTINGS.friction == 1.0


def test_friction_is_a_registered_study_with_scenario_flags():
    from unicycle_mj.cli import build_parser

    assert STUDIES["friction"].scenarios
    a = build_parser().parse_args(["friction", "--preset", "paper-fast", "--friction", "0.3",
                                   "--quick"])
    assert a.preset == "paper-fast" and a.friction == 0.3 and a.quick


# ----------------------------------------------------------------------------- Drake


@pytest.mark.needs("drake")
def test_drake_slip_onset_and_contact_force(short_run):
    """Drake's part of the short paper-fast run (2.8 s), bisected as MuJoCo's (rtol 2 %)."""
    from unicycle_mj.studies.friction import model_friction

    man = build(override(preset_spec("paper-fast"), {"duration": 2.8}), "test")
    analytic = short_run.comparison.runs["analytic"]
    dk = model_friction("drake", man, analytic, short_run.mu_required, SLIP_THRESHOLD, 0.02)
    lo, hi = dk.slip_onset_bracket
    assert lo is not None and hi is not None and hi / lo - 1 <= 0.02
    by_mu = {t.mu: t for t in dk.trials}
    assert by_mu[hi].completed and not by_mu[lo].completed
    # measured: onset 0.1844 (bracket 0.1818 .. 0.1844), +1.4 % from the analytic mu_required
    # 0.1818; Drake's own mu_required 0.1823 at 2.60 s; slip at mu = 1: 1.9e-5 m/s
    assert abs(dk.onset_vs_required) <= 0.05
    assert dk.mu_required == pytest.approx(short_run.mu_required, rel=0.01)
    assert by_mu[1.0].max_slip_speed < 1e-4
    # measured contact force, Drake - analytic: N 9.3e-5 of max N, F_lon 6.6e-4 and F_lat 3.0e-3
    # of the peak |F_t|
    measured = {"normal_force": 9.3e-5, "longitudinal_force": 6.6e-4, "lateral_force": 3.0e-3}
    for k, m in measured.items():
        assert dk.relative[k] <= 3 * m, (k, dk.relative[k], m)
    data = json.loads(dumps(dataclasses.replace(short_run, others={"drake": dk}).as_dict()))
    assert list(data["drake"])[:3] == ["friction", "mu_required", "mu_required_time"]
    assert "drake" not in json.loads(dumps(short_run.as_dict()))
    assert "--drake" in [o.flag for o in STUDIES["friction"].options]


def test_a_model_without_a_friction_setting_is_refused_in_one_line():
    from unicycle_mj.studies.friction import friction_settings

    with pytest.raises(InvalidInputError, match="model 'analytic' has no friction setting"):
        friction_settings("analytic")
    assert friction_settings("mujoco").friction > 0
