"""Command line: argument parsing, printing and exit codes only; no physics here.

Every deliberate error (`analytic.errors.UnicycleError`) becomes one line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from analytic.errors import InvalidInputError, UnicycleError

EXIT_USAGE = 2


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


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--json", metavar="FILE|-", help="write the JSON report to FILE, or - for stdout"
    )


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    from analytic.presets import PRESETS

    p.add_argument("--preset", choices=sorted(PRESETS), help="one of the paper's cases")
    p.add_argument("--speed", type=_float, help="speed of the contact point v [m/s] (> 0)")
    p.add_argument("--offset", type=_float, help="lane-change lateral offset Y [m] (> 0)")
    p.add_argument("--length", type=_float, help="length Lc of the three clothoids [m] (> 0)")
    p.add_argument("--lead-in", type=_float, help="straight lead-in L0 [m] (>= 0, default 2)")
    p.add_argument("--poles", type=str, help="six closed-loop poles [1/s], comma-separated")
    p.add_argument("--duration", type=_float, help="simulated time T [s] (> 0)")


def scenario_from_args(a: argparse.Namespace):
    from analytic.presets import scenario_from_options

    return scenario_from_options(
        preset=a.preset,
        speed=a.speed,
        offset=a.offset,
        length=a.length,
        lead_in=a.lead_in,
        poles=parse_poles(a.poles) if a.poles else None,
        duration=a.duration,
    )


def emit_json(report: dict, target: str | None) -> None:
    """Write ``report`` as JSON to ``target`` (a path or '-'), if one was asked for."""
    from unicycle_mj.report import dumps

    if target is None:
        return
    text = dumps(report) + "\n"
    if target == "-":
        sys.stdout.write(text)
        return
    try:
        Path(target).write_text(text)
    except OSError as e:
        raise InvalidInputError(f"--json {target!r} cannot be written: {e.strerror}") from None


def say(a: argparse.Namespace, text: str) -> None:
    """Human-readable output; goes to stderr when the JSON goes to stdout."""
    print(text, file=sys.stderr if getattr(a, "json", None) == "-" else sys.stdout)


# ----------------------------------------------------------------------------- commands
def cmd_gains(a: argparse.Namespace) -> int:
    from analytic.gains import PAPER_POLES, closed_loop_eigenvalues, gains
    from analytic.params import TABLE_1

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


def cmd_stability(a: argparse.Namespace) -> int:
    from unicycle_mj.stability import stability_report

    report = stability_report(mujoco=a.mujoco)
    lines = [
        f"critical speed (from eigenvalues): {report['critical_speed']:.6f} m/s"
        f"  (eq. 18: {report['critical_speed_formula']:.6f} m/s)"
    ]
    if report.get("critical_speed_mujoco") is not None:
        lines.append(
            f"critical speed (MuJoCo runs):      {report['critical_speed_mujoco']:.6f} m/s"
        )
    say(a, "\n".join(lines))
    emit_json(report, a.json)
    return 0


def cmd_simulate(a: argparse.Namespace) -> int:
    scenario = scenario_from_args(a)
    if a.model == "analytic":
        from analytic.simulate import simulate

        traj = simulate(scenario)
    else:
        from unicycle_mj.simulate import simulate as mj_simulate

        traj = mj_simulate(scenario, settings=mujoco_settings_from_args(a))
    report = traj.summary()
    m = report["max_abs"]
    say(
        a,
        f"{scenario.name} on {a.model}: status {report['status']}"
        + (
            f" at t = {traj.status.time:.3f} s ({traj.status.message})"
            if not traj.status.ok
            else ""
        )
        + f"\n  u_max {fmt(report['u_max'])} N, max|eps| {fmt(m['lateral_error'])} m, "
        f"max|theta| {fmt(m['heading_error'])} rad, max|tilt| {fmt(m['tilt'])} rad, "
        f"max|r| {fmt(m['slider_pos'])} m",
    )
    emit_json(report, a.json)
    return 0


def mujoco_settings_from_args(a: argparse.Namespace):
    from unicycle_mj.model import MujocoSettings

    kw: dict[str, Any] = {}
    if getattr(a, "dt", None) is not None:
        kw["timestep"] = a.dt
    return MujocoSettings(**kw)


def cmd_audit(a: argparse.Namespace) -> int:
    from unicycle_mj.audit import run_audit

    report = run_audit()
    rows = report["equations"]
    w = max(len(r["name"]) for r in rows)
    lines = [f"{'eq.':<8} {'name':<{w}}  {'worst residual':>14}  verdict"]
    for r in rows:
        lines.append(
            f"{r['equation']:<8} {r['name']:<{w}}  {r['worst_residual']:>14.3g}  {r['verdict']}"
        )
        if r["verdict"] == "erratum":
            lines.append(f"{'':8} printed:   {r['printed']}")
            lines.append(f"{'':8} corrected: {r['corrected']}")
    lines.append(
        f"audit {'passed' if report['passed'] else 'FAILED'}: "
        f"{sum(r['verdict'] == 'erratum' for r in rows)} errata reported, none used"
    )
    say(a, "\n".join(lines))
    emit_json(report, a.json)
    return 0 if report["passed"] else 1


def fmt(v: float | None) -> str:
    return "null" if v is None else f"{v:.4g}"


# ----------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="unicycle-mj", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("gains", help="pole-placement gains (26) at a speed")
    p.add_argument("--speed", type=_float, required=True, help="speed v [m/s] (non-zero)")
    p.add_argument("--poles", type=str, help="six poles [1/s], comma-separated (default all -8)")
    add_json(p)
    p.set_defaults(func=cmd_gains)

    p = sub.add_parser("stability", help="critical speed of uncontrolled straight rolling")
    p.add_argument(
        "--no-mujoco",
        dest="mujoco",
        action="store_false",
        help="skip the MuJoCo runs (analytic eigenvalues only)",
    )
    add_json(p)
    p.set_defaults(func=cmd_stability)

    p = sub.add_parser("simulate", help="one closed-loop lane change on one model")
    p.add_argument("--model", choices=("analytic", "mujoco"), default="analytic")
    add_scenario_args(p)
    p.add_argument("--dt", type=_float, help="MuJoCo timestep [s]")
    add_json(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("audit", help="printed equations against the derivation and MuJoCo")
    add_json(p)
    p.set_defaults(func=cmd_audit)

    for name, register in EXTRA_COMMANDS:
        register(sub.add_parser(name))
    return ap


EXTRA_COMMANDS: list[tuple[str, Callable[[argparse.ArgumentParser], None]]] = []


def main(argv: Sequence[str] | None = None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    try:
        return a.func(a)
    except UnicycleError as e:
        print(f"unicycle-mj {a.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
