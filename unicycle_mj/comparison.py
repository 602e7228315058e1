"""One scenario, one controller, several models, one comparison against the reference.

Each model flies its own copy of the controller (`copy.deepcopy` of the object given), so a
controller with memory starts every model from the same state and a comparison equals
separate runs on each model; the caller's object is never flown.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import os
import re
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from typing import Any, TypeVar

from analytic.controllers import Controller, default_controller, describe_controller
from analytic.scenario import Scenario
from analytic.trajectory import Trajectory
from unicycle_mj.deviation import Deviation, compare
from unicycle_mj.simulators import REFERENCE, SIMULATORS, check_models, settings_for
from unicycle_mj.verdict import Verdict, check_tolerances, judge

R = TypeVar("R")

DEFAULT_MODELS = (REFERENCE, "mujoco")


@dataclass(frozen=True)
class Comparison:
    """The trajectories of one scenario on several models and their deviations.

    Attributes:
        scenario: what was flown.
        controller: the controller as given: each model flew a fresh copy of it
            (`copy.deepcopy`), so this object itself was never called by a simulator.
        settings: each model's settings, by model name (None where a model has none).
        runs: model name -> `Trajectory`, the reference first.
        deviations: model name -> `Deviation` of that model from the reference (every model
            but the reference).
        reference: the reference model's name (``analytic``).
        tolerances: the caller's target overrides (``SIGNAL`` or ``MODEL.SIGNAL`` -> max |d|
            [SI]) over each model's declared ones (`unicycle_mj.verdict`).
    """

    scenario: Scenario
    controller: Controller
    settings: Mapping[str, Any]
    runs: Mapping[str, Trajectory]
    deviations: Mapping[str, Deviation]
    reference: str = REFERENCE
    tolerances: Mapping[str, float] = field(default_factory=dict)

    @property
    def models(self) -> tuple[str, ...]:
        return tuple(self.runs)

    @property
    def verdict(self) -> Verdict:
        """Pass or fail: each model's deviations against its targets (`unicycle_mj.verdict`):
        its measured tolerances where it flies a preset as measured (`measured_case`), else
        the testbed's goals."""
        ref = self.runs[self.reference]
        until = float(ref.time[-1]) if len(ref) else 0.0
        measured = {n: self.measured_case(n) for n in self.deviations}
        return judge(self.deviations, until, self.tolerances, self.scenario.name,
                     self.scenario.sample_dt, measured)

    def measured_case(self, model: str) -> str | None:
        """The preset whose measurement ``model``'s declared tolerances hold for here, or None:
        the scenario is one of the paper's presets or a prefix of it (a shorter duration), in
        continuous control or held over 1 ms, flown with the default controller, and the model
        at its default settings (`unicycle_mj.targets` measured exactly that)."""
        from analytic.presets import PRESETS, preset
        from analytic.scenario import ControlMode

        sc = self.scenario
        for name in PRESETS:
            p = preset(name)
            same = (
                sc.path.describe() == p.path.describe()
                and (sc.speed, sc.params, sc.sample_dt, sc.tilt_limit)
                == (p.speed, p.params, p.sample_dt, p.tilt_limit)
                and sc.initial_state() == p.initial_state()
                and sc.t_end <= p.t_end + 1e-9
                and sc.control in (ControlMode(), ControlMode("held", 1e-3))
            )
            if not same:
                continue
            if describe_controller(self.controller) != describe_controller(
                    default_controller(sc)):
                return None
            default = SIMULATORS[model].default_settings()
            if settings_dict(self.settings.get(model)) != settings_dict(default):
                return None
            return name
        return None

    def report(self) -> dict[str, Any]:
        """The JSON of one run: scenario, per-model summaries, deviations per model and signal."""
        return {
            "scenario": describe_scenario(self.scenario),
            "controller": describe_controller(self.controller),
            "settings": {n: settings_dict(s) for n, s in self.settings.items()},
            "models": {
                n: {**tr.summary(), "warnings": list(tr.warnings)} for n, tr in self.runs.items()
            },
            "reference": self.reference,
            "deviation": {n: d.as_dict() for n, d in self.deviations.items()},
            "compared_until": {n: d.t_end for n, d in self.deviations.items()},
            "verdict": self.verdict.as_dict(),
        }


def run_models(
    scenario: Scenario,
    controller: Controller | None = None,
    models: Sequence[str] = DEFAULT_MODELS,
    settings: Mapping[str, Any] | None = None,
    tolerances: Mapping[str, float] | None = None,
    watch: Callable[[str], AbstractContextManager[Any]] | None = None,
    threads: bool = False,
) -> Comparison:
    """Fly ``scenario`` on each of ``models`` with the same controller and compare.

    Every model flies a fresh copy of ``controller`` (`copy.deepcopy`, made just before its
    run): whatever memory the controller keeps (an integral, a filter, a counter) starts from
    the object's state as given on each model, so the comparison equals separate runs with
    fresh objects, and ``controller`` itself is left untouched. With ``threads`` the models
    fly at once, one thread each: the compiled loops step without the GIL, so two of them
    share two cores (the same trajectories to the bit: tests/test_threads.py); a Python
    loop holds the GIL and gains nothing.

    Args:
        scenario: what to fly (`analytic.scenario.Scenario`).
        controller: any object with ``force(state, path_state) -> float`` that
            `copy.deepcopy` can copy; default: the paper's pole placement at the scenario's
            speed.
        models: names from `unicycle_mj.simulators.SIMULATORS`; the reference (``analytic``)
            is run too if missing, first.
        settings: model name -> that model's settings (e.g. ``{"mujoco": MujocoSettings(...)}``);
            defaults for the others.
        tolerances: target overrides, ``SIGNAL`` (every model) or ``MODEL.SIGNAL`` -> max |d|
            [SI], over each model's declared tolerances (`unicycle_mj.verdict`).
        watch: a context entered around each model's run, given its name (e.g. a live
            viewer stream, `unicycle_mj.view.live`); it changes nothing in the runs.
        threads: run the models concurrently in threads (see above; not with ``watch``,
            whose contexts follow one another). Ctrl-C or a stop signal raises at once
            (`concurrently`).

    Returns:
        A `Comparison` with ``runs``, ``deviations``, ``verdict`` (pass or fail against
        the targets) and ``report()``.

    Raises:
        InvalidInputError: an unknown model name or bad settings.
        Exception: whatever the controller raises, unchanged.
    """
    names = check_models(models, with_reference=True)
    overrides = check_tolerances(tolerances or {}, names)
    ctrl = controller if controller is not None else default_controller(scenario)
    used = {n: settings_for(n, settings) for n in names}
    def fly(name: str) -> Trajectory:
        return SIMULATORS[name].simulate(scenario, copy.deepcopy(ctrl), used[name])

    if threads and watch is None:
        runs = dict(zip(names, concurrently([functools.partial(fly, n) for n in names],
                                            "unicycle-model"), strict=True))
    else:
        runs = {}
        for n in names:
            with watch(n) if watch is not None else contextlib.nullcontext():
                runs[n] = fly(n)
    ref = runs[REFERENCE]
    deviations = {n: compare(ref, tr) for n, tr in runs.items() if n != REFERENCE}
    return Comparison(scenario, ctrl, used, runs, deviations, tolerances=overrides)


def concurrently(calls: Sequence[Callable[[], R]], name: str = "unicycle-run",
                 workers: int | None = None) -> list[R]:
    """Each of ``calls``' results, in order, the calls run at once, one thread each (threads
    named ``name``), at most ``workers`` at a time (default: all): for runs whose loops step
    without the GIL (the compiled loops), which then share the cores. The first call (in order)
    that raised raises here as soon as the calls before it have ended, as when they run one
    after another: a failing first comparison does not wait for the others (an extreme input
    may make them run for minutes).

    That error, Ctrl-C or a stop signal (`unicycle_mj.lifetime.Stopped`) drops the calls not
    started; those under way, which cannot be interrupted, end in their threads (the command's
    exit ends them; an interpreter's exit waits for them), so a failed or stopped command does
    not wait out a long run's remaining seconds."""
    n = min(len(calls), workers or len(calls))
    if n < 2:
        return [call() for call in calls]
    ex = ThreadPoolExecutor(n, thread_name_prefix=name)
    try:
        futures = [ex.submit(call) for call in calls]
        results = [f.result() for f in futures]
    except BaseException:
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    ex.shutdown()
    return results


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system says)."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if affinity is not None else os.cpu_count() or 1


def entity_part(name: str) -> str:
    """``name`` reduced to characters safe in an entity path part and a file name (others
    become ``_``); ``+ = ,`` stay (a run name's suffix, `unicycle_mj.scenario_file.changed_name`:
    Rerun stores them escaped, ``\\+``)."""
    return re.sub(r"[^A-Za-z0-9_.,=+-]", "_", name) or "_"


def unique_names(names: Sequence[str]) -> list[str]:
    """``names`` made safe (`entity_part`) and unique: a repeat gets ``-2``, ``-3``..."""
    out: list[str] = []
    for raw in names:
        base = entity_part(raw)
        name, k = base, 1
        while name in out:
            k += 1
            name = f"{base}-{k}"
        out.append(name)
    return out


def run_prefixes(comparisons: Sequence[Comparison]) -> list[str]:
    """One name per run, unique: the scenario name, then ``-2``, ``-3``... if reused. The
    Rerun entity prefix of each run and the file name of its exported table."""
    return unique_names([c.scenario.name for c in comparisons])


def describe_scenario(sc: Scenario) -> dict[str, Any]:
    """The scenario as plain data (SI units): everything needed to fly it again."""
    describe = getattr(sc.path, "describe", None)
    path = describe() if callable(describe) else {"type": type(sc.path).__name__}
    return {
        "name": sc.name,
        "path": path,
        "speed": sc.speed,
        "duration": sc.t_end,
        "sample_dt": sc.sample_dt,
        "tilt_limit": sc.tilt_limit,
        "params": dataclasses.asdict(sc.params),
        "design": {"params": dataclasses.asdict(sc.design_params), "speed": sc.design_speed},
        "initial": sc.initial_state()._asdict(),
        "control": sc.control.as_dict(),
        "noise": None if sc.noise is None else sc.noise.as_dict(),
    }


def settings_dict(settings: Any) -> dict[str, Any] | None:
    """A model's settings as plain data (a dataclass's fields), or None."""
    if settings is None:
        return None
    if dataclasses.is_dataclass(settings) and not isinstance(settings, type):
        return dataclasses.asdict(settings)
    return {"repr": repr(settings)}
