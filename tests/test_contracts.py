"""The registry-wide contracts: the public checkers (`unicycle_mj.checks`) looped over every
registered path type, controller, simulator and study, each entry with its own example, cases and
tolerances; and each checker catching a broken fake (the property it names)."""

from __future__ import annotations

import math
import re
from dataclasses import replace
from typing import Any

import pytest

import unicycle_mj
from analytic.controllers import CONTROLLERS, LinearFeedback, PolePlacement
from analytic.paths import PATH_TYPES, Circle, LaneChange, StraightLine
from helpers import missing
from unicycle_mj.checks import (
    HEADING_TOL,
    CheckError,
    check_controller,
    check_path,
    check_simulator,
    check_study,
    default_cases,
)
from unicycle_mj.simulators import REFERENCE, SIMULATORS, Simulator
from unicycle_mj.studies import STUDIES

# The four registries as mappings name -> entry (a registry type with the same names keeps
# this table: each is one line).
REGISTRIES: dict[str, Any] = {
    "path": PATH_TYPES,
    "controller": CONTROLLERS,
    "simulator": SIMULATORS,
    "study": STUDIES,
}


def entries(kind: str) -> list[str]:
    return sorted(REGISTRIES[kind])


def skip_unavailable(entry: Any) -> None:
    """Skip an entry whose optional extra is missing, with its reason."""
    why = entry.unavailable() if hasattr(entry, "unavailable") else None
    if why:
        missing(why)


# -- every registered entry ---------------------------------------------------------------------


@pytest.mark.parametrize("name", entries("path"))
def test_every_path_type_passes_check_path(name: str) -> None:
    cls = REGISTRIES["path"][name]
    path = cls.example()
    assert type(path) is cls and path.type_name == name
    check_path(path)


@pytest.mark.parametrize("name", entries("controller"))
def test_every_controller_passes_check_controller(name: str) -> None:
    check_controller(REGISTRIES["controller"][name])


@pytest.mark.parametrize("name", entries("simulator"))
def test_every_simulator_passes_check_simulator(name: str) -> None:
    sim = REGISTRIES["simulator"][name]
    skip_unavailable(sim)
    checked = check_simulator(sim)
    assert checked and all(c.deviation.t_end == c.scenario.t_end for c in checked)


@pytest.mark.slow
@pytest.mark.parametrize("name", entries("study"))
def test_every_study_passes_check_study(name: str, quick_study) -> None:
    study = REGISTRIES["study"][name]
    skip_unavailable(study)
    quick_study(name)  # check_study(study), once per session


def test_the_checkers_are_public_names() -> None:
    for name in ("check_path", "check_controller", "check_simulator", "check_study"):
        assert getattr(unicycle_mj, name) is getattr(unicycle_mj.checks, name)
        assert name in unicycle_mj.__all__
    assert issubclass(unicycle_mj.CheckError, unicycle_mj.checks.InvalidInputError)


# -- the controller checker catches ------------------------------------------------------------


class _Fake:
    """A controller whose force is ``law(state, path_state)``."""

    def __init__(self, law: Any) -> None:
        self.law = law

    def force(self, x: Any, q: Any) -> Any:
        return self.law(x, q)


def _raises_on_floats(x: Any, q: Any) -> float:
    return float(x.tilt.sum())  # written for arrays only


def _law(k: float) -> Any:
    return lambda x, q: -k * q.lateral_error


@pytest.mark.parametrize(
    ("law", "prop", "quoted"),
    [
        (lambda x, q: math.nan, "finite", "nan"),
        (lambda x, q: [0.0], "returns_float", "[0.0] of type list"),
        (lambda x, q: None, "returns_float", "None of type NoneType"),
        (lambda x, q: 1.0 + 0.0j, "returns_float", "complex"),
        (lambda x, q: __import__("numpy").array([1.0]), "returns_float", "ndarray"),
        (lambda x, q: "1.0", "returns_float", "str"),
        (lambda x, q: 1, "returns_float", "int"),
        (_raises_on_floats, "raises_on_floats", "AttributeError"),
    ],
    ids=["nan", "list", "none", "complex", "array", "str", "int", "raises"],
)
def test_check_controller_catches_a_broken_law(law: Any, prop: str, quoted: str) -> None:
    with pytest.raises(CheckError, match=re.escape(quoted)) as e:
        check_controller(_Fake(law))
    assert e.value.property == prop and prop in str(e.value)


def test_check_controller_accepts_numpy_float64_and_refuses_memory() -> None:
    import numpy as np

    check_controller(_Fake(lambda x, q: np.float64(-3.0 * q.lateral_error)))

    class Integrating:
        total = 0.0

        def force(self, x: Any, q: Any) -> float:
            self.total += q.lateral_error
            return -self.total

    with pytest.raises(CheckError, match="then") as e:
        check_controller(Integrating())
    assert e.value.property == "deterministic"


def test_check_controller_checks_describe_and_factories() -> None:
    class Unjsonable(LinearFeedback):
        def describe(self) -> dict[str, Any]:
            return {"type": "x", "poles": [complex(-8.0)]}

    base = PolePlacement.design(1.0)
    with pytest.raises(CheckError, match="complex") as e:
        check_controller(Unjsonable(base.gains))
    assert e.value.property == "describe"

    def broken_design(speed: float, params: Any = None, gain: float = 1.0) -> _Fake:
        return _Fake(lambda x, q: math.inf if speed > 2.0 else -gain * q.lateral_error)

    with pytest.raises(CheckError, match="inf") as e:
        check_controller(broken_design)  # fine at paper-slow's 1 m/s, not at paper-fast's 5 m/s
    assert e.value.property == "finite"
    with pytest.raises(CheckError, match="unexpected keyword") as e:
        check_controller(PolePlacement.design, {"gain": 2.0})
    assert e.value.property == "design"


# -- the path checker catches -------------------------------------------------------------------


class _TooSharp(Circle):
    """Reports twice the curvature its heading turns by."""

    type_name = "circle"

    def _frame(self, s: Any) -> Any:
        x, y, psi, kappa = super()._frame(s)
        return x, y, psi, 2.0 * kappa

    def frame_scalar(self, s: float) -> Any:
        x, y, psi, kappa = super().frame_scalar(s)
        return x, y, psi, 2.0 * kappa

    @property
    def max_curvature(self) -> float:
        return 2.0 / abs(self.radius)


class _Drifting(StraightLine):
    """Its heading turns by 1e-8 rad per metre though its curvature says 0."""

    type_name = "straight"

    def _frame(self, s: Any) -> Any:
        x, y, psi, kappa = super()._frame(s)
        return x, y, psi + 1e-8 * s, kappa

    def frame_scalar(self, s: float) -> Any:
        x, y, psi, kappa = super().frame_scalar(s)
        return x, y, psi + 1e-8 * s, kappa


class _Stretched(StraightLine):
    """Its points run 0.1 % faster than its arc length."""

    type_name = "straight"

    def _frame(self, s: Any) -> Any:
        return super()._frame(1.001 * s)[:2] + super()._frame(s)[2:]

    def frame_scalar(self, s: float) -> Any:
        return super().frame_scalar(1.001 * s)[:2] + super().frame_scalar(s)[2:]


class _Forgetful(LaneChange):
    """Forgets its lead-in in describe(): path_from_dict builds another path."""

    def describe(self) -> dict[str, Any]:
        d = super().describe()
        del d["lead_in"]
        return d


class _Tupled(StraightLine):
    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "origin": self.origin}  # a tuple: JSON changes it


class _Misnamed(Circle):
    type_name = "loop"

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "type": "circle"}


class _FloatOnly(StraightLine):
    """Its curvature takes no arrays."""

    def curvature(self, s: Any) -> Any:
        return 0.0 * float(s)


class _RightNormal(StraightLine):
    """Its normal points to the right."""

    def normal(self, s: Any) -> Any:
        tx, ty = self.tangent(s)
        return ty, -tx


class _OffsetLocate(StraightLine):
    """Its fast locate is off by 1 um in s."""

    def locate(self, x: float, y: float, psi: float, s_hint: float | None = None) -> Any:
        q = super().locate(x, y, psi, s_hint)
        return q._replace(s=q.s + 1e-6)


@pytest.mark.parametrize(
    ("path", "prop", "quoted"),
    [
        (_TooSharp(3.0), "heading_integral", "integral of kappa"),
        (_Drifting(0.5), "heading_integral", f"> {HEADING_TOL:g}"),
        (_Stretched(0.5), "position_derivative", "integral of cos(psi_des)"),
        (_Forgetful(1.0, 8.0, lead_in=5.0), "round_trip", "'lead_in': 2.0"),
        (_Tupled(), "describe", "does not survive JSON"),
        (_Misnamed(2.0), "type_name", "'loop' but describe"),
        (_OffsetLocate(), "locate", "locate of point"),
        (_FloatOnly(), "raises", "TypeError"),
        (_RightNormal(0.3), "tangent", "the left normal"),
    ],
    ids=["curvature-doubled", "heading-drifts", "stretched", "describe-forgets", "describe-tuple", "type-name",
         "locate-off", "float-only", "right-normal"],
)
def test_check_path_catches_a_broken_path(path: Any, prop: str, quoted: str) -> None:
    with pytest.raises(CheckError, match=re.escape(quoted)) as e:
        check_path(path)
    assert e.value.property == prop


# -- the simulator checker catches ------------------------------------------------------------


def _wrapping(name: str, change: Any, **fields: Any) -> Simulator:
    """A simulator flying the reference and changing its trajectory."""
    ref = SIMULATORS[REFERENCE]

    def run(scenario: Any, controller: Any, settings: Any) -> Any:
        return change(replace(ref.simulate(scenario, controller), model=name))

    return Simulator(name, run, lambda: None, "a fake", **fields)


CASE = default_cases()[1:]  # paper-fast, 2 s: one case is enough to catch a fake


def test_check_simulator_catches_a_departure_from_the_reference() -> None:
    def plus_1mm(tr: Any) -> Any:
        return replace(tr, path=tr.path._replace(lateral_error=tr.path.lateral_error + 1e-3))

    like_mujoco = _wrapping("shifted", plus_1mm, tolerances=SIMULATORS["mujoco"].tolerances)
    with pytest.raises(CheckError) as e:
        check_simulator(like_mujoco, CASE)
    assert e.value.property == "deviation"
    tol = SIMULATORS["mujoco"].tolerances["lateral_error"]
    for part in ("lateral_error", "'shifted'", "0.001 m", f"{tol:.3g} m", "paper-fast"):
        assert part in str(e.value)
    # within a declared tolerance it passes: the simulator's own, or one given to the checker
    check_simulator(like_mujoco, CASE, tolerances={"lateral_error": 1.001e-3})
    check_simulator(_wrapping("shifted", plus_1mm, tolerances={"lateral_error": 1.001e-3}), CASE)


def test_check_simulator_checks_grid_status_shapes_and_finite_values() -> None:
    import numpy as np

    from analytic.trajectory import Status

    cases = {
        "grid": lambda tr: replace(tr, time=tr.time * (1.0 + 1e-9)),
        "status": lambda tr: replace(tr, status=Status("fell", 1.0, "tilt beyond 1 rad")),
        "shapes": lambda tr: replace(tr, force=tr.force[:-1]),
        "finite": lambda tr: replace(tr, state=tr.state._replace(
            tilt=np.where(tr.time > 1.0, np.nan, tr.state.tilt))),
        "trajectory": lambda tr: replace(tr, model="somebody-else"),
    }
    for prop, change in cases.items():
        with pytest.raises(CheckError) as e:
            check_simulator(_wrapping("broken", change), CASE)
        assert e.value.property == prop, (prop, str(e.value))
    with pytest.raises(CheckError, match="'lateral' is unknown") as e:
        check_simulator(_wrapping("ok", lambda tr: tr, tolerances={"lateral": 1.0}), CASE)
    with pytest.raises(CheckError, match="needs no_such_module_x") as e:
        check_simulator(_wrapping("extra", lambda tr: tr, requires=("no_such_module_x",)))
    assert e.value.property == "available"


def test_a_simulator_built_as_before_checks_against_the_targets() -> None:
    """`Simulator(name, run, default_settings, description)` still builds; with no declared
    tolerances its check holds it to `TARGETS` (1 mm and 1 mrad)."""
    from unicycle_mj.targets import TARGETS

    plus = _wrapping("plain", lambda tr: replace(tr, path=tr.path._replace(
        heading_error=tr.path.heading_error + 2e-3)))
    assert plus.tolerances is None and plus.cases is None and plus.requires == ()
    with pytest.raises(CheckError, match=f"heading_error.*{TARGETS['heading_error']:.3g} rad"):
        check_simulator(plus, CASE)


# -- the study checker catches ------------------------------------------------------------------


class _Result:
    def __init__(self, d: Any, text: Any) -> None:
        self.d, self._text = d, text

    def as_dict(self) -> Any:
        return self.d

    def text(self) -> Any:
        return self._text


@pytest.mark.parametrize(
    ("result", "prop"),
    [
        (_Result({"x": object()}, "a table"), "as_dict"),
        (_Result([1.0], "a table"), "as_dict"),
        (_Result({"x": 1.0}, None), "text"),
    ],
    ids=["not-json", "not-a-dict", "no-text"],
)
def test_check_study_catches_a_broken_result(result: Any, prop: str, monkeypatch) -> None:
    import sys
    import types

    from unicycle_mj.studies import Study

    module = types.ModuleType("fake_study_for_checks")
    module.run = lambda quick=False: result  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, module.__name__, module)
    with pytest.raises(CheckError) as e:
        check_study(Study("fake", "a fake", module.__name__))
    assert e.value.property == prop
    module.run = lambda quick=False: 1 / 0  # type: ignore[attr-defined]
    with pytest.raises(CheckError, match="ZeroDivisionError") as e:
        check_study(Study("fake", "a fake", module.__name__))
    assert e.value.property == "runs"


def test_check_study_runs_the_log_and_skips_a_missing_extra(monkeypatch) -> None:
    import sys
    import types

    from unicycle_mj.studies import Study

    module = types.ModuleType("fake_logging_study_for_checks")
    module.run = lambda: _Result({"x": 1.0}, "a table")  # type: ignore[attr-defined]

    def log(result: Any, recording: Any) -> None:
        raise RuntimeError("no chart today")

    module.log = log  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, module.__name__, module)
    with pytest.raises(CheckError, match="no chart today") as e:
        check_study(Study("fake", "a fake", module.__name__))
    assert e.value.property == "log"
    with pytest.raises(CheckError, match="needs no_such_module_x") as e:
        check_study(Study("fake", "a fake", module.__name__, requires=("no_such_module_x",)))
    assert e.value.property == "available"


def test_default_cases_are_prefixes_of_the_presets() -> None:
    """A prefix deviates by at most the full preset's maximum: the measured tolerances hold."""
    from analytic.presets import PRESETS, preset

    cases = default_cases()
    assert len(cases) == len(PRESETS)
    for sc, name in zip(cases, PRESETS, strict=True):
        full = preset(name)
        assert sc.path.describe() == full.path.describe() and sc.t_end < full.t_end
        assert replace(sc, duration=None, name=name, path=full.path) == full
        assert sc.n_steps < full.n_steps and (sc.time_grid() == full.time_grid()[: sc.n_steps + 1]).all()


def test_declared_tolerances_come_from_the_measurements() -> None:
    from unicycle_mj.targets import (
        MEASURED_PRESETS,
        REACTION_TOLERANCES,
        TARGETS,
        TOLERANCES,
        preset_tolerances,
        tolerance_from,
    )

    for model, presets in MEASURED_PRESETS.items():
        tol = preset_tolerances(model)
        for signal in next(iter(presets.values())):
            worst = max(m[signal] for m in presets.values())
            assert worst < tol[signal], (model, signal)
            if model != "mujoco":
                assert tol[signal] == tolerance_from(worst, signal, targets=TARGETS)
        if model in SIMULATORS:
            assert SIMULATORS[model].tolerances == tol
    mujoco = preset_tolerances("mujoco")
    for signal in ("lateral_error", "force"):
        assert mujoco[signal] == max(t[signal] for t in TOLERANCES["continuous"].values())
    assert mujoco["normal_force"] == max(
        t["normal_force"] for t in REACTION_TOLERANCES["continuous"].values()
    )
    assert set(SIMULATORS[REFERENCE].tolerances.values()) == {0.0}
