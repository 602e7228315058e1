"""Fixtures shared by the test modules; plain helper functions are in helpers.py."""

import compileall
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from unicycle_mj.lifetime import process_defaults

process_defaults()  # the commands' environment, before numpy loads, for the tests' processes too

from analytic.params import TABLE_1  # noqa: E402
from helpers import need  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def pytest_configure(config: pytest.Config) -> None:
    # The project's bytecode, written once as an install writes it: the test machines set
    # PYTHONDONTWRITEBYTECODE, so every command a test starts would otherwise compile the
    # project's ~170 modules again (~0.1 s of CPU each time).
    for package in ("analytic", "unicycle_mj"):
        compileall.compile_dir(ROOT / package, quiet=1)
    config.addinivalue_line(
        "markers", "slow: one of the few tests that cost seconds each (a quick loop while "
        "working: pytest -m 'not slow'; make test and .ci/run run every test)")
    config.addinivalue_line(
        "markers", "needs(*parts): system parts or extras the test needs (helpers.PARTS); "
        "missing, it is skipped with the reason, or fails under CI=true")


def pytest_runtest_setup(item: pytest.Item) -> None:
    for mark in item.iter_markers("needs"):
        need(*mark.args)


@pytest.fixture
def params():
    return TABLE_1


@pytest.fixture(scope="session")
def quick_study() -> Callable[[str], Any]:
    """``quick_study(name)``: the registered study's quick run, checked by
    `unicycle_mj.check_study`, once per session (the contract tests and the study's own tests
    share it)."""
    from unicycle_mj.checks import check_study
    from unicycle_mj.studies import STUDIES

    results: dict[str, Any] = {}

    def get(name: str) -> Any:
        if name not in results:
            results[name] = check_study(STUDIES[name])
        return results[name]

    return get


@pytest.fixture(scope="session")
def audit_result(quick_study):
    """`unicycle_mj.studies.audit.run_audit` once per session (the audit study's quick run, as
    `quick_study` checks it): the symbolic derivations, the audit's residuals and MuJoCo's 1000
    states cost ~20 s, and several modules check it."""
    return quick_study("audit")


@pytest.fixture
def cached_audit(audit_result, monkeypatch):
    """The audit command in this process on the session's audit: the study's own ``run``
    (stages, result, text, JSON) runs as the CLI calls it, its analytic and MuJoCo rows taken
    from `audit_result` instead of computed again. Returns `audit_result`."""
    from unicycle_mj.studies import audit

    analytic = [r for r in audit_result.rows if r.kind != "mujoco"]
    mujoco = [r for r in audit_result.rows if r.kind == "mujoco"]
    assert analytic + mujoco == audit_result.rows  # run_audit's order: analytic, then MuJoCo
    monkeypatch.setattr(audit, "audit_rows", lambda seed=0: list(analytic))
    monkeypatch.setattr(audit, "mujoco_rows", lambda n=audit.N_MUJOCO_STATES, seed=0: list(mujoco))
    return audit_result


PRESET_MODES = {"continuous": ("continuous", None), "held": ("held", 1e-3)}
"""The control modes the preset comparisons are flown in: continuous, and held over 1 ms."""


@pytest.fixture(scope="session")
def preset_runs() -> dict[tuple[str, str], Any]:
    """``run_models`` of every preset in each of `PRESET_MODES`, by (preset, mode), once per
    session (the comparison, friction and Rerun tests read the same runs; none changes them)."""
    from dataclasses import replace

    from analytic.presets import PRESETS, preset
    from analytic.scenario import ControlMode
    from unicycle_mj.comparison import run_models

    return {
        (name, mode): run_models(replace(preset(name), control=ControlMode(*args)))
        for name in PRESETS
        for mode, args in PRESET_MODES.items()
    }


# -- session fixtures of test_extending.py and test_plugins.py ---------------------------------


@pytest.fixture(scope="session")
def plugin_registries() -> Callable[..., Any]:
    """``with plugin_registries(site, package) as regs``: the four registries reloaded with the
    folder ``site`` (a plugin distribution's module and ``*.dist-info``) on sys.path, as a
    process started with it on PYTHONPATH loads them, by kind (path, controller, simulator,
    study); on exit restored as they were and ``package``'s modules dropped (the rest of the
    session sees no plugin). ``importlib.invalidate_caches()`` drops metadata's cached
    directory listings."""
    import importlib
    import sys
    from collections.abc import Iterator
    from contextlib import contextmanager

    from unicycle_mj.registry import CONTROLLERS, PATHS
    from unicycle_mj.simulators import SIMULATORS
    from unicycle_mj.studies import STUDIES

    regs = (PATHS, CONTROLLERS, SIMULATORS, STUDIES)

    @contextmanager
    def loaded(site: Path, package: str) -> Iterator[dict[str, Any]]:
        saved = [(r._entries, dict(r._unavailable), list(r.problems)) for r in regs]
        sys.path.insert(0, str(site))
        importlib.invalidate_caches()
        for r in regs:
            r._entries = None
        try:
            yield dict(zip(("path", "controller", "simulator", "study"), regs, strict=True))
        finally:
            sys.path.remove(str(site))
            importlib.invalidate_caches()
            for r, (entries, unavailable, problems) in zip(regs, saved, strict=True):
                r._entries, r._unavailable, r.problems = entries, unavailable, problems
            for name in [m for m in sys.modules if m.split(".")[0] == package]:
                del sys.modules[name]

    return loaded
