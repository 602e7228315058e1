"""The paper's closed loop on the nonlinear model: (11) with (16) and u = -K y (23), SI units.

Integrated with scipy's DOP853 at tight tolerances, in C where it can (`analytic.compiled`:
the same DOP853 step for step, for u = -K y on the paths it knows), else here. A fall (|tilt|
past the scenario's limit), the path frame's singularity (1 - kappa eps -> 0) or a non-finite
state end the run with a status instead of garbage; the samples then cover what was completed.
The sampled driver (`analytic.driver.SampledLoop`) flies it: the grid, the law, the trajectory;
this module's `_NodeStepper` supplies the integration from node to node.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from analytic import compiled
from analytic.controllers import Controller, default_controller
from analytic.driver import (
    FLAGGED,
    OK,
    PATH_FRAME_MARGIN,
    SLIDER,
    WARNING,
    BaseStepper,
    ClosedLoop,
    DenseHistory,
    Law,
    Observation,
    SampledLoop,
    Samples,
    budget_status,
    max_steps,
    past_slider_limit,
)
from analytic.equations import (
    contact_point,
    contact_point_velocity,
    path_frame_rates,
    state_derivative,
)
from analytic.errors import InvalidInputError
from analytic.params import Parameters
from analytic.paths import Path
from analytic.reaction import trajectory_reaction
from analytic.scenario import Scenario
from analytic.state import N_PATH, N_STATE, PathState, State
from analytic.trajectory import Status, StatusKind, Trajectory

if TYPE_CHECKING:
    from scipy.integrate import DOP853

RTOL = 1e-10
ATOL = 1e-11
_P = N_STATE + N_PATH  # index of x_P' in the ODE state
EPS = float(np.finfo(float).eps)


BREAKPOINTS = 8
"""Nodes at t = k tau, k = 1..8, for a delay tau: u^(k) may jump there (DOP853's order)."""


def loop_start(scenario: Scenario) -> np.ndarray:
    """The closed loop's start: the `State` of (11), then the `PathState` (s, eps, theta) of
    (16) of its contact point, projected onto the path."""
    x0 = scenario.initial_state()
    xp, yp = contact_point(x0, scenario.params)
    q0 = scenario.path.path_state(xp, yp, x0.psi)
    return np.array([*x0, *q0], dtype=float)


def loop_rates(x: State, q: PathState, u: float, path: Path, p: Parameters) -> tuple[Any, ...]:
    """Time derivatives of (11) and (16) at the state ``x``, path state ``q``, force u [N]."""
    kappa = path.curvature_scalar(float(q.s))
    return (*state_derivative(x, u, p, math), *path_frame_rates(x, q, kappa, p, math))


def state_dict(y: np.ndarray) -> dict[str, float]:
    """A failure report: the named state at one instant."""
    names = State._fields + PathState._fields + ("x_P", "y_P")
    return {n: float(v) for n, v in zip(names, y[: len(names)], strict=True)}


StateRates = Callable[[State, float], "tuple[float, ...] | list[float]"]
"""The right-hand side of the state (x, u) -> the ten derivatives of `State`'s fields."""


LOOPS = ("auto", "compiled", "python")
"""Which loop runs: ``auto`` the compiled one where it can serve the run (else Python, saying
why once if it cannot be built), or either one by name."""


def simulate(
    scenario: Scenario,
    controller: Controller | None = None,
    state_rates: StateRates | None = None,
    loop: str = "auto",
    model: str = "analytic",
) -> Trajectory:
    """Run ``scenario`` on the analytic model and return its `Trajectory` (model ``analytic``).

    The control mode is the scenario's (`analytic.scenario.ControlMode`):
    - ``continuous`` (as the paper simulates): ``controller.force`` is evaluated in every
      right-hand side the integrator asks for;
    - ``held`` with period T: u is computed from the state at t = k T and held; each interval
      between two such instants is integrated with u fixed.
    Every sample of the grid (and every control instant) is an integrator node, so the force
    recorded at a sample is the one in force there: the controller's value at that node
    (continuous), or the held one (never recomputed afterwards).

    A `DynamicController`'s states z are integrated with the plant: in DOP853's state
    (continuous), or by `HeldDynamics` at the control instants (held); z per sample is in
    ``extras`` under the controller's state names. In continuous mode a controller whose
    attributes change, and its force with them, is refused at the first sample that sees it
    (`AttributeWatch`).

    Args:
        scenario: what to fly.
        controller: any `Controller`; default: the paper's pole placement at the scenario's
            speed (`default_controller`).
        state_rates: the state's right-hand side instead of (11) (`state_derivative`), e.g.
            another model's accelerations on the same coordinates; the path frame (16) and the
            loop stay the same.
        loop: one of `LOOPS`. The compiled loop (`analytic.compiled`) serves a controller
            that is exactly u = -K y (23) on a path whose curvature it evaluates, without
            ``state_rates``; it hands a run over to this Python loop at the last node before
            an event or a failure, so those are located and reported here.
        model: the trajectory's model name, and the engine a failure's message names
            (another model's rates: mujoco-ideal's).

    Returns:
        The trajectory on the scenario's grid; a fall, the path frame's singularity or a
        divergence end it early with that status.

    Raises:
        InvalidInputError: an unknown ``loop``.
        RuntimeError: ``loop="compiled"`` where the compiled loop cannot run.
        InvalidInputError: a controller whose attributes, and force with them, changed in a
            continuous-mode run (`AttributeWatch`).
        Whatever ``controller.force`` raises, unchanged (with the time as a note).
    """
    run = closed_loop(scenario, controller, state_rates, loop, model)
    traj = run.run()
    traj.loop = "compiled" if run.stepper.native_run is not None else "python"  # type: ignore[attr-defined]
    return traj


def closed_loop(
    scenario: Scenario,
    controller: Controller | None = None,
    state_rates: StateRates | None = None,
    loop: str = "auto",
    model: str = "analytic",
) -> ClosedLoop:
    """The run `simulate` flies, unflown (`analytic.driver.ClosedLoop`): the driver and the
    DOP853 node stepper, one step per sample; ``model`` names its trajectory. Arguments and
    errors as `simulate`'s."""
    if loop not in LOOPS:
        raise InvalidInputError(f"loop = {loop!r} is invalid; expected one of {', '.join(LOOPS)}")
    ctrl = controller if controller is not None else default_controller(scenario)
    native_run = _compiled(scenario, ctrl, state_rates, loop)
    # DOP853 evaluates the law at its stages: memory in attributes must not act on the force
    # (the compiled loop's u = -K y has no attributes to change, so no run of it is watched)
    engine = "analytic model" if model == "analytic" else model  # a failure's words
    law = Law(ctrl, scenario, engine, staged=native_run is None)
    stepper = _NodeStepper(scenario, law, state_rates, native_run)
    return ClosedLoop(SampledLoop(scenario, law, model), stepper, 1)


class _NodeStepper(BaseStepper):
    """The DOP853 loop as the driver's `analytic.driver.Stepper`: a step is the integration
    from one integrator node to the next (`_nodes`: the samples and, held, the control
    instants), one `advance` the nodes up to the next sample. Events (``fell``, ``left_path``)
    are located inside the steps (`_event`) and a failure of the integrator ends the run:
    both are `step_fault`s. The compiled loop, where it serves the run, records the samples it
    reached at `start`; the Python loop goes on from its last node."""

    def __init__(
        self,
        scenario: Scenario,
        law: Law,
        state_rates: StateRates | None,
        native_run: tuple[Any, tuple[float, ...], compiled.Curvature] | None,
    ) -> None:
        p, path = scenario.params, scenario.path
        self.scenario, self.law, self.native_run = scenario, law, native_run
        held = self.held = scenario.control.held
        z_dyn = law.dynamics if not held else None  # z in the ODE state
        # ODE state: (11), then (16), then P' integrated from (14) as an independent route,
        # then a dynamic controller's z (continuous mode)
        start = loop_start(scenario)
        y0 = np.concatenate([start, contact_point(State(*start[:N_STATE]), p)])
        if z_dyn is not None:
            y0 = np.concatenate([y0, np.array(z_dyn.initial_state(), dtype=float)])
        self.y0 = y0
        applied = self.applied = [math.nan]  # the force of the last right-hand side (continuous)
        u_held = self.u_held = [math.nan]  # the force held since the last control instant (held)
        curvature = path.curvature_scalar

        def paper_rates(x: State, u: float) -> State:
            return state_derivative(x, u, p, math)

        derivative = paper_rates if state_rates is None else state_rates

        def rates(v: list[float], u: float) -> list[float]:
            x, q = State(*v[:N_STATE]), PathState(*v[N_STATE:_P])
            kappa = curvature(q.s)
            return [
                *derivative(x, u),
                *path_frame_rates(x, q, kappa, p, math),
                *contact_point_velocity(x, p, math),
            ]

        def rhs(t: float, y: np.ndarray) -> list[float] | np.ndarray:
            v = y.tolist()
            if held:
                u = u_held[0]
            elif z_dyn is not None:
                u, dz = _call_dynamic(law, v, t)
                applied[0] = u
                try:
                    return [*rates(v, u), *dz]
                except (ValueError, ArithmeticError):
                    return np.full(y.shape, np.nan)
            else:
                u = _call(law, v, t)
                applied[0] = u
            try:
                return rates(v, u)
            except (ValueError, ArithmeticError):
                # a trial step that overflowed (math.sin(inf), curvature(nan)): NaN makes the
                # integrator reject it; a run that truly diverges ends with status "diverged"
                return np.full(y.shape, np.nan)

        def fell(y: np.ndarray) -> float:
            return float(scenario.tilt_limit - abs(y[4]))

        def left_path(y: np.ndarray) -> float:
            if not np.isfinite(y[N_STATE]):
                return float("nan")
            return float(1.0 - curvature(float(y[N_STATE])) * y[N_STATE + 1] - PATH_FRAME_MARGIN)

        self.rhs = rhs
        self.events: tuple[Event, ...] = ((fell, "fell"), (left_path, "left_path"))
        grid = scenario.time_grid()
        # samples in rows (the compiled loop writes them so)
        self.ys = np.full((len(grid), len(y0)), np.nan)
        self.us = np.full(len(grid), np.nan)
        held_dyn = law.held_dynamics
        self.zs = None if held_dyn is None else np.full((len(grid), len(held_dyn.z_next)), np.nan)
        delay = scenario.control.delay
        # the delay-differential equation by the method of steps: the law reads the state of
        # t - tau from the dense output of the steps accepted so far (`DenseHistory`), so in
        # continuous mode no step may be longer than tau; the derivatives of u jump at
        # t = k tau (the history's start at t = 0 propagates), where nodes end the steps
        self.history = DenseHistory(start, 2e-10 * delay) if delay > 0 else None
        if self.history is not None:
            law.history = self.history.at
        # tau itself would leave a rounding's remainder (1e-18 s) of an interval tau long, and
        # the step size would climb back from there; a step 1e-10 longer reads the history that
        # far past its last point
        self.max_step = delay * (1 + 1e-10) if delay > 0 and not held else math.inf
        breaks = [k * delay for k in range(1, BREAKPOINTS + 1)] if math.isfinite(self.max_step) else []
        self.nodes = _nodes(grid, scenario.control.period if held else None, breaks)
        # noise of the continuous mode changes at the samples: the solver starts afresh there
        self.restart = scenario.noise is not None and not held
        self.i, self.y, self.h = 0, y0, math.inf  # the node, its state, the next step size
        self.steps, self.max_steps = 0, max_steps()  # DOP853 steps taken, the run's budget
        self.solver: DOP853 | None = None
        self.rows = 0  # samples handed to the driver
        self.pre_rows = 0  # samples the compiled loop recorded before the Python loop's node
        self.k_done = 0  # samples recorded
        self.at_node = False  # node i's control and sample are done

    def start(self) -> int:
        y0 = self.y0
        for event, kind in self.events:
            if event(y0) <= 0:
                self.ys[0], self.k_done = y0, 1  # the force: NaN
                self.fault = Status(kind, 0.0, f"the initial state is already past the {kind} "
                                    "limit", state_dict(y0))  # fmt: skip
                return WARNING
        if self.native_run is not None:
            lib, gains, curv = self.native_run
            sc = self.scenario
            hand = compiled.run(lib, gains, curv, sc.params, self.held, sc.tilt_limit,
                                PATH_FRAME_MARGIN, RTOL, ATOL, self.nodes, y0, self.ys, self.us,
                                self.max_steps)  # fmt: skip
            self.steps = hand.steps
            if hand.node == compiled.DONE:
                self.k_done = self.pre_rows = hand.k_done
                self.rows = 1
                return OK
            # on in Python from the last node C reached (an event or a failure follows)
            self.i, self.y, self.h, self.u_held[0] = hand.node, hand.y, hand.h, hand.u_held
            self.k_done = hand.k_done
            if not self.held:  # the law at that node, as the Python loop would have it there
                self.applied[0] = _call(self.law, self.y.tolist(), self.nodes[self.i][0])
            # the samples before that node are C's; the Python loop records from there on
            self.pre_rows = sum(1 for _, k, _ in self.nodes[: self.i] if k is not None)
        # imported here: scipy.integrate costs ~0.25 s at start-up, which a compiled run never
        # needs
        from scipy.integrate import DOP853

        self.dop853 = DOP853
        if self.pre_rows:
            self.rows = 1
            return OK
        return self.advance(0, 0.0)

    def _node(self) -> bool:
        """Node i: a held control instant's u, the solver on to the next node, the sample
        recorded; True where node i is a sample."""
        t0, sample, control = self.nodes[self.i]
        last = self.i == len(self.nodes) - 1
        y, held_dyn = self.y, self.law.held_dynamics
        restart = self.restart and sample is not None
        if restart:
            self.law.interval = sample  # type: ignore[assignment]
            if last:  # no solver from here: the law at the last sample, with its noise
                v = y.tolist()
                self.applied[0] = (_call(self.law, v, t0) if self.law.dynamics is None
                                   else _call_dynamic(self.law, v, t0)[0])
        if control:  # u from the state at t = k T, held until the next control instant
            self.u_held[0] = _call(self.law, y.tolist(), t0)
        if not last:
            t1 = self.nodes[self.i + 1][0]
            solver, h = self.solver, self.h
            if solver is None or control or restart:
                self.solver = self.dop853(
                    self.rhs, t0, y, t1, rtol=RTOL, atol=ATOL, first_step=min(h, t1 - t0),
                    max_step=self.max_step,
                )
                if not control and math.isfinite(h):
                    # resumed mid-run: the step size a carried solver would have
                    self.solver.h_abs = h
            else:  # the same solver on to the next node: its last evaluation is at t0
                solver.t_bound, solver.status = t1, "running"
        self.at_node = True
        if sample is None:
            return False
        self.ys[sample] = y
        self.us[sample] = self.u_held[0] if self.held else self.applied[0]  # at this node
        if held_dyn is not None:
            self.zs[sample] = held_dyn.z_in_force  # type: ignore[index]
        self.k_done = sample + 1
        return True

    def _interval(self) -> Status | None:
        """From node i to node i + 1 (the solver's steps, events located); a failure's status."""
        solver, (t0, _, _) = self.solver, self.nodes[self.i]
        assert solver is not None
        y, applied, watch = self.y, self.applied, self.law.watch
        probe = watch is not None
        if not np.all(np.isfinite(solver.f)):  # step-size control would loop on NaN
            return Status(
                "diverged",
                t0,
                f"the state derivative is not finite at t = {t0:.4f} s (state or control force)",
                state_dict(y),
            )
        sc = self.scenario
        while solver.status == "running":
            y_prev, t_prev = solver.y, solver.t
            if self.steps >= self.max_steps:
                return budget_status(self.law.engine, self.steps, t_prev, state_dict(y_prev))
            self.steps += 1
            message = solver.step()
            if solver.status == "failed":
                return Status(
                    "diverged",
                    t_prev,
                    f"integration failed after t = {t_prev:.4f} s: {message}",
                    state_dict(y_prev),
                )
            u_node = applied[0]
            hit = _event(self.events, solver, y_prev, t_prev)
            if hit is not None:
                kind, t_ev, y_ev = hit
                msg = (
                    f"|tilt| reached {sc.tilt_limit:.3g} rad at t = {t_ev:.4f} s"
                    if kind == "fell"
                    else f"1 - kappa*eps fell to {PATH_FRAME_MARGIN} at t = {t_ev:.4f} s "
                    "(path frame singular)"
                )
                return Status(kind, t_ev, msg, state_dict(y_ev))
            if self.history is not None:
                self.history.add(t_prev, solver.t, solver.dense_output())
            applied[0] = u_node  # not a dense output's extra stage
            if probe:  # after the interval's first step too: memory that acts on the
                # force makes the step control crawl long before the next sample
                probe = False
                v = solver.y.tolist()
                watch.check(solver.t, State(*v[:N_STATE]), PathState(*v[N_STATE:_P]), u_node)  # type: ignore[union-attr]
        self.h, self.y, self.i = solver.h_abs, solver.y, self.i + 1
        self.at_node = False
        if not np.all(np.isfinite(self.y)):
            t1 = self.nodes[self.i][0]
            return Status("diverged", t1, f"non-finite state at t = {t1:.4f} s",
                          state_dict(self.y))  # fmt: skip
        return None

    def advance(self, n: int, t: float) -> int:
        """The nodes up to the next sample (``n``, ``t``: the grid's, implied by the nodes);
        a sample past the slider's travel is flagged for the driver's `sample_status`."""
        rc = self._advance()
        if rc == OK and past_slider_limit(self.scenario, float(self.ys[self.rows - 1, SLIDER])):
            # the run ends at this sample: the compiled loop's later ones are not its
            self.k_done = min(self.k_done, self.rows)
            return FLAGGED
        return rc

    def _advance(self) -> int:
        if self.rows < self.pre_rows:
            self.rows += 1
            return OK
        # Trial steps of an unstable run may overflow; the integrator rejects them, and a
        # state that really diverges is caught, so numpy's warnings would only be noise.
        with np.errstate(over="ignore", invalid="ignore"):
            if not self.at_node and self._node():
                self.rows += 1
                return OK
            while True:
                status = self._interval()
                if status is not None:
                    self.fault = status
                    return WARNING
                if self._node():
                    self.rows += 1
                    return OK

    def steps_taken(self) -> int:
        return self.steps

    def observe(self) -> Observation:
        v = self.ys[self.rows - 1].tolist()
        return Observation(State(*v[:N_STATE]), PathState(*v[N_STATE:_P]),
                           float(self.us[self.rows - 1]))  # fmt: skip

    def finish(self) -> Samples:
        k = self.k_done
        y = self.ys[:k].T.copy()  # contiguous per signal, as P' and the reaction are computed
        x = State(*y[:N_STATE])
        xp, yp = contact_point(x, self.scenario.params)
        u = self.us[:k]
        if self.zs is not None:
            z = self.zs[:k]
        elif self.law.dynamics is not None and len(y) > _P + 2:
            z = y[_P + 2 :].T
        else:
            z = None
        # P' by (12) from the integrated G is the trajectory's; the integral of (14) is kept to
        # check it
        return Samples(
            y[:N_STATE].T, y[N_STATE:_P].T, u, np.column_stack([xp, yp]),
            trajectory_reaction(x, u, self.scenario.params),
            z,
            extras={"contact_point_14_x": y[_P], "contact_point_14_y": y[_P + 1]},
        )  # fmt: skip


def _compiled(
    scenario: Scenario, ctrl: Controller, state_rates: StateRates | None, loop: str
) -> tuple[Any, tuple[float, ...], compiled.Curvature] | None:
    """(library, gains, curvature) where the compiled loop runs this run, else None."""
    if loop == "python":
        return None
    gains, curv = compiled.gains_of(ctrl), compiled.curvature_of(scenario.path)
    perturbed = scenario.control.delayed or scenario.noise is not None
    if gains is None or curv is None or state_rates is not None or perturbed:
        if loop == "compiled":
            what = (
                "controller (not exactly u = -K y)" if gains is None
                else "path type" if curv is None
                else "run with state_rates" if state_rates is not None
                else "run with a feedback delay or noise (the Python loop flies them)"
            )
            raise RuntimeError(f"the compiled analytic loop cannot run this {what}")
        return None
    lib = compiled.load()
    if lib is None:
        if loop == "compiled":
            raise RuntimeError(
                f"the compiled analytic loop is unavailable: {compiled.unavailable()}"
            )
        compiled.warn_unavailable()
        return None
    return lib, gains, curv


def _call(law: Law, v: list[float], t: float) -> float:
    """The law's force at the ODE state ``v`` (floats), the time noted on an error."""
    return law(State(*v[:N_STATE]), PathState(*v[N_STATE:_P]), t)


def _call_dynamic(law: Law, v: list[float], t: float) -> tuple[float, list[float]]:
    """A dynamic controller's (u, dz/dt) at the ODE state ``v`` (floats, z after P')."""
    return law.dynamic(v[_P + 2 :], State(*v[:N_STATE]), PathState(*v[N_STATE:_P]), t)


def _nodes(
    grid: np.ndarray, period: float | None, breaks: Sequence[float] = ()
) -> list[tuple[float, int | None, bool]]:
    """The integrator's nodes in time order: (t [s], the sample index at t or None, whether t
    is a control instant k ``period`` of the held mode). A control instant within 1e-9 of
    the smaller spacing from a sample is that sample. ``breaks``: more nodes (continuous
    mode), where the right-hand side is not smooth; one within 1e-9 of the sample spacing
    from a sample is that sample."""
    samples: list[float] = grid.tolist()
    nodes: list[tuple[float, int | None, bool]]
    if period is None:
        nodes = [(t, k, False) for k, t in enumerate(samples)]
        if not breaks:
            return nodes
        dt = samples[1] - samples[0] if len(samples) > 1 else 1.0
        t_end = samples[-1]
        extra: list[tuple[float, int | None, bool]] = [(b, None, False) for b in breaks
                 if 0 < b < t_end and min(abs(b - t) for t in samples) > 1e-9 * dt]
        return sorted(nodes + extra, key=lambda n: n[0])
    tol = 1e-9 * min(period, samples[1] - samples[0] if len(samples) > 1 else period)
    t_end = samples[-1]
    nodes = []
    j, k = 0, 0
    while k < len(samples):
        tc = j * period
        ts = samples[k]
        if abs(tc - ts) <= tol:
            nodes.append((ts, k, True))
            j, k = j + 1, k + 1
        elif tc < ts:
            if tc < t_end:
                nodes.append((tc, None, True))
            j += 1
        else:
            nodes.append((ts, k, False))
            k += 1
    return nodes


Event = tuple[Callable[[np.ndarray], float], StatusKind]
"""A terminal event: its function of the state (crossing zero from above) and the status."""


def _event(events: Sequence[Event], solver: DOP853, y_prev: np.ndarray,
           t_prev: float) -> tuple[StatusKind, float, np.ndarray] | None:
    """The first terminal event crossed in the solver's last step: (kind, time, state), or None.

    Located on the step's dense output by brentq, as scipy's solve_ivp does.
    """
    from scipy.optimize import brentq

    found = []
    sol = None
    for event, kind in events:
        g0, g1 = event(y_prev), event(solver.y)
        if g0 > 0 and g1 <= 0:
            sol = sol or solver.dense_output()
            t_ev = brentq(lambda t, ev=event, sol=sol: ev(sol(t)), t_prev, solver.t, xtol=4 * EPS)
            found.append((t_ev, kind, sol(t_ev)))
    if not found:
        return None
    t_ev, kind, y_ev = min(found, key=lambda f: f[0])
    return kind, t_ev, y_ev
