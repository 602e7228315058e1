"""The simulator registry: every path type flown on every registered model, within the
tolerances measured for it (`unicycle_mj.targets`, `python -m unicycle_mj.targets`)."""

from __future__ import annotations

import numpy as np
import pytest

from analytic.errors import InvalidInputError
from analytic.paths import PATH_TYPES
from unicycle_mj.comparison import run_models
from unicycle_mj.simulators import REFERENCE, SIMULATORS, Simulator, check_models, register
from unicycle_mj.targets import PATH_TYPE_TOLERANCES, path_type_cases

CASES = path_type_cases()
MODELS = SIMULATORS.available()
"""Every registered model whose optional extra is installed (the others say why)."""


def test_every_path_type_has_a_case_and_every_tolerance_a_model():
    assert set(PATH_TYPE_TOLERANCES) <= set(SIMULATORS) - {REFERENCE}
    for cases in PATH_TYPE_TOLERANCES.values():
        assert set(CASES) == set(PATH_TYPES) == set(cases)


@pytest.fixture(scope="module")
def comparisons():
    return {kind: run_models(sc, models=tuple(MODELS)) for kind, sc in CASES.items()}


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(PATH_TYPES))
def test_every_model_flies_every_path_type(comparisons, kind):
    c = comparisons[kind]
    assert c.models[0] == REFERENCE and set(c.models) == set(MODELS)
    for name, tr in c.runs.items():
        assert tr.status.ok, (name, tr.status)
        assert tr.model == name
        np.testing.assert_array_equal(tr.time, c.runs[REFERENCE].time)
    for name, dev in c.deviations.items():
        for signal, tol in PATH_TYPE_TOLERANCES.get(name, {}).get(kind, {}).items():
            assert dev.signals[signal].max_abs <= tol, (kind, name, signal)
    rep = c.report()
    assert rep["scenario"]["path"]["type"] == kind
    assert set(rep["deviation"]) == set(MODELS) - {REFERENCE}


def test_registry_contract():
    for name, sim in SIMULATORS.items():
        assert isinstance(sim, Simulator) and sim.name == name and sim.description
    with pytest.raises(ValueError, match="already registered"):
        register(SIMULATORS["mujoco"])
    with pytest.raises(InvalidInputError, match="'bullet' is unknown; expected one of analytic"):
        check_models(["analytic", "bullet"])
    with pytest.raises(InvalidInputError, match="given twice"):
        check_models(["mujoco", "mujoco"])


def test_a_third_simulator_is_one_registration(monkeypatch):
    """A new model plugs in by registering: run_models, the report and the deviations take it."""
    import unicycle_mj.simulators as registry

    def shifted(scenario, controller, settings):
        tr = SIMULATORS["analytic"].simulate(scenario, controller)
        from dataclasses import replace

        return replace(tr, model="shifted", path=tr.path._replace(
            lateral_error=tr.path.lateral_error + settings))

    monkeypatch.setitem(
        registry.SIMULATORS, "shifted", Simulator("shifted", shifted, lambda: 1e-3, "a test")
    )
    c = run_models(CASES["lane_change"], models=("analytic", "shifted"))
    assert c.deviations["shifted"].signals["lateral_error"].max_abs == pytest.approx(1e-3)
    assert c.report()["models"]["shifted"]["status"] == "ok"


def test_mujoco_runs_share_one_compiled_model_and_match_a_fresh_compile(tmp_path):
    """The registry reuses the compiled packaged model per (params, settings); a run on it is
    the run on a model compiled for it alone, and a user's MJCF file is compiled every time."""
    import shutil
    from dataclasses import replace

    from analytic.controllers import default_controller
    from unicycle_mj.sim.model import DEFAULT_MJCF, DEFAULT_SETTINGS, compiled_model
    from unicycle_mj.sim.simulate import simulate

    sc = CASES["lane_change"]
    ctrl = default_controller(sc)
    SIMULATORS["mujoco"].simulate(sc, ctrl, DEFAULT_SETTINGS)
    shared = SIMULATORS["mujoco"].simulate(sc, ctrl, DEFAULT_SETTINGS)  # on a used model
    model = compiled_model(sc.params, DEFAULT_SETTINGS)
    assert compiled_model(sc.params, replace(DEFAULT_SETTINGS)) is model  # equal settings
    assert compiled_model(sc.params, replace(DEFAULT_SETTINGS, friction=0.5)) is not model
    fresh = simulate(sc, ctrl, DEFAULT_SETTINGS)
    np.testing.assert_array_equal(shared.force, fresh.force)
    np.testing.assert_array_equal(np.array(shared.state), np.array(fresh.state))
    np.testing.assert_array_equal(np.array(shared.reaction), np.array(fresh.reaction))
    own = tmp_path / "unicycle.xml"
    shutil.copy(DEFAULT_MJCF, own)
    before = compiled_model.cache_info()
    SIMULATORS["mujoco"].simulate(sc, ctrl, replace(DEFAULT_SETTINGS, mjcf=str(own)))
    assert compiled_model.cache_info() == before
