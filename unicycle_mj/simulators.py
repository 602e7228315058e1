"""The simulator registry: every model the testbed can fly a scenario on, by name.

Each entry maps ``(scenario, controller, settings) -> Trajectory``, with the same grid and the
same signals on every model. ``analytic`` (the paper's equations) is the reference: every other
model's deviation from it is computed, printed and logged. Adding a simulator is one module with
such a function and one `register` call here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from analytic.controllers import Controller
from analytic.errors import InvalidInputError
from analytic.scenario import Scenario
from analytic.trajectory import Trajectory

REFERENCE = "analytic"
"""The model every other one is compared against."""


@dataclass(frozen=True)
class Simulator:
    """One registered model.

    Attributes:
        name: the registry key (CLI ``--models``, JSON ``models``, Rerun entity prefix).
        run: ``(scenario, controller, settings) -> Trajectory``; ``settings`` is this model's
            own settings object (None where it has none).
        default_settings: a function returning the default settings (imports stay lazy).
        description: one line for ``--help`` and the README.
    """

    name: str
    run: Callable[[Scenario, Controller, Any], Trajectory]
    default_settings: Callable[[], Any]
    description: str

    def simulate(
        self, scenario: Scenario, controller: Controller, settings: Any = None
    ) -> Trajectory:
        """Fly ``scenario`` with ``controller`` (default settings where ``settings`` is None);
        a physically absurd result is flagged (`flag_implausible`)."""
        traj = self.run(
            scenario, controller, self.default_settings() if settings is None else settings
        )
        return flag_implausible(traj, scenario)


PLAUSIBLE_ACCELERATION_G = 1000.0
"""A force u [N] above this many times (m + m0) g, enough to accelerate the whole unicycle at
1000 g, is no physical result of the paper's maneuvers (their u_max is 2-15 N, Table 1)."""


def force_bound(scenario: Scenario) -> float:
    """The largest plausible |u| [N] for ``scenario`` (`PLAUSIBLE_ACCELERATION_G`)."""
    p = scenario.params
    return PLAUSIBLE_ACCELERATION_G * (p.disc_mass + p.point_mass) * p.gravity


def flag_implausible(traj: Trajectory, scenario: Scenario) -> Trajectory:
    """``traj`` with a warning, and status ``diverged`` where it was ``ok``, if its force
    exceeds `force_bound`: such a run is numerically alive but physically meaningless."""
    import math

    import numpy as np

    from analytic.trajectory import Status

    bound = force_bound(scenario)
    force = np.asarray(traj.force, dtype=float)
    over = np.flatnonzero(~(np.abs(force) <= bound) & np.isfinite(force))
    if not len(over) or not math.isfinite(bound):
        return traj
    k = int(over[0])
    t = float(traj.time[k])
    msg = (f"the force u = {force[k]:.3g} N at t = {t:.3f} s exceeds {bound:.3g} N "
           f"= {PLAUSIBLE_ACCELERATION_G:g} (m + m0) g: not a physical result")
    traj.warnings.append(msg)
    if traj.status.ok:
        state = {f: float(getattr(traj.state, f)[k]) for f in traj.state._fields}
        traj.status = Status("diverged", t, msg, state)
    return traj


def _analytic(scenario: Scenario, controller: Controller, _settings: Any) -> Trajectory:
    from analytic.simulate import simulate

    return simulate(scenario, controller)


def _mujoco(scenario: Scenario, controller: Controller, settings: Any) -> Trajectory:
    from unicycle_mj.sim.model import shared_model
    from unicycle_mj.sim.simulate import simulate

    model = shared_model(scenario.params, settings)
    return simulate(scenario, controller, settings=settings, model=model)


def _mujoco_settings() -> Any:
    from unicycle_mj.sim.model import DEFAULT_SETTINGS

    return DEFAULT_SETTINGS


def _drake(scenario: Scenario, controller: Controller, settings: Any) -> Trajectory:
    return _drake_module().simulate(scenario, controller, settings)


def _drake_settings() -> Any:
    return _drake_module().DEFAULT_DRAKE_SETTINGS


def _drake_module() -> Any:
    """The Drake adapter, or one clear error where the optional extra is not installed."""
    import importlib.util

    if importlib.util.find_spec("pydrake") is None:
        raise InvalidInputError(
            "model 'drake' needs pydrake, the optional extra: pip install 'unicycle-mj[drake]'"
        )
    import unicycle_mj.drake as drake

    return drake


def _mujoco_ideal(scenario: Scenario, controller: Controller, settings: Any) -> Trajectory:
    from unicycle_mj.sim.ideal import simulate

    return simulate(scenario, controller, settings)


SIMULATORS: dict[str, Simulator] = {}


def register(sim: Simulator) -> Simulator:
    """Add ``sim`` to `SIMULATORS` (a name may be registered once)."""
    if sim.name in SIMULATORS:
        raise ValueError(f"simulator {sim.name!r} is already registered")
    SIMULATORS[sim.name] = sim
    return sim


register(Simulator(REFERENCE, _analytic, lambda: None, "the paper's equations (11), DOP853"))
register(Simulator("mujoco", _mujoco, _mujoco_settings, "MuJoCo, frictional contact, RK4"))
register(
    Simulator("mujoco-ideal", _mujoco_ideal, _mujoco_settings,
              "MuJoCo's mass matrix and bias forces, exact rolling (KKT), DOP853")
)  # fmt: skip
register(
    Simulator("drake", _drake, _drake_settings, "Drake, point contact, TAMSI at 0.25 ms (extra)")
)


def simulator(name: str) -> Simulator:
    """The registered simulator ``name``.

    Raises:
        InvalidInputError: an unknown name (the message lists the registered ones).
    """
    try:
        return SIMULATORS[name]
    except KeyError:
        raise InvalidInputError(
            f"model {name!r} is unknown; expected one of {', '.join(SIMULATORS)}"
        ) from None


def check_models(models: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """Validate a list of model names: known, no repeats, the reference among them.

    Raises:
        InvalidInputError: naming the bad entry and what is valid.
    """
    names = tuple(models)
    if not names:
        raise InvalidInputError(f"no models given; expected some of {', '.join(SIMULATORS)}")
    for n in names:
        simulator(n)
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InvalidInputError(f"model {dup[0]!r} is given twice; expected each model once")
    return names


def settings_for(name: str, settings: Mapping[str, Any] | None) -> Any:
    """This model's settings from a name -> settings mapping (its defaults if absent)."""
    given = (settings or {}).get(name)
    return SIMULATORS[name].default_settings() if given is None else given
