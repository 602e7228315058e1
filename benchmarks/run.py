"""Benchmarks of unicycle-mj, as ratios measured side by side in one run (medians).

    python benchmarks/run.py [--json FILE|-] [--repeats N] [--only SECTION,...]

Absolute times on shared machines mean little; each ratio below is the median over repeats of
two measurements taken back to back (its range is under ``timing``). The raw rate is mj_step
as the mujoco bindings set MuJoCo up, its profiling timers on; the project's runs step with
them off (`unicycle_mj.sim.simulate.mujoco_timer_off`): untimed_vs_raw is that gain alone, and
the keys ending in _untimed (or _untimed_physics) are their key's ratio against the raw rate
without timers too: like for like, the loops' own cost. Targets (`TARGETS`; on the raw rate, as the
keys were defined; the untimed keys say how much of that the timers are):
driver_vs_raw (the compiled loop, continuous control), python_driver_vs_raw
(the Python loop, u held over each step); open_loop_vs_raw, the ceiling of driver_vs_raw: the
MuJoCo steps of the same closed-loop run replayed open loop (mj_step with the run's recorded
force set per sample, nstep in C, timers off) over the raw rate; analytic_vs_mujoco
(the analytic model's default loop, compiled; analytic_python_vs_mujoco is its Python loop),
logging_vs_sim (logging_fixed_vs_sim: its part without data: the sinks, the blueprint,
the file; the _fast keys: paper-fast alone),
compare_vs_physics (``unicycle-mj compare`` end to end in a fresh process over the raw
mj_step time of the steps it simulates), sweep_vs_raw (simulated steps per second per
core in a sweep over the raw step rate), sweep_speedup on 2 cores
(worker processes), sweep_threads_speedup with two free cores (two threads of one
process: the compiled loops step without the GIL, nothing starts or imports).
gym_<model>_vs_stepper (where the extra ``gym`` is installed): environment steps per second
(`unicycle_mj.gym`, the paper's law as the agent, one control period of 10 ms a step) over the
same model's own closed loop stepping the same held run with the law in-process (its
``stepper``, `analytic.driver.ClosedLoop`), interleaved, per registered model; the environment's
cost is the hand-over to the agent at each control instant. gym_<model>_steps_per_s: the
environment's rate; gym_vector_vs_single: four analytic environments in a SyncVectorEnv,
environment steps per second over one environment's.
suite_cpu_s and suite_wall_s (``--only suite``, not in the default sections): the whole test
suite as ``make test`` runs it, its CPU [s] (pytest and every process it waited for) and wall [s].
fidelity_quick_vs_pair is the quick fidelity study (the test suite's version) against one
paired run of the same preset; the test suite asserts no times, so a study that becomes slow
shows here.
"""

from __future__ import annotations

import argparse
import compileall
import dataclasses
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from contextlib import nullcontext
from pathlib import Path

import mujoco

from analytic.controllers import default_controller
from analytic.presets import PRESETS, preset
from analytic.scenario import CONTINUOUS, ControlMode
from analytic.simulate import simulate as simulate_analytic
from analytic.state import PathState, State
from unicycle_mj.comparison import run_models, run_prefixes
from unicycle_mj.sim.model import ACTUATOR, DEFAULT_SETTINGS, load_model
from unicycle_mj.sim.simulate import mujoco_timer_off
from unicycle_mj.sim.simulate import simulate as simulate_mujoco
from unicycle_mj.sim.state import write_state
from unicycle_mj.studies.fidelity import fidelity_study
from unicycle_mj.studies.sweep import grid, run_sweep
from unicycle_mj.view.layout import blueprint, log_comparisons
from unicycle_mj.view.sinks import send

PRESET = "paper-fast"
STARTUP_IMPORTS = "import unicycle_mj.cli, unicycle_mj.comparison, unicycle_mj.view.layout"


def cpu_seconds() -> float:
    """CPU time [s] of this process and of its waited-for children (workers, commands)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


CLOCKS = {"wall": time.perf_counter, "cpu": cpu_seconds}
CLOCK_HELP = (
    "wall: elapsed time (a quiet machine); cpu: CPU time used, what a machine shared by other "
    "work still measures (the ratios of work; sweep_speedup is always by the wall clock)"
)
clock = time.perf_counter


def timed(fn: Callable[[], object]) -> float:
    t = clock()
    fn()
    return clock() - t


def raw_step_rate(n: int = 20000, timers: bool = True) -> float:
    """mj_step calls per second of the default model in C (nstep), the driver's options; with
    MuJoCo's profiling timers as the bindings set them, or (``timers=False``) off, as the
    project's runs step (`mujoco_timer_off`)."""
    sc = preset(PRESET)
    m = load_model(sc.params, settings=DEFAULT_SETTINGS)
    d = mujoco.MjData(m)
    write_state(d, State(w2=sc.speed / sc.params.radius), sc.params)
    mujoco.mj_forward(m, d)
    with nullcontext() if timers else mujoco_timer_off():
        return n / timed(lambda: mujoco.mj_step(m, d, nstep=n))


def driver_step_rate(loop: str = "auto", control: ControlMode = CONTINUOUS) -> float:
    """MuJoCo steps per second of the closed loop on ``PRESET`` (``loop`` of `LOOPS`)."""
    sc = dataclasses.replace(preset(PRESET), control=control)
    m = load_model(sc.params, settings=DEFAULT_SETTINGS)
    ctrl = default_controller(sc)
    n_steps = sc.n_steps * round(sc.sample_dt / m.opt.timestep)
    return n_steps / timed(lambda: simulate_mujoco(sc, ctrl, model=m, loop=loop))


def open_loop_forces() -> tuple[list[float], int]:
    """The force per sample of a closed-loop run on ``PRESET`` (continuous control, the
    compiled loop) and the MuJoCo steps per sample, for `open_loop_step_rate`."""
    sc = preset(PRESET)
    m = load_model(sc.params, settings=DEFAULT_SETTINGS)
    tr = simulate_mujoco(sc, default_controller(sc), model=m)
    return tr.force[:-1].tolist(), round(sc.sample_dt / m.opt.timestep)


def open_loop_step_rate(forces: list[float], n_sub: int) -> float:
    """mj_step calls per second of ``PRESET``'s run replayed open loop: from its initial
    state, each sample's recorded force set, then ``n_sub`` steps in C (nstep), the profiling
    timers off as in the run."""
    sc = preset(PRESET)
    m = load_model(sc.params, settings=DEFAULT_SETTINGS)
    d = mujoco.MjData(m)
    write_state(d, sc.initial_state(), sc.params)
    mujoco.mj_forward(m, d)
    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, ACTUATOR)

    def replay() -> None:
        for u in forces:
            d.ctrl[a] = u
            mujoco.mj_step(m, d, nstep=n_sub)

    with mujoco_timer_off():
        return len(forces) * n_sub / timed(replay)


def preset_steps(names) -> int:
    """MuJoCo steps the runs of ``names`` simulate at the default timestep."""
    dt = DEFAULT_SETTINGS.timestep
    return sum(preset(n).n_steps * round(preset(n).sample_dt / dt) for n in names)


def _raw(rates: list[float]) -> float:
    """A raw step rate measured now (appended to ``rates``)."""
    rates.append(raw_step_rate())
    return rates[-1]


def _raw_and_untimed(rates: list[float]) -> tuple[float, float]:
    """`_raw`, then the raw rate with MuJoCo's timers off, measured just after it."""
    return _raw(rates), raw_step_rate(timers=False)


def logging_time(runs: list, path: Path) -> float:
    return timed(lambda: log_comparisons(runs, path))


def fixed_logging_time(runs: list, path: Path) -> float:
    """`logging_time` without the data: the sinks, the blueprint of ``runs`` and the file."""
    return timed(lambda: send(lambda rec: None, blueprint(run_prefixes(runs), runs), path))


def command_time(argv: list[str], cwd: str) -> float:
    t = clock()
    subprocess.run(argv, check=True, capture_output=True, cwd=cwd)
    return clock() - t


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE|-")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="wall", help=CLOCK_HELP)
    ap.add_argument("--only", type=_sections, default=DEFAULT_SECTIONS,
                    metavar="SECTION[,SECTION]",
                    help=f"only these sections, of {', '.join(SECTIONS)} (default: all but "
                    "suite; gym: the Gymnasium environment's keys; suite: the whole test suite "
                    "once a repeat, ~6 min)")
    a = ap.parse_args()
    global clock
    clock = CLOCKS[a.clock]
    n = a.repeats
    out: dict[str, float] = {}
    timing: dict[str, float] = {}

    def record(key: str, values: list[float]) -> None:
        out[key] = statistics.median(values)
        timing[f"{key}_range"] = [min(values), max(values)]

    if "loops" in a.only:
        loops_section(n, record)
    if "analytic" in a.only:
        analytic_section(n, record)
    if "logging" in a.only:
        logging_section(n, record)
    if "compare" in a.only:
        compare_section(n, record)
    if "gym" in a.only:
        gym_section(n, record)
    if "fidelity" in a.only:
        fidelity_section(n, record)
    if "sweep" in a.only:
        sweep_section(n, record, a.clock)
    if "suite" in a.only:
        suite_section(n, record)
    return _report(a, out, timing, n)


SECTIONS = ("loops", "analytic", "logging", "compare", "gym", "fidelity", "sweep", "suite")
DEFAULT_SECTIONS = SECTIONS[:-1]


def _sections(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    bad = [t for t in names if t not in SECTIONS]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected sections of {', '.join(SECTIONS)}, comma-separated")
    return names


Record = Callable[[str, list[float]], None]


def loops_section(n: int, record: Record) -> None:
    """The compiled and Python loops of ``PRESET`` and its open-loop replay against raw
    mj_step, each against a raw rate taken just before it."""
    held = ControlMode("held", DEFAULT_SETTINGS.timestep)
    raw, drv, drv_held, py_held, py_cont, open_loop = [], [], [], [], [], []
    untimed, drv_untimed, py_untimed = [], [], []
    forces = open_loop_forces()
    for _ in range(n):  # each loop against a raw rate taken just before it
        rate, off = _raw_and_untimed(raw)
        untimed.append(off / rate)
        loop_rate = driver_step_rate()
        drv.append(loop_rate / rate)
        drv_untimed.append(loop_rate / off)
        drv_held.append(driver_step_rate(control=held) / _raw(raw))
        rate, off = _raw_and_untimed(raw)
        loop_rate = driver_step_rate("python", held)
        py_held.append(loop_rate / rate)
        py_untimed.append(loop_rate / off)
        py_cont.append(driver_step_rate("python") / _raw(raw))
        open_loop.append(open_loop_step_rate(*forces) / _raw(raw))
    record("raw_steps_per_s", raw)
    record("untimed_vs_raw", untimed)
    record("driver_vs_raw", drv)
    record("driver_vs_untimed", drv_untimed)
    record("driver_held_vs_raw", drv_held)
    record("python_driver_vs_raw", py_held)
    record("python_driver_vs_untimed", py_untimed)
    record("python_continuous_vs_raw", py_cont)
    record("open_loop_vs_raw", open_loop)


def logging_section(n: int, record: Record) -> None:
    """The logging of the main job's comparisons against their simulation."""
    with tempfile.TemporaryDirectory() as tmp:
        # the main job's paired runs (both presets), then the shortest one alone
        for key, names in (("logging_vs_sim", PRESETS), ("logging_vs_sim_fast", [PRESET])):
            ratios, fixed = [], []
            for _ in range(n):
                t0 = clock()
                runs = [run_models(preset(name)) for name in names]
                t_sim = clock() - t0
                ratios.append(logging_time(runs, Path(tmp) / "bench.rrd") / t_sim)
                fixed.append(fixed_logging_time(runs, Path(tmp) / "bench.rrd") / t_sim)
            record(key, ratios)
            record(key.replace("logging", "logging_fixed"), fixed)


def compare_section(n: int, record: Record) -> None:
    """``unicycle-mj compare`` end to end in a fresh process over the raw mj_step time of the
    steps it simulates; the imports it pays before it runs anything."""
    raw: list[float] = []
    # the project's bytecode first, as an install writes it (a machine that sets
    # PYTHONDONTWRITEBYTECODE would have each command compile ~170 modules, ~0.1 s)
    for package in ("analytic", "unicycle_mj"):
        compileall.compile_dir(Path(__file__).resolve().parent.parent / package, quiet=1)
    with tempfile.TemporaryDirectory() as tmp:
        exe = str(Path(sys.executable).with_name("unicycle-mj"))
        steps = preset_steps(PRESETS)
        compare, vs_physics, vs_untimed = [], [], []
        for _ in range(n):
            rate, off = _raw_and_untimed(raw)
            t = command_time([exe, "compare", "--out", "c.rrd"], tmp)
            compare.append(t)
            vs_physics.append(t / (steps / rate))
            vs_untimed.append(t / (steps / off))
        record("compare_s", compare)
        record("compare_vs_physics", vs_physics)
        record("compare_vs_untimed_physics", vs_untimed)
        base = [command_time([sys.executable, "-c", "pass"], tmp) for _ in range(n)]
        imp = [
            # what `compare` imports before it runs anything (the CLI itself imports lazily)
            command_time([sys.executable, "-c", STARTUP_IMPORTS], tmp)
            for _ in range(n)
        ]
        record("import_s", [i - b for i, b in zip(imp, base, strict=True)])
        # the robustness study's quick version on one preset (analytic and MuJoCo, two
        # workers; target: within a minute on two cores); a minute a repeat, so at most two
        record("robustness_quick_s", [
            command_time([exe, "robustness", "--preset", PRESET, "--quick", "--jobs", "2",
                          "--out", "", "--quiet"], tmp)
            for _ in range(min(n, 2))
        ])



def suite_section(n: int, record: Record) -> None:
    """The test suite as ``make test`` runs it (``pytest -q``, every test) in a fresh process,
    once a repeat: its CPU (user + system, pytest and every process it waited for) and wall."""
    root = Path(__file__).resolve().parent.parent
    cpu, wall = [], []
    for _ in range(n):
        c0, t0 = cpu_seconds(), time.perf_counter()
        subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
                       check=True, capture_output=True, cwd=root)
        wall.append(time.perf_counter() - t0)
        cpu.append(cpu_seconds() - c0)
    record("suite_cpu_s", cpu)
    record("suite_wall_s", wall)


def fidelity_section(n: int, record: Record) -> None:
    # the quick fidelity study against one paired run, interleaved
    ratios = []
    for _ in range(n):
        t_pair = timed(lambda: run_models(preset(PRESET)))
        ratios.append(timed(lambda: fidelity_study(quick=True)) / t_pair)
    record("fidelity_quick_vs_pair", ratios)


def sweep_section(n: int, record: Record, clock_name: str) -> None:
    """A 20-point sweep on one worker, on two worker processes and on two threads of this
    process, interleaved (3 repeats): the speedups by the wall clock, steps per core."""
    raw: list[float] = []
    points = grid(
        None,
        {
            "speed": [1.0, 2.0, 3.0, 4.0, 5.0],
            "path.offset": [0.5, 1.0],
            "path.length": [10.0, 14.0],
        },
    )  # 20 paired runs
    sweep_steps = sum(
        p.maneuver.scenario.n_steps * round(p.maneuver.scenario.sample_dt / DEFAULT_SETTINGS.timestep)
        for p in points
    )
    speedups, thread_speedups, per_core, per_core_untimed = [], [], [], []
    for _ in range(3):
        w = time.perf_counter()
        run_sweep(points, jobs=1)
        w1 = time.perf_counter() - w
        rate, off = _raw_and_untimed(raw)
        w, c = time.perf_counter(), clock()
        run_sweep(points, jobs=2)
        w2, c2 = time.perf_counter() - w, clock() - c
        speedups.append(w1 / w2)
        # per core: over 2 x the elapsed time, or over the CPU time the workers used
        steps_per_core = sweep_steps / (2 * w2 if clock_name == "wall" else c2)
        per_core.append(steps_per_core / rate)
        per_core_untimed.append(steps_per_core / off)
        # two threads of this process (the compiled loops step without the GIL)
        w = time.perf_counter()
        run_sweep(points, jobs=2, threads=True)
        thread_speedups.append(w1 / (time.perf_counter() - w))
    record("sweep_speedup", speedups)
    record("sweep_threads_speedup", thread_speedups)
    record("sweep_vs_raw", per_core)
    record("sweep_vs_untimed", per_core_untimed)


def analytic_section(n: int, record: Record) -> None:
    """The analytic run of ``PRESET`` (its default loop, compiled, and its Python loop) and
    the MuJoCo run, interleaved: their ratios and times [s]."""
    sc = preset(PRESET)
    ctrl = default_controller(sc)
    m = load_model(sc.params)
    simulate_analytic(sc, ctrl)  # the compiled library loaded (built at first use)
    times: dict[str, list[float]] = {"compiled": [], "python": [], "mujoco": []}
    for _ in range(n):
        times["compiled"].append(timed(lambda: simulate_analytic(sc, ctrl)))
        times["mujoco"].append(timed(lambda: simulate_mujoco(sc, ctrl, model=m)))
        times["python"].append(timed(lambda: simulate_analytic(sc, ctrl, loop="python")))
    mj = times["mujoco"]
    record("analytic_vs_mujoco", [t / u for t, u in zip(times["compiled"], mj, strict=True)])
    record("analytic_python_vs_mujoco", [t / u for t, u in zip(times["python"], mj, strict=True)])
    record("analytic_s", times["compiled"])
    record("analytic_python_s", times["python"])
    record("mujoco_s", mj)


def gym_section(n: int, record: Record) -> None:
    """Environment steps per second against the model's own stepping, per registered model
    with a stepper, interleaved (none without the extra ``gym``)."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None:
        print("gym: gymnasium is not installed (the extra gym); no gym keys", file=sys.stderr)
        return
    from dataclasses import replace

    import numpy as np

    from analytic.controllers import ActuatorLimit
    from unicycle_mj.gym import DEFAULT_ACTUATOR_LIMIT, UnicycleEnv, held_scenario, vector_env
    from unicycle_mj.simulators import SIMULATORS

    sc = held_scenario(replace(preset("paper-slow"), duration=2.0), 0.01)
    ctrl = default_controller(sc)
    limited = ActuatorLimit(ctrl, DEFAULT_ACTUATOR_LIMIT)

    def policy(obs: np.ndarray) -> np.ndarray:
        return np.array([ctrl.force(State(*obs[:10]), PathState(*obs[10:]))])

    def episode(env: UnicycleEnv) -> None:
        obs, _ = env.reset(seed=0)
        while True:
            obs, _, term, trunc, _ = env.step(policy(obs))
            if term or trunc:
                return

    for sim in SIMULATORS.values():
        if sim.stepper is None or sim.unavailable() is not None:
            continue
        env = UnicycleEnv(model=sim.name, scenario=sc)
        settings = sim.default_settings()
        episode(env)  # warm: models built, libraries loaded
        ratios, rates = [], []
        for _ in range(n):
            t_raw = timed(lambda: sim.stepper(sc, limited, settings).run())  # noqa: B023
            t_env = timed(lambda: episode(env))  # noqa: B023
            ratios.append(t_raw / t_env)
            rates.append(sc.n_steps / t_env)
        key = sim.name.replace("-", "_")
        record(f"gym_{key}_vs_stepper", ratios)
        record(f"gym_{key}_steps_per_s", rates)
        env.close()

    envs, single = vector_env(4, scenario=sc), UnicycleEnv(scenario=sc)

    def vector_episode() -> None:
        obs, _ = envs.reset(seed=0)
        for _ in range(sc.n_steps):
            obs, *_ = envs.step(np.array([policy(row) for row in obs]))

    ratios = []
    for _ in range(n):
        t_one = timed(lambda: episode(single))
        ratios.append(4 * t_one / timed(vector_episode))
    record("gym_vector_vs_single", ratios)
    envs.close()


TARGETS: dict[str, tuple[str, float]] = {
    "driver_vs_raw": (">=", 0.85),
    "python_driver_vs_raw": (">=", 0.7),
    "analytic_vs_mujoco": ("<=", 0.5),
    "logging_vs_sim": ("<=", 0.1),
    "compare_vs_physics": ("<=", 2.5),
    "sweep_vs_raw": (">=", 0.7),
    "sweep_speedup": (">=", 1.7),
    "sweep_threads_speedup": (">=", 1.8),
    "suite_cpu_s": ("<=", 240.0),
}
"""Each targeted key's target (the module docstring says what each measures): the median of
its repeats against it."""


def meets(key: str, value: float) -> bool | None:
    """Whether ``value`` of ``key`` meets its target (None: the key has none)."""
    if key not in TARGETS:
        return None
    op, bound = TARGETS[key]
    return value >= bound if op == ">=" else value <= bound


def _report(a: argparse.Namespace, out: dict, timing: dict, n: int) -> int:
    met = {k: meets(k, v) for k, v in out.items() if k in TARGETS}
    report = {**out, "timing": timing, "repeats": n, "preset": PRESET, "clock": a.clock,
              "targets": {k: {"target": " ".join(map(str, TARGETS[k])), "met": m}
                          for k, m in met.items()}}
    for k, v in out.items():
        lo, hi = timing[f"{k}_range"]
        verdict = (f"  target {TARGETS[k][0]} {TARGETS[k][1]:g}: "
                   f"{'met' if met[k] else 'NOT met'}") if k in met else ""
        print(f"{k:<26} {v:.4g} [{lo:.4g}-{hi:.4g}]{verdict}",
              file=sys.stderr if a.json == "-" else sys.stdout)
    if a.json:
        text = json.dumps(report, indent=2)
        if a.json == "-":
            print(text)
        else:
            Path(a.json).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
