"""One ``cmd_*`` per subcommand: inputs checked, the work, the outputs; no parsing here."""

from __future__ import annotations

import argparse
import functools
import importlib
import threading
from collections.abc import Callable
from contextlib import contextmanager
from types import ModuleType
from typing import Any

from analytic.errors import InvalidInputError
from unicycle_mj.cli.maneuvers import (
    _has_base,
    apply_sets,
    check_inputs,
    check_work,
    flag_overrides,
    maneuvers_from_args,
    parse_poles,
    set_items,
)
from unicycle_mj.cli.outputs import (
    RUN,
    check_outputs,
    emit_json,
    export_step,
    progress_for,
    say,
    serve_until_stopped,
    web_step,
)
from unicycle_mj.cli.text import fmt, format_run, split_timing, sweep_table
from unicycle_mj.lifetime import imports_uncollected


def accepts(func: Any, name: str) -> bool:
    """Whether ``func`` takes a keyword argument ``name``."""
    import inspect

    try:
        params = inspect.signature(func).parameters
    except (TypeError, ValueError):
        return False
    return name in params


def cmd_gains(a: argparse.Namespace) -> int:
    from analytic.gains import PAPER_POLES, closed_loop_eigenvalues, gains
    from analytic.params import TABLE_1

    check_outputs(a)
    poles = parse_poles(a.poles) if a.poles else PAPER_POLES
    k = gains(a.speed, poles, TABLE_1)
    ev = closed_loop_eigenvalues(a.speed, k, TABLE_1)
    report = {**k.as_dict(), "closed_loop_eigenvalues": [[z.real, z.imag] for z in ev]}
    units = {
        "D_tilt": "N s",
        "D_r": "N s/m",
        "P_tilt": "N",
        "P_r": "N/m",
        "P_lateral": "N/m",
        "P_heading": "N",
    }
    lines = [f"gains at v = {a.speed:g} m/s, poles {', '.join(f'{p:g}' for p in poles)}"]
    lines += [f"  {n:<10} {v:>12.2f} {units[n]}" for n, v in k.as_dict().items()]
    lines.append("  closed-loop eigenvalues: " + ", ".join(f"{z:.4g}" for z in ev))
    say(a, "\n".join(lines))
    emit_json(report, a.json)
    return 0


def cmd_scenarios(a: argparse.Namespace) -> int:
    """The shipped scenarios, one line each: the name ``--scenario`` takes, the description."""
    from unicycle_mj.scenario_file import shipped_scenarios

    found = shipped_scenarios()
    width = max((len(n) for n in found), default=0)
    print("\n".join(f"{n:<{width}}  {s.description}" for n, s in found.items()))
    return 0


def cmd_schema(a: argparse.Namespace) -> int:
    """The JSON Schema ``a.which`` (scenario or report), generated from the code."""
    from unicycle_mj.cli.schema import schema_text

    print(schema_text(a.which), end="")
    return 0


def cmd_study(a: argparse.Namespace) -> int:
    """Run a registered study: its table, its JSON and (if it draws one) its Rerun chart."""
    from unicycle_mj.studies import STUDIES

    study = STUDIES[a.command]
    fig = getattr(a, "figure", None)
    if fig:
        from unicycle_mj.view.figure import check_format, require_matplotlib

        require_matplotlib()
        check_format(fig, "--figure")
    check_outputs(a)
    out = getattr(a, "out", None)
    web = web_step(a)
    options = {o.kwargs.get("dest", o.flag.lstrip("-").replace("-", "_")): None
               for o in study.options}
    kwargs = {k: getattr(a, k) for k in options}
    if study.scenarios:
        kwargs["maneuvers"] = maneuvers_from_args(a)
        check_inputs(kwargs["maneuvers"])
        check_work(a, kwargs["maneuvers"])
    module = study.load()
    if hasattr(module, "check"):  # the study's own input checks, before any work or output
        module.check(**kwargs)
    progress = progress_for(a, study.name)
    if accepts(module.run, "progress"):  # a study that reports its own stages
        kwargs["progress"] = progress
    progress.stage("running")
    with progress:
        result = module.run(**kwargs)
    if fig:  # the files first, then stdout (see cmd_compare)
        progress.stage(f"writing {fig}")
        module.figure(result, fig)
    progress.stage("done")
    say(a, result.text())
    emit_json(split_timing(result.as_dict()), a.json)
    if out and hasattr(module, "log"):
        from unicycle_mj.view.sinks import file_recording

        progress.stage(f"writing {out}")
        with file_recording(out) as rec:
            module.log(result, rec)
        say(a, f"recording written to {out}")
        web()
    if fig:
        say(a, f"figure written to {fig}")
    return 0 if getattr(result, "passed", True) else 1


def cmd_simulate(a: argparse.Namespace) -> int:
    from unicycle_mj.simulators import simulator

    if a.viewer:  # no window can open: say so before any work
        from unicycle_mj.sim.viewer import check_display

        check_display()
    (man,) = maneuvers_from_args(a, default_presets=False)
    sim = simulator(a.model)
    settings = man.settings.get(a.model)
    check_inputs([man])
    check_work(a, [man], [a.model])
    check_outputs(a)
    export = export_step(a, [man.scenario.name])
    traj = sim.simulate(man.scenario, man.controller, settings)
    report = {**traj.summary(), "warnings": traj.warnings}
    m = report["max_abs"]
    # the files first, then stdout: a reader that leaves (`| true`, `| head`) loses no file
    if a.json != "-":
        emit_json(report, a.json)
    exported = export([({a.model: traj}, man.scenario)])
    say(
        a,
        f"{man.scenario.name} on {a.model}: status {report['status']}"
        + (
            f" at t = {traj.status.time:.3f} s ({traj.status.message})"
            if not traj.status.ok
            else ""
        )
        + f"\n  u_max {fmt(report['u_max'])} N, max|eps| {fmt(m['lateral_error'])} m, "
        f"max|theta| {fmt(m['heading_error'])} rad, max|tilt| {fmt(m['tilt'])} rad, "
        f"max|r| {fmt(m['slider_pos'])} m"
        + "".join(f"\n  {a.model} warning: {w}" for w in traj.warnings),
    )
    emit_json(report, a.json if a.json == "-" else None)
    if exported:
        say(a, exported)
    require_path_frame(man.scenario, [traj])
    if a.viewer:
        from unicycle_mj.sim.viewer import replay

        say(a, "replaying in MuJoCo's viewer; close its window to end")
        replay(traj, man.scenario.params)
    return 0


def require_path_frame(scenario, trajectories) -> None:
    """A path too sharp for the path frame (1 - kappa*eps -> 0) is a bad input."""
    err = path_frame_error(scenario, trajectories)
    if err is not None:
        raise err


def path_frame_error(scenario, trajectories) -> InvalidInputError | None:
    """The error of `require_path_frame`, or None."""
    for tr in trajectories:
        if tr.status.kind == "left_path":
            kmax = scenario.path.max_curvature
            d = scenario.path.describe()
            shape = ", ".join(f"{k} {v}" for k, v in d.items() if k != "type")
            return InvalidInputError(
                f"the {d['type']} path ({shape}; kmax {kmax:.4g} 1/m) is too sharp: on "
                f"{tr.model}, 1 - kappa*eps reached 0 at t = {tr.status.time:.3f} s; expected a "
                "gentler path (a longer lane change or a smaller offset)"
            )
    return None


def import_meanwhile(name: str, prepare: str | None = None) -> Callable[[], ModuleType]:
    """Start importing module ``name`` in a thread, then calling its function ``prepare`` if
    given; the returned call waits for it (and imports it here, as usual, should the thread
    have failed: the error is then this thread's)."""
    box: dict[str, ModuleType] = {}

    def load() -> None:
        try:
            with imports_uncollected():
                module = importlib.import_module(name)
                if prepare is not None:
                    getattr(module, prepare)()
            box["module"] = module
        except BaseException:  # noqa: BLE001 - imported again below, where it raises
            pass

    thread = threading.Thread(target=load, name=f"import {name}", daemon=True)
    thread.start()

    def result() -> ModuleType:
        thread.join()
        return box.get("module") or importlib.import_module(name)

    return result


def cmd_compare(a: argparse.Namespace) -> int:
    from unicycle_mj.comparison import concurrently, run_models, usable_cores
    from unicycle_mj.files import is_stdout
    from unicycle_mj.verdict import parse_tolerances
    from unicycle_mj.view.recorder import stop as stop_recorders
    from unicycle_mj.view.recorder import take as take_recorder

    maneuvers = maneuvers_from_args(a)
    tolerances = [parse_tolerances(a.tolerances or (), m.models) for m in maneuvers]
    check_inputs(maneuvers)
    check_work(a, maneuvers)
    check_outputs(a)  # so does an output that cannot be written
    if a.screenshot and not a.out:
        raise InvalidInputError("--screenshot needs a recording: give --out FILE.rrd")
    check_screenshot_time(a.screenshot_time, a.screenshot, maneuvers)
    if a.live and not (a.spawn or a.connect):
        raise InvalidInputError("--live streams to a viewer; expected --spawn or --connect URL")
    web = web_step(a)
    export = export_step(a, [m.scenario.name for m in maneuvers])
    live = live_stream(a, maneuvers) if a.live else None
    viewers = {} if live is not None else {"spawn": a.spawn, "connect_url": a.connect}
    # Rerun (about a third of the command's CPU) is imported while the models fly: by the
    # recorder process where the command writes only a file (`unicycle_mj.view.recorder`),
    # else in a thread here, and then the comparisons fly on the other cores (on two: one
    # after another). The models of each comparison fly at once: the compiled loops step
    # without the GIL. A live stream shows one model after another.
    logs = bool(a.out or a.serve or any(viewers.values()))
    to_file_only = (bool(a.out) and not is_stdout(a.out)  # stdout: the command's own
                    and not (a.serve or a.screenshot or any(viewers.values()) or live))
    recorder = take_recorder() if to_file_only else None
    if recorder is None:
        stop_recorders()  # one started for this command line and not needed (`--ser`)
    layout = (import_meanwhile("unicycle_mj.view.layout",
                               "prepare_to_record" if recorder else "prepare")
              if logs else None)
    if live is None:
        runs = concurrently([
            functools.partial(run_models, m.scenario, m.controller, m.models, m.settings, tol,
                              threads=True)
            for m, tol in zip(maneuvers, tolerances, strict=True)],
            workers=max(1, usable_cores() - 1) if logs and not recorder else None)
    else:
        runs = [run_models(m.scenario, m.controller, m.models, m.settings, tol,
                           watch=live.watch(i))
                for i, (m, tol) in enumerate(zip(maneuvers, tolerances, strict=True))]
    verdicts = [r.verdict for r in runs]
    report = {"passed": all(v.passed for v in verdicts), "runs": [r.report() for r in runs]}
    table = "\n\n".join(format_run(r) for r in runs)
    # the files first, then stdout: a reader that leaves (`| true`, `| head`) loses no file
    if a.json != "-":
        emit_json(report, a.json)
    exported = export([(r.runs, r.scenario) for r in runs])

    def log_comparisons(*args: Any, **kwargs: Any) -> Any:
        module = layout() if layout is not None else importlib.import_module(
            "unicycle_mj.view.layout")
        return module.log_comparisons(*args, **kwargs)


    if live is not None:  # the viewer has the samples: the rest to it, the file as without
        live.finish(runs)
        live.recording.disconnect()
    for r in runs:
        err = path_frame_error(r.scenario, list(r.runs.values()))
        if err is not None:  # a bad input, but the recording shows what happened: keep it
            if a.out:
                log_comparisons(runs, a.out)
                err = InvalidInputError(f"{err}; the recording was written to {a.out!r}")
            say(a, table)
            emit_json(report, a.json if a.json == "-" else None)
            if exported:
                say(a, exported)
            raise err
    logged = None
    if recorder is not None:
        assert layout is not None
        layout().record_comparisons(runs, a.out, recorder)
    elif logs:
        logged = log_comparisons(
            runs, a.out or None, serve=a.serve, host=a.host, port=a.port, **viewers
        )
    if a.screenshot:
        from unicycle_mj.view.screenshot import screenshot

        screenshot(a.out, a.screenshot, size=(1920, 1080), time=a.screenshot_time)
    say(a, table)
    emit_json(report, a.json if a.json == "-" else None)
    if exported:
        say(a, exported)
    if a.out:
        say(a, f"recording written to {a.out}")
    if a.screenshot:
        say(a, f"screenshot written to {a.screenshot}")
    if a.serve and logged is not None:
        serve_until_stopped(a, logged)
    web()
    return check_verdicts(a, verdicts)


def live_stream(a: argparse.Namespace, maneuvers):
    """The --live stream to the --connect or --spawn viewer, open before the runs."""
    from unicycle_mj.comparison import unique_names
    from unicycle_mj.view.live import LiveStream
    from unicycle_mj.view.sinks import live_recording

    rec = live_recording(spawn=a.spawn, connect_url=a.connect)
    prefixes = unique_names([m.scenario.name for m in maneuvers])  # as run_prefixes
    return LiveStream(rec, prefixes, [m.models for m in maneuvers])


def check_screenshot_time(time: float | None, shot: str | None, maneuvers) -> None:
    """--screenshot-time T: with --screenshot, a finite T within the longest maneuver."""
    import math

    if time is None:
        return
    if not shot:
        raise InvalidInputError("--screenshot-time needs --screenshot FILE.png")
    longest = max(m.scenario.t_end for m in maneuvers)
    if not (math.isfinite(time) and 0 <= time <= longest):
        raise InvalidInputError(
            f"--screenshot-time {time:g} is outside the run; expected 0 to {longest:g} s"
        )


def check_verdicts(a: argparse.Namespace, verdicts) -> int:
    """With --check: one line per failing signal on stderr and exit 1 where any failed."""
    import sys

    failures = [line for v in verdicts for line in v.failures]
    if not a.check or not failures:
        return 0
    for line in failures:
        print(f"unicycle-mj {a.command}: check failed: {line}", file=sys.stderr)
    return 1


def cmd_figure(a: argparse.Namespace) -> int:
    """The paper's Fig. 3 (`unicycle_mj.view.figure`): a column per maneuver, every model."""
    from unicycle_mj.comparison import run_models
    from unicycle_mj.view.figure import check_format, require_matplotlib, save

    require_matplotlib()
    check_format(a.out)
    maneuvers = maneuvers_from_args(a)
    check_inputs(maneuvers)
    check_work(a, maneuvers)
    check_outputs(a)
    runs = [run_models(m.scenario, m.controller, m.models, m.settings) for m in maneuvers]
    report = {"runs": [r.report() for r in runs], "figure": a.out}  # compare's runs, drawn
    save(runs, a.out)  # the files first, then stdout (see cmd_compare)
    if a.json != "-":
        emit_json(report, a.json)
    say(a, "\n\n".join(format_run(r) for r in runs))
    emit_json(report, a.json if a.json == "-" else None)
    say(a, f"figure written to {a.out}")
    return 0


def cmd_sweep(a: argparse.Namespace) -> int:
    from unicycle_mj.scenario_file import override
    from unicycle_mj.studies.sweep import (
        DEFAULT_BASE,
        axes_from_options,
        export_targets,
        grid,
        log_sweep,
        run_sweep,
        summarize,
    )

    if a.jobs < 1:
        raise InvalidInputError(f"--jobs {a.jobs} is invalid; expected a whole number >= 1")
    if _has_base(a):
        (base,) = maneuvers_from_args(a, default_presets=False)
        spec = base.spec  # the flags and --set applied
    else:
        spec = apply_sets(override(DEFAULT_BASE, flag_overrides(a)), set_items(a))
    axes = axes_from_options(
        speeds=a.speeds, offsets=a.offsets, lengths=a.lengths, vary=a.vary or (), base=spec
    )
    from unicycle_mj.bounds import check_grid_size

    check_grid_size(axes, a.max_points)  # before a single point is built

    def check(point) -> None:
        check_inputs([point.maneuver])
        check_work(a, [point.maneuver])

    points = grid(spec, axes, None, check)
    # every point's scenario, controller and settings are in its run; here the first point's,
    # with the model files of all
    RUN["maneuvers"] = [points[0].maneuver]
    from unicycle_mj.provenance import model_file

    files = {getattr(p.maneuver.settings.get("mujoco"), "mjcf", None) for p in points}
    RUN["extra"].update(grid_points=len(points),
                        model_files=[model_file(f) for f in sorted(files, key=str)])
    check_outputs(a)
    web = web_step(a)
    # checks --export DIR and the tables (and sets the format); the workers write the tables
    export_step(a, [p.maneuver.scenario.name for p in points])
    exports = export_targets(points, a.export, a.export_format) if a.export else None
    progress = progress_for(a, "sweep")
    kind = "thread(s)" if a.threads else "worker(s)"
    progress.stage(f"{len(points)} points on {min(a.jobs, len(points))} {kind}")
    with stop_on_signals() as stop, progress:
        results = run_sweep(points, jobs=a.jobs, progress=progress.advance, stop=stop,
                            exports=exports, threads=a.threads)
    complete = len(results) == len(points)
    summary = summarize(results)
    keys = list(axes)
    # the JSON first: it holds every result, and nothing after it (the table, the map) may lose it
    emit_json({"complete": complete, "summary": summary, "runs": results}, a.json)
    if a.out and results:
        from unicycle_mj.view.sinks import file_recording

        with file_recording(a.out) as rec:
            log_sweep(results, keys, rec)
    lines = [sweep_table(results, keys), f"outcomes: {summary['outcomes']}"]
    if exports:
        lines.append(f"tables written to {a.export}: "
                     f"{sum('export' in r for r in results)} of {len(points)} points")
    if not complete:
        lines.append(f"incomplete: stopped by {stop.signal_name} after {len(results)} of "
                     f"{len(points)} points")
    say(a, "\n".join(lines))
    if a.out and results:
        say(a, f"recording written to {a.out}")
        web()
    return 0 if complete else 128 + stop.signal_number


class _Stop(threading.Event):
    """Set by SIGINT, SIGTERM or SIGHUP; remembers which."""

    signal_number = 0
    signal_name = ""


@contextmanager
def stop_on_signals():
    """While inside, SIGINT, SIGTERM and SIGHUP set the yielded event (a long job stops cleanly and
    writes what it has) instead of killing the process; the old handlers come back after."""
    import signal

    stop = _Stop()

    def handler(signum: int, _frame: Any) -> None:
        stop.signal_number, stop.signal_name = signum, signal.Signals(signum).name
        stop.set()

    from unicycle_mj.lifetime import STOP_SIGNALS, handling

    with handling((signal.SIGINT, *STOP_SIGNALS), handler):
        yield stop

