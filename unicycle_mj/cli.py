"""Command line: argument parsing, printing and exit codes only; no physics here.

Every deliberate error (`analytic.errors.UnicycleError`) becomes one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from typing import Any, NoReturn

from analytic.errors import InvalidInputError, UnicycleError

EXIT_USAGE = 2
OUTPUT_POLICY = (
    "Output files (--out, --json, --screenshot) are overwritten if they exist, whole or not at "
    "all (a temp file beside, then renamed); no folder is created. Inputs and output paths are "
    "checked before anything runs, so a rejected command leaves existing files untouched; a "
    "run that fails after it ran (a lane change too sharp for the path frame, a viewer that "
    "cannot start, --connect to nothing) still writes its JSON and .rrd, then exits 2."
)


# ----------------------------------------------------------------------------- parsing helpers
def parse_poles(text: str) -> tuple[complex, ...]:
    """'p1,...,p6' -> six poles [1/s]; complex ones as e.g. -2+3j."""
    try:
        poles = tuple(complex(t.strip().replace(" ", "")) for t in text.split(","))
    except ValueError:
        raise InvalidInputError(
            f"--poles {text!r} is not a comma-separated list of six numbers such as -8,-8,-8,-8,-8,-8"
        ) from None
    if len(poles) != 6:
        raise InvalidInputError(f"--poles {text!r} has {len(poles)} values; expected exactly six")
    return poles


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def add_out(p: argparse.ArgumentParser, default: str, what: str) -> None:
    p.add_argument("--out", default=default, help=f"{what} (default: {default}; overwritten)")


def add_dt(p: argparse.ArgumentParser, note: str = "") -> None:
    p.add_argument("--dt", type=_float, help=f"MuJoCo timestep [s] ({note}must divide 0.01 s)")


def add_friction(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--friction",
        type=_float,
        metavar="MU",
        help="MuJoCo's sliding friction coefficient mu (> 0, default 1)",
    )


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--json",
        metavar="FILE|-",
        help="write the JSON report to FILE (overwritten if it exists), or - for stdout",
    )


def add_scenario_args(p: argparse.ArgumentParser, models: bool = True) -> None:
    """The maneuver flags: a base (file or preset) and overrides of any of its keys."""
    from analytic.paths import PATH_TYPES
    from analytic.presets import PRESETS

    p.add_argument("--scenario", metavar="FILE.toml", help="a scenario file (see scenarios/)")
    p.add_argument("--preset", choices=sorted(PRESETS), help="one of the paper's cases")
    p.add_argument("--path", choices=sorted(PATH_TYPES), help="path type (default lane_change)")
    p.add_argument("--speed", type=_float, help="speed of the contact point v [m/s] (> 0)")
    p.add_argument("--offset", type=_float, help="lateral offset Y of a lane change [m] (> 0)")
    p.add_argument("--length", type=_float, help="length Lc of the three clothoids [m] (> 0)")
    p.add_argument("--lead-in", type=_float, help="straight lead-in L0 [m] (>= 0, default 2)")
    p.add_argument("--path-radius", type=_float, help="circle radius [m] (< 0 turns right)")
    p.add_argument(
        "--curvature",
        metavar="S:K,...",
        help="curvature_profile breakpoints s_i [m]:kappa_i [1/m], s from 0 increasing",
    )
    p.add_argument(
        "--controller", choices=("pole-placement", "lqr"), help="default pole-placement"
    )
    p.add_argument("--poles", type=str, help="six closed-loop poles [1/s], comma-separated")
    p.add_argument("--lqr-q", metavar="Q1,...,Q6", help="LQR weights on y of (22)")
    p.add_argument("--lqr-r", type=_float, help="LQR weight on u [1/N^2]")
    p.add_argument("--actuator-limit", type=_float, help="saturate the force at +-U [N]")
    p.add_argument("--duration", type=_float, help="simulated time T [s] (> 0)")
    p.add_argument(
        "--control",
        choices=("continuous", "held"),
        help="how the law is applied on every model: continuous (default; at every integrator "
        "stage) or held over --control-period",
    )
    p.add_argument(
        "--control-period",
        type=_float,
        metavar="T",
        help="held mode: u from the state at t = k T, held until the next [s] (a whole number "
        "of MuJoCo steps)",
    )
    p.add_argument("--disc-mass", type=_float, help="disc mass m [kg] (default 10, Table 1)")
    p.add_argument("--radius", type=_float, help="disc radius R [m] (default 0.3)")
    p.add_argument("--point-mass", type=_float, help="point mass m0 [kg] (default 5)")
    p.add_argument("--gravity", type=_float, help="gravitational acceleration g [m/s^2] (9.81)")
    p.add_argument("--mjcf", help="another MJCF model with the bodies wheel, slider and actuator u")
    add_max_steps(p)
    if models:
        p.add_argument(
            "--models", metavar="A,B", help="simulators to compare (default analytic,mujoco)"
        )


def add_max_steps(p: argparse.ArgumentParser) -> None:
    from unicycle_mj.bounds import DEFAULT_MAX_STEPS

    p.add_argument(
        "--max-steps", type=int, metavar="N",
        help=f"refuse a run of more than N steps (MuJoCo timesteps, or samples; default "
        f"{DEFAULT_MAX_STEPS:,})",
    )


def check_work(a: argparse.Namespace, maneuvers, models: Sequence[str] | None = None) -> None:
    """Fail before any run on work out of bounds: a run longer than --max-steps, poles the
    MuJoCo step cannot resolve (`unicycle_mj.bounds`)."""
    from unicycle_mj.bounds import check_poles, check_steps

    check_steps(maneuvers, getattr(a, "max_steps", None), models)
    if models is None or "mujoco" in models:
        check_poles(maneuvers)


def parse_floats(text: str, flag: str, count: int | None = None) -> list[float]:
    """'a,b,c' -> floats; ``count`` values exactly if given."""
    try:
        vals = [float(t) for t in text.split(",")]
    except ValueError:
        raise InvalidInputError(f"{flag} {text!r} is not a comma-separated list of numbers") from None
    if count is not None and len(vals) != count:
        raise InvalidInputError(f"{flag} {text!r} has {len(vals)} values; expected {count}")
    return vals


def parse_curvature(text: str) -> list[list[float]]:
    """'0:0,2:0.1,6:0.1' -> [[0, 0], [2, 0.1], [6, 0.1]] (s [m], kappa [1/m])."""
    try:
        return [[float(v) for v in pair.split(":")] for pair in text.split(",")]
    except ValueError:
        raise InvalidInputError(
            f"--curvature {text!r} is invalid; expected S:K pairs such as 0:0,2:0.1,6:0.1"
        ) from None


FLAG_KEYS = {
    "speed": "speed",
    "duration": "duration",
    "control": "control.mode",
    "control_period": "control.period",
    "path": "path.type",
    "offset": "path.offset",
    "length": "path.length",
    "lead_in": "path.lead_in",
    "path_radius": "path.radius",
    "curvature": "path.points",
    "controller": "controller.type",
    "poles": "controller.poles",
    "lqr_q": "controller.q",
    "lqr_r": "controller.r",
    "actuator_limit": "controller.actuator_limit",
    "disc_mass": "params.disc_mass",
    "radius": "params.radius",
    "point_mass": "params.point_mass",
    "gravity": "params.gravity",
    "dt": "mujoco.timestep",
    "friction": "mujoco.friction",
    "mjcf": "mujoco.mjcf",
    "models": "models",
}
"""CLI flag (argparse dest) -> the dotted spec key it overrides."""
SETTINGS_FLAGS = ("dt", "friction", "mjcf", "models")
"""Flags that change how a maneuver is simulated, not the maneuver (its name stays)."""


def flag_overrides(a: argparse.Namespace) -> dict[str, Any]:
    """The spec overrides the flags of ``a`` ask for, values converted."""
    out: dict[str, Any] = {}
    for dest, key in FLAG_KEYS.items():
        v = getattr(a, dest, None)
        if v is None:
            continue
        if dest == "poles":
            v = [[z.real, z.imag] for z in parse_poles(v)]
        elif dest == "lqr_q":
            v = parse_floats(v, "--lqr-q", 6)
        elif dest == "curvature":
            v = parse_curvature(v)
        elif dest == "models":
            v = [m.strip() for m in v.split(",") if m.strip()]
        out[key] = v
    return out


def maneuvers_from_args(a: argparse.Namespace, default_presets: bool = True) -> list:
    """The maneuvers a command flies: a scenario file, a preset or a path from flags (with the
    flags as overrides); with none of them both presets if ``default_presets``."""
    from analytic.presets import PRESETS
    from unicycle_mj.scenario_file import build, override, preset_spec, read_spec

    values = flag_overrides(a)
    shaping = {k: v for k, v in values.items() if k.split(".")[0] not in ("mujoco", "models")}
    if getattr(a, "scenario", None) and getattr(a, "preset", None):
        raise InvalidInputError("--scenario and --preset both given; expected one of them")
    if getattr(a, "scenario", None):
        bases = [(read_spec(a.scenario), a.scenario)]
    elif getattr(a, "preset", None):
        bases = [(preset_spec(a.preset), f"--preset {a.preset}")]
    elif "speed" in values and ("path.type" in values or "path.offset" in values
                                or "path.length" in values):
        kind = values.get("path.type", "lane_change")
        if kind == "lane_change":
            missing = [
                f for f, k in (("--offset", "path.offset"), ("--length", "path.length"))
                if k not in values
            ]
            if missing:
                raise InvalidInputError(
                    f"missing {', '.join(missing)}: give --preset NAME, --scenario FILE or all "
                    "of --speed, --offset, --length"
                )
        bases = [({"name": "custom", "speed": values["speed"], "path": {"type": kind}}, "flags")]
    elif shaping.keys() - {"controller.type", "controller.poles", "controller.q", "controller.r",
                           "controller.actuator_limit", "duration", "control.mode",
                           "control.period"} or not default_presets:
        missing = [f for f, k in (("--speed", "speed"), ("--offset", "path.offset"),
                                  ("--length", "path.length")) if k not in values]
        raise InvalidInputError(
            f"missing {', '.join(missing) or '--path'}: give --preset NAME, --scenario FILE or "
            "a path (all of --speed, --offset, --length for a lane change)"
        )
    else:
        bases = [(preset_spec(n), f"--preset {n}") for n in PRESETS]
    out = []
    for spec, source in bases:
        if shaping and source.startswith("--preset"):
            spec = {**spec, "name": "custom"}
        out.append(build(override(spec, values), source))
    RUN["maneuvers"] = out
    return out


def emit_json(report: dict, target: str | None) -> None:
    """Write ``report`` as JSON to ``target`` (a path, written atomically, or '-'), if asked."""
    from unicycle_mj.files import write_text
    from unicycle_mj.report import dumps

    if target is None:
        return
    if isinstance(report, dict) and "provenance" not in report:
        report = {**report, "provenance": current_provenance()}
    text = dumps(report) + "\n"
    if target == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    try:
        write_text(target, text)
    except OSError as e:
        raise InvalidInputError(f"--json {target!r} cannot be written: {e.strerror}") from None


RUN: dict[str, Any] = {"argv": [], "maneuvers": [], "extra": {}}
"""What this command was given and built, for the JSON's provenance block (set by `main`,
`maneuvers_from_args` and the commands)."""


def current_provenance() -> dict[str, Any]:
    from unicycle_mj.provenance import provenance

    return provenance(RUN["argv"], RUN["maneuvers"], RUN["extra"])


def check_json_target(target: str | None) -> None:
    """Fail before any work if the --json file cannot be written."""
    from unicycle_mj.files import check_output

    if target not in (None, "-"):
        check_output(target, "--json")


LOOPBACK_NAMES = ("localhost",)


def check_outputs(a: argparse.Namespace) -> None:
    """Fail before any work on any output a command was given: each file's folder exists (none
    is created) and is writable, no two outputs share a path, the port is 1-65535, the host is
    an IP address or a host name, and the --connect URL has the gRPC form Rerun takes."""
    import os

    from unicycle_mj.files import check_output

    files = [(f, getattr(a, d, None)) for f, d in
             (("--json", "json"), ("--out", "out"), ("--screenshot", "screenshot"))]
    files = [(f, v) for f, v in files if v not in (None, "", "-")]
    for flag, path in files:
        check_output(path, flag)
    seen: dict[str, str] = {}
    for flag, path in files:
        key = os.path.realpath(path)
        if key in seen:
            raise InvalidInputError(
                f"{seen[key]} and {flag} are both {path!r}; expected different files"
            )
        seen[key] = flag
    if getattr(a, "port", None) is not None and not 1 <= a.port <= 65535:
        raise InvalidInputError(f"--port {a.port} is out of range; expected 1-65535")
    if getattr(a, "host", None) is not None:
        loopback = check_host(a.host)
        if getattr(a, "serve", False) and not _is_ip(a.host):
            raise InvalidInputError(
                f"--host {a.host!r} is a name; the server binds an IP address, expected e.g. "
                "127.0.0.1, 0.0.0.0 or ::1"
            )
        if not loopback and getattr(a, "serve", False):
            print(f"unicycle-mj {a.command}: warning: --host {a.host} is not a loopback address: "
                  "the server is reachable from the network", file=sys.stderr)
    if getattr(a, "connect", None):
        check_connect_url(a.connect)


def _is_ip(host: str) -> bool:
    import ipaddress

    try:
        ipaddress.ip_address(host.removeprefix("[").removesuffix("]"))
    except ValueError:
        return False
    return True


def check_host(host: str) -> bool:
    """Raise InvalidInputError unless ``host`` is an IP address or a host name (RFC 1123);
    True if it is a loopback address (only this machine can reach a server bound there)."""
    import ipaddress
    import re

    try:
        return ipaddress.ip_address(host.removeprefix("[").removesuffix("]")).is_loopback
    except ValueError:
        pass
    label = r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)"
    if len(host) > 253 or not re.fullmatch(rf"{label}(\.{label})*\.?", host):
        raise InvalidInputError(
            f"--host {host!r} is not an IP address or host name; expected e.g. 127.0.0.1"
        )
    return host.lower().rstrip(".") in LOOPBACK_NAMES


def check_connect_url(url: str) -> None:
    """Raise InvalidInputError unless ``url`` is a Rerun gRPC URL:
    rerun+http://HOST:PORT/proxy (also rerun:// and rerun+https://)."""
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(url)
        port = parts.port
    except ValueError:
        parts, port = None, None
    form = "rerun+http://127.0.0.1:9876/proxy"
    if parts is not None and parts.scheme in ("http", "https") and parts.hostname:
        fixed = f"rerun+{parts.scheme}://{parts.netloc}/proxy"
        raise InvalidInputError(
            f"--connect {url!r} is a web address; Rerun's viewer takes the gRPC form {fixed}"
        )
    if (parts is None or parts.scheme not in ("rerun", "rerun+http", "rerun+https")
            or not parts.hostname or port is None or not 1 <= port <= 65535
            or parts.path.rstrip("/") != "/proxy"):
        raise InvalidInputError(f"--connect {url!r} is not a Rerun gRPC URL; expected e.g. {form}")
    check_host(parts.hostname)


def progress_for(a: argparse.Namespace, what: str):
    """The stderr progress reporter of a long command; silent with --quiet (or --no-progress)."""
    from unicycle_mj.progress import Progress

    quiet = getattr(a, "quiet", False) or not getattr(a, "progress", True)
    return Progress(what, quiet=quiet)


def accepts(func: Any, name: str) -> bool:
    """Whether ``func`` takes a keyword argument ``name``."""
    import inspect

    try:
        params = inspect.signature(func).parameters
    except (TypeError, ValueError):
        return False
    return name in params


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def say(a: argparse.Namespace, text: str) -> None:
    """Human-readable output; goes to stderr when the JSON goes to stdout."""
    print(text, file=sys.stderr if getattr(a, "json", None) == "-" else sys.stdout, flush=True)


TIMING_KEYS = ("runtime_s", "wall_time_s")
"""Wall-clock figures in the studies' reports; the JSON keeps them under ``timing`` only."""


def split_timing(report: dict) -> dict:
    """A copy of ``report`` with every `TIMING_KEYS` entry moved to a top-level ``timing`` dict,
    keyed by its JSON pointer (``/runtime_s``, ``/rows/3/wall_time_s``), so that everything
    else in the JSON is bit-identical from run to run."""
    timing: dict[str, Any] = {}

    def strip(obj: Any, where: str) -> Any:
        if isinstance(obj, dict):
            out = {}
            for k, v in obj.items():
                if k in TIMING_KEYS:
                    timing[f"{where}/{k}"] = v
                else:
                    out[k] = strip(v, f"{where}/{k}")
            return out
        if isinstance(obj, list | tuple):
            return [strip(v, f"{where}/{i}") for i, v in enumerate(obj)]
        return obj

    out = strip(report, "")
    if timing:
        out["timing"] = timing
    return out


# ----------------------------------------------------------------------------- commands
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


def cmd_study(a: argparse.Namespace) -> int:
    """Run a registered study: its table, its JSON and (if it draws one) its Rerun chart."""
    from unicycle_mj.studies import STUDIES

    study = STUDIES[a.command]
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
    progress = progress_for(a, study.name)
    if accepts(module.run, "progress"):  # a study that reports its own stages
        kwargs["progress"] = progress
    progress.stage("running")
    with progress:
        result = module.run(**kwargs)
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
    return 0 if getattr(result, "passed", True) else 1


def cmd_simulate(a: argparse.Namespace) -> int:
    from unicycle_mj.simulators import simulator

    (man,) = maneuvers_from_args(a, default_presets=False)
    given = [f for f in ("dt", "friction", "mjcf") if getattr(a, f) is not None]
    if a.model != "mujoco" and given:
        flag = f"--{given[0]}"
        raise InvalidInputError(
            f"{flag} {getattr(a, flag[2:])!r} is a MuJoCo setting; expected --model mujoco, "
            f"or no {flag}"
        )
    sim = simulator(a.model)
    settings = man.settings.get(a.model)
    check_inputs([man])
    check_work(a, [man], [a.model])
    check_outputs(a)
    export = export_step(a)
    traj = sim.simulate(man.scenario, man.controller, settings)
    report = {**traj.summary(), "warnings": traj.warnings}
    m = report["max_abs"]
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
    emit_json(report, a.json)
    export([({a.model: traj}, man.scenario)])
    require_path_frame(man.scenario, [traj])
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


def check_inputs(maneuvers) -> None:
    """Fail before any run: the MuJoCo timestep must divide every sample spacing (and a held
    control period be a whole number of steps), and the model file must parse."""
    from unicycle_mj.sim.model import read_spec
    from unicycle_mj.sim.simulate import check_settings

    for man in maneuvers:
        s = man.settings.get("mujoco")
        if s is not None and "mujoco" in man.models:
            check_settings(man.scenario, s)
            if s.mjcf is not None:
                read_spec(s.mjcf)


def cmd_compare(a: argparse.Namespace) -> int:
    from unicycle_mj.comparison import run_models

    maneuvers = maneuvers_from_args(a)
    check_inputs(maneuvers)
    check_work(a, maneuvers)
    check_outputs(a)  # so does an output that cannot be written
    if a.screenshot and not a.out:
        raise InvalidInputError("--screenshot needs a recording: give --out FILE.rrd")
    web = web_step(a)
    export = export_step(a)
    runs = [run_models(m.scenario, m.controller, m.models, m.settings) for m in maneuvers]
    report = {"runs": [r.report() for r in runs]}
    say(a, "\n\n".join(format_run(r) for r in runs))
    emit_json(report, a.json)
    export([(r.runs, r.scenario) for r in runs])
    from unicycle_mj.view.layout import log_comparisons

    for r in runs:
        err = path_frame_error(r.scenario, list(r.runs.values()))
        if err is not None:  # a bad input, but the recording shows what happened: keep it
            if a.out:
                log_comparisons(runs, a.out)
                err = InvalidInputError(f"{err}; the recording was written to {a.out!r}")
            raise err
    logged = None
    if a.out or a.spawn or a.connect or a.serve:
        logged = log_comparisons(
            runs,
            a.out or None,
            spawn=a.spawn,
            connect_url=a.connect,
            serve=a.serve,
            host=a.host,
            port=a.port,
        )
        if a.out:
            say(a, f"recording written to {a.out}")
    if a.screenshot:
        from unicycle_mj.view.screenshot import screenshot

        screenshot(a.out, a.screenshot, size=(1920, 1080))
        say(a, f"screenshot written to {a.screenshot}")
    if a.serve and logged is not None:
        serve_until_stopped(a, logged)
    web()
    return 0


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
    say(a, "\n\n".join(format_run(r) for r in runs))
    save(runs, a.out)
    say(a, f"figure written to {a.out}")
    return 0


def serve_until_stopped(a: argparse.Namespace, logged) -> None:
    """Keep the gRPC server of ``logged`` (its recording) alive until SIGINT or SIGTERM."""
    import signal
    import threading

    stop = threading.Event()
    wanted = (signal.SIGINT, signal.SIGTERM)
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in wanted}
    try:
        say(a, f"serving {logged.serve_uri} on {a.host}:{a.port} until interrupted (Ctrl-C)")
        while not stop.wait(0.2):
            pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        logged.recording.disconnect()
    say(a, "stopped serving")


def format_run(c) -> str:
    """One comparison as a table of deviations from the reference, a column per model."""
    from unicycle_mj.deviation import UNITS

    others = [n for n in c.models if n != c.reference]
    status = ", ".join(f"{n} {status_text(tr)}" for n, tr in c.runs.items())
    u_max = " / ".join(fmt(tr.summary()["u_max"]) for tr in c.runs.values())
    until = min((d.t_end for d in c.deviations.values()), default=0.0)
    head = (
        f"{c.scenario.name}: v = {c.scenario.speed:g} m/s, {status}, u_max {u_max} N, "
        f"compared over {until:.2f} s (max |d| per model, minus {c.reference})"
    )
    rows = [f"  {'signal':<18}" + "".join(f" {n:>13}" for n in others) + "  unit"]
    for k in UNITS:
        rows.append(
            f"  {k:<18}"
            + "".join(f" {c.deviations[n].signals[k].max_abs:>13.3e}" for n in others)
            + f"  {UNITS[k]}"
        )
    rows += [f"  {n} warning: {w}" for n, tr in c.runs.items() for w in tr.warnings]
    return "\n".join([head, *rows])


def status_text(tr) -> str:
    st = tr.status
    return st.kind if st.ok else f"{st.kind} at t = {st.time:.3f} s"


def cmd_sweep(a: argparse.Namespace) -> int:
    from unicycle_mj.studies.sweep import (
        axes_from_options,
        export_targets,
        grid,
        log_sweep,
        outcome,
        run_sweep,
        summarize,
    )

    if a.jobs < 1:
        raise InvalidInputError(f"--jobs {a.jobs} is invalid; expected a whole number >= 1")
    (base,) = maneuvers_from_args(a, default_presets=False) if _has_base(a) else [None]
    axes = axes_from_options(
        speeds=a.speeds, offsets=a.offsets, lengths=a.lengths, vary=a.vary or ()
    )
    from unicycle_mj.bounds import check_grid_size

    check_grid_size(axes, a.max_points)  # before a single point is built

    def check(point) -> None:
        check_inputs([point.maneuver])
        check_work(a, [point.maneuver])

    points = grid(base.spec if base is not None else None, axes, flag_overrides(a), check)
    # every point's scenario, controller and settings are in its run; here the first point's,
    # with the model files of all
    RUN["maneuvers"] = [points[0].maneuver]
    from unicycle_mj.provenance import model_file

    files = {getattr(p.maneuver.settings.get("mujoco"), "mjcf", None) for p in points}
    RUN["extra"] = {"grid_points": len(points),
                    "model_files": [model_file(f) for f in sorted(files, key=str)]}
    check_outputs(a)
    web = web_step(a)
    export_step(a)  # checks --export DIR (and sets the format); the workers write the tables
    exports = export_targets(points, a.export, a.export_format) if a.export else None
    progress = progress_for(a, "sweep")
    progress.stage(f"{len(points)} points on {min(a.jobs, len(points))} worker(s)")
    with stop_on_signals() as stop, progress:
        results = run_sweep(points, jobs=a.jobs, progress=progress.advance, stop=stop,
                            exports=exports)
    complete = len(results) == len(points)
    summary = summarize(results)
    keys = list(axes)
    first = next((r for r in results if outcome(r) != "error"), None)
    others = [m for m in first["models"] if m != "analytic"] if first else []
    lines = [
        "".join(f"{k:>16}" for k in keys)
        + f"  {'outcome':<16}"
        + "".join(f" {m + ' max|d eps|':>22} {m + ' max|d theta|':>24}" for m in others)
    ]
    for r in results:
        dv = r["deviation"]
        lines.append(
            "".join(f"{fmt(r['point'][k]):>16}" for k in keys)
            + f"  {outcome(r):<16}"
            + ("  " + r["error"] if "error" in r else "".join(
                f" {fmt(dv[m]['lateral_error']['max_abs']):>22}"
                f" {fmt(dv[m]['heading_error']['max_abs']):>24}"
                for m in others
            ))
        )
    lines.append(f"outcomes: {summary['outcomes']}")
    if exports:
        lines.append(f"tables written to {a.export}: "
                     f"{sum('export' in r for r in results)} of {len(points)} points")
    if not complete:
        lines.append(f"incomplete: stopped by {stop.signal_name} after {len(results)} of "
                     f"{len(points)} points")
    say(a, "\n".join(lines))
    emit_json({"complete": complete, "summary": summary, "runs": results}, a.json)
    if a.out and results:
        from unicycle_mj.view.sinks import file_recording

        with file_recording(a.out) as rec:
            log_sweep(results, keys, rec)
        say(a, f"recording written to {a.out}")
        web()
    return 0 if complete else 128 + stop.signal_number


class _Stop(threading.Event):
    """Set by SIGINT or SIGTERM; remembers which."""

    signal_number = 0
    signal_name = ""


@contextmanager
def stop_on_signals():
    """While inside, SIGINT and SIGTERM set the yielded event (a long job stops cleanly and
    writes what it has) instead of killing the process; the old handlers come back after."""
    import signal

    stop = _Stop()

    def handler(signum: int, _frame: Any) -> None:
        stop.signal_number, stop.signal_name = signum, signal.Signals(signum).name
        stop.set()

    if threading.current_thread() is not threading.main_thread():
        yield stop  # only the main thread may set signal handlers
        return
    wanted = (signal.SIGINT, signal.SIGTERM)
    previous = {sig: signal.signal(sig, handler) for sig in wanted}
    try:
        yield stop
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _has_base(a: argparse.Namespace) -> bool:
    return bool(getattr(a, "scenario", None) or getattr(a, "preset", None))


def fmt(v: float | None) -> str:
    return "null" if v is None else f"{v:.4g}"


# ----------------------------------------------------------------------------- --web
def add_web(p: argparse.ArgumentParser, host: bool = True) -> None:
    """--web [--web-port P] [--web-grpc-port P] (and --host unless ``p`` has it already)."""
    from unicycle_mj.view.web import DEFAULT_GRPC_PORT, DEFAULT_HOST, DEFAULT_WEB_PORT

    p.add_argument(
        "--web",
        action="store_true",
        help="after the run, serve the recording to a browser (the Rerun web viewer) and print "
        "its URL and the ssh tunnel line; until Ctrl-C or SIGTERM (exit 0)",
    )
    p.add_argument(
        "--web-port",
        type=int,
        default=DEFAULT_WEB_PORT,
        metavar="P",
        help="HTTP port of --web (9090)",
    )
    p.add_argument(
        "--web-grpc-port",
        type=int,
        default=DEFAULT_GRPC_PORT,
        metavar="P",
        help="gRPC port --web serves the recording on (9876)",
    )
    if host:
        p.add_argument(
            "--host",
            default=DEFAULT_HOST,
            help="address --web binds (default 127.0.0.1; any other is reachable from the network)",
        )


def web_step(a: argparse.Namespace) -> Callable[[], None]:
    """Check --web before any work; return the step that serves the written .rrd (a no-op
    without --web)."""
    if not getattr(a, "web", False):
        return lambda: None
    from unicycle_mj.view.web import check_web_address, serve_until_stopped

    if not getattr(a, "out", None):
        raise InvalidInputError("--web needs a recording: give --out FILE.rrd")
    if getattr(a, "serve", False):
        raise InvalidInputError(
            "--serve and --web both serve the recording (--web over gRPC too, for native "
            "viewers): give one"
        )
    address = check_web_address(a.host, a.web_port, a.web_grpc_port)
    if address.warning:
        print(address.warning, file=sys.stderr, flush=True)
    return lambda: serve_until_stopped(a.out, address, lambda text: say(a, text))


# ----------------------------------------------------------------------------- --export
def add_export(p: argparse.ArgumentParser) -> None:
    """--export DIR [--export-format parquet|csv]: every sample of every model, a table per run."""
    p.add_argument(
        "--export",
        metavar="DIR",
        help="write every sample of every model as one table per run into DIR (an existing "
        "folder; <run>.parquet, overwritten), units in the schema",
    )
    p.add_argument(
        "--export-format",
        choices=("parquet", "csv"),
        help="table format of --export (default parquet; csv has a <run>.units.json beside it)",
    )


def export_step(a: argparse.Namespace) -> Callable[[Sequence[tuple[Any, Any]]], None]:
    """Check --export DIR before any work; return the step that writes the runs given as
    (trajectories by model, scenario) pairs (a no-op without --export)."""
    if not getattr(a, "export", None):
        if getattr(a, "export_format", None):
            raise InvalidInputError(
                f"--export-format {a.export_format} needs a folder: give --export DIR")
        return lambda runs: None
    from unicycle_mj.export import check_folder, export_runs

    check_folder(a.export)
    a.export_format = a.export_format or "parquet"

    def write(runs: Sequence[tuple[Any, Any]]) -> None:
        paths = export_runs(a.export, runs, a.export_format)
        say(a, "tables written: " + ", ".join(str(p) for p in paths))

    return write


# ----------------------------------------------------------------------------- parser
def package_version() -> str:
    """The installed distribution's version (importlib.metadata), the one pip reports."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("unicycle-mj")
    except PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


class Parser(argparse.ArgumentParser):
    """argparse with usage errors on one line (exit 2), like every other error here."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from unicycle_mj.simulators import SIMULATORS
    from unicycle_mj.studies import STUDIES

    ap = Parser(prog="unicycle-mj", description=__doc__.splitlines()[0], epilog=OUTPUT_POLICY)
    ap.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("gains", help="pole-placement gains (26) at a speed")
    p.add_argument("--speed", type=_float, required=True, help="speed v [m/s] (non-zero)")
    p.add_argument("--poles", type=str, help="six poles [1/s], comma-separated (default all -8)")
    add_json(p)
    p.set_defaults(func=cmd_gains)

    p = sub.add_parser("simulate", help="one closed-loop run on one model")
    p.add_argument("--model", choices=tuple(SIMULATORS), default="analytic")
    add_scenario_args(p, models=False)
    add_dt(p, "--model mujoco; ")
    add_friction(p)
    add_export(p)
    add_json(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser(
        "compare",
        help="the main job: paired runs on every model, to Rerun",
        epilog=OUTPUT_POLICY,
    )
    add_scenario_args(p)
    add_dt(p)
    add_friction(p)
    add_out(p, "unicycle-compare.rrd", "Rerun recording to write")
    p.add_argument("--spawn", action="store_true", help="start a Rerun viewer")
    p.add_argument("--connect", metavar="URL", help="stream to a running viewer (gRPC URL)")
    p.add_argument(
        "--serve",
        action="store_true",
        help="serve the recording over gRPC until interrupted (Ctrl-C or SIGTERM: exit 0)",
    )
    p.add_argument(
        "--host", default="127.0.0.1", help="address --serve and --web bind (default 127.0.0.1)"
    )
    p.add_argument("--port", type=int, default=9876, help="port --serve binds (default 9876)")
    p.add_argument("--screenshot", metavar="FILE.png", help="headless viewer screenshot")
    add_web(p, host=False)
    add_export(p)
    add_json(p)
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("figure", help="the paper's Fig. 3 for the maneuvers (default both "
                       "presets), every model overlaid (needs the [figure] extra)")
    add_scenario_args(p)
    add_dt(p)
    add_friction(p)
    add_out(p, "figure3.png", "figure to write (.png, .pdf or .svg)")
    p.set_defaults(func=cmd_figure)

    p = sub.add_parser("sweep", help="many comparisons over a grid of any scenario keys, in parallel")
    add_scenario_args(p)
    p.add_argument("--speeds", help="speeds [m/s]: A:B:N or a,b,c")
    p.add_argument("--offsets", help="lane-change offsets Y [m]: A:B:N or a,b,c")
    p.add_argument("--lengths", help="lane-change lengths Lc [m]: A:B:N or a,b,c")
    p.add_argument(
        "--vary",
        action="append",
        metavar="KEY=VALUES",
        help="any scenario key over values, e.g. params.disc_mass=8:12:3, mujoco.timestep="
        "0.001,0.0005, mujoco.friction=0.1:0.3:5, controller.poles='-6;-8' (all six poles), "
        "controller.r=0.01,0.1; repeatable",
    )
    add_dt(p)
    add_friction(p)
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--max-points", type=int, metavar="N",
                   help="refuse a grid of more than N points (default 10,000)")
    p.add_argument("--no-progress", dest="progress", action="store_false", help="as --quiet")
    add_quiet(p)
    add_out(p, "unicycle-sweep.rrd", "Rerun recording of the map")
    add_web(p)
    add_export(p)
    add_json(p)
    p.set_defaults(func=cmd_sweep)

    for study in STUDIES.values():
        p = sub.add_parser(study.name, help=study.help)
        for opt in study.options:
            p.add_argument(opt.flag, **opt.kwargs)
        if study.scenarios:
            add_scenario_args(p, models=False)
            add_dt(p)
            add_friction(p)
        if study.default_out:
            add_out(p, study.default_out, "Rerun recording")
            add_web(p)
        add_json(p)
        add_quiet(p)
        p.set_defaults(func=cmd_study)
    return ap


def _negative_number(text: str) -> bool:
    """'-inf', '-1e-3', '-nan': numbers argparse would take for options."""
    if not text.startswith("-") or text.startswith("--"):
        return False
    try:
        float(text)
    except ValueError:
        return False
    return True


def join_option_values(argv: Sequence[str]) -> list[str]:
    """'--poles -8,-8,...' -> '--poles=-8,-8,...', '--radius -inf' -> '--radius=-inf': argparse
    reads a leading '-' as an option (except for plain numbers such as -1)."""
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        lists = ("--poles", "--speeds", "--offsets", "--lengths", "--curvature", "--lqr-q",
                 "--vary")
        option = args[i].startswith("--") and "=" not in args[i]
        if option and i + 1 < len(args) and (args[i] in lists or _negative_number(args[i + 1])):
            out.append(f"{args[i]}={args[i + 1]}")
            i += 2
        else:
            out.append(args[i])
            i += 1
    return out


def entry() -> NoReturn:
    """The ``unicycle-mj`` command: `main`, then an exit without the interpreter's teardown.

    Every output is complete when `main` returns (files written whole and renamed, the .rrd
    flushed and closed, viewers separate processes), so tearing down every module and Rerun's
    threads (0.2-0.4 s) only delays the shell; the standard streams are flushed first. An
    exception `main` does not handle still ends the process the ordinary way (traceback).

    MuJoCo's OpenGL rendering is switched off unless ``MUJOCO_GL`` says otherwise: no command
    renders with MuJoCo (pictures come from the Rerun viewer), and ``import mujoco`` then skips
    loading GLFW (~0.06-0.1 s of every start).
    """
    os.environ.setdefault("MUJOCO_GL", "disable")
    code = main()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing left to say
            pass
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    ap = build_parser()
    RUN.update(argv=argv_of(argv), maneuvers=[], extra={})
    a = ap.parse_args(join_option_values(argv_of(argv)))
    try:
        with quiet_numpy():
            return a.func(a)
    except UnicycleError as e:
        print(f"unicycle-mj {a.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # the reader left (`... --json - | head -1`): exit quietly
        return _stdout_gone()
    except (ArithmeticError, np_linalg_error()) as e:
        print(f"unicycle-mj {a.command}: error: {numeric_failure(argv_of(argv), e)}",
              file=sys.stderr)
        return EXIT_USAGE


@contextmanager
def quiet_numpy():
    """numpy's floating-point warnings off: a run that overflows says so in its status (and
    a computation that breaks down in one error line), not in warnings between the lines."""
    import numpy as np

    with np.errstate(all="ignore"):
        yield


def argv_of(argv: Sequence[str] | None) -> list[str]:
    return list(sys.argv[1:] if argv is None else argv)


def np_linalg_error() -> type[Exception]:
    import numpy as np

    return np.linalg.LinAlgError


EXTREME = 1e12
"""A number given on the command line this many times from 1 (above or below) is out of any
physical scale in SI units; it is named when the computation it fed breaks down."""


def numeric_failure(argv: Sequence[str], exc: BaseException) -> str:
    """One line for an overflow or a singular matrix: the extreme inputs that caused it."""
    import math

    extreme = []
    for i, tok in enumerate(argv):
        flag, sep, value = tok.partition("=")
        if not sep:
            flag, value = (argv[i - 1], tok) if i and argv[i - 1].startswith("--") else ("", "")
        try:
            x = abs(float(value))
        except ValueError:
            continue
        if flag.startswith("--") and (x > EXTREME or 0 < x < 1 / EXTREME or math.isinf(x)):
            extreme.append(f"{flag} {value}")
    what = f"{type(exc).__name__}: {' '.join(str(exc).split()) or 'no message'}"
    inputs = (f"the inputs {', '.join(extreme)} are out of physical scale"
              if extreme else "an input is out of the range the equations can be solved for")
    return (f"the computation broke down ({what}): {inputs}; expected values of physical "
            "size in SI units")


def _stdout_gone() -> int:
    """stdout's reader closed the pipe: point stdout at /dev/null so that the interpreter's
    final flush is silent too, and exit as a process killed by SIGPIPE would (128 + 13)."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 141


if __name__ == "__main__":
    sys.exit(main())
