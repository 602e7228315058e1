"""Stability of uncontrolled straight rolling (u = 0, free point mass): linear (17) and MuJoCo.

`stability_report` gives the critical speed from the eigenvalues of (17)/(20)
(`analytic.linear.critical_speed_from_eigenvalues`) and from formula (18) (v = R sqrt(g / 2R)),
the eigenvalues of `analytic.linear.tilt_eigenvalues` over a speed grid, and, with MuJoCo, the
eigenvalues identified from MuJoCo runs (`unicycle_mj.identify.identify_straight_rolling`) and
MuJoCo's critical speed (`unicycle_mj.identify.critical_speed_runs`, JSON key
``critical_speed_mujoco``). `log_stability` draws the stability chart in Rerun.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from analytic.linear import critical_speed_from_eigenvalues, tilt_eigenvalues
from analytic.params import TABLE_1, Parameters
from unicycle_mj.identify import (
    FREE_SPEEDS,
    CriticalSpeedRuns,
    Identification,
    critical_speed_runs,
    identify_straight_rolling,
)
from unicycle_mj.results import Record
from unicycle_mj.sim.model import DEFAULT_SETTINGS, MujocoSettings
from unicycle_mj.view.charts import SPEED_TIMELINE, mm_per_s

ANALYTIC_SPEEDS = tuple(round(0.1 + 0.05 * k, 2) for k in range(59))
"""Default speed grid of the analytic lines [m/s]: 0.10, 0.15, ..., 3.00."""
MUJOCO_SPEEDS = (0.3, 0.5, 0.7, 0.9, 1.0, 1.1, 1.15, 1.2, 1.23, 1.3, 1.5, 2.0, 2.5, 3.0)
"""Default speeds [m/s] of the MuJoCo identification runs (the chart's points)."""


def _split(ev: np.ndarray) -> tuple[list[float], list[float]]:
    return [float(z.real) for z in ev], [float(z.imag) for z in ev]


@dataclass(frozen=True)
class AnalyticLines(Record):
    """The 5 eigenvalues [1/s] of (20) on (w1, w3, sigma_r, tilt, r) per speed [m/s], sorted
    by decreasing real part (``real``, ``imag``: one list per speed), and the largest real part
    per speed (``max_growth_rate``)."""

    speeds: list[float]
    real: list[list[float]]
    imag: list[list[float]]
    max_growth_rate: list[float]


@dataclass(frozen=True)
class MujocoPoints:
    """MuJoCo's identified straight rolling per speed (`Identification`: the 4 eigenvalues on
    w3 + 2 phi_dot_* tilt = 0 from the one-step map, the tilt-signal fit, the linear values
    beside them) and the runs that locate its critical speed (`CriticalSpeedRuns`)."""

    speeds: list[float]
    identifications: list[Identification]
    critical: CriticalSpeedRuns

    @property
    def real(self) -> list[list[float]]:
        return [[float(z.real) for z in r.eigenvalues_mujoco] for r in self.identifications]

    @property
    def imag(self) -> list[list[float]]:
        return [[float(z.imag) for z in r.eigenvalues_mujoco] for r in self.identifications]

    @property
    def growth_rate(self) -> list[float]:
        """Largest real part [1/s] of the one-step map per speed."""
        return [r.max_real_part_dmd for r in self.identifications]

    @property
    def growth_rate_tilt_fit(self) -> list[float | None]:
        """Growth rate [1/s] of the tilt-signal fit per speed, None above v_crit."""
        return [r.growth_rate_mujoco for r in self.identifications]

    @property
    def growth_rate_analytic(self) -> list[float]:
        return [r.max_real_part_analytic for r in self.identifications]

    def as_dict(self) -> dict:
        return {
            "speeds": self.speeds,
            "real": self.real,
            "imag": self.imag,
            "growth_rate": self.growth_rate,
            "growth_rate_tilt_fit": self.growth_rate_tilt_fit,
            "growth_rate_analytic": self.growth_rate_analytic,
            "critical_speed_runs": [r.as_dict() for r in self.critical.runs],
        }


@dataclass(frozen=True)
class StabilityResult:
    """The study's result: critical speeds [m/s] and eigenvalues [1/s] of straight rolling at
    u = 0; ``as_dict()`` is its JSON, ``text()`` its printed table.

    Attributes:
        critical_speed: eigenvalue bisection; critical_speed_formula: eq. (18).
        analytic: the lines of (20) over the speed grid.
        mujoco: MuJoCo's points, or None without MuJoCo.
        runtime_s: wall time [s].
    """

    critical_speed: float
    critical_speed_formula: float
    analytic: AnalyticLines
    mujoco: MujocoPoints | None
    runtime_s: float

    def as_dict(self) -> dict:
        out: dict[str, Any] = {
            "critical_speed": self.critical_speed,
            "critical_speed_formula": self.critical_speed_formula,
            "analytic": self.analytic.as_dict(),
        }
        if self.mujoco is not None:
            out["critical_speed_mujoco"] = self.mujoco.critical.critical_speed_mujoco
            out["critical_speed_mujoco_relative_error"] = self.mujoco.critical.relative_error
            out["mujoco"] = self.mujoco.as_dict()
        out["runtime_s"] = self.runtime_s
        return out

    def text(self) -> str:
        return format_stability(self)


def stability_report(
    mujoco: bool = True,
    speeds: Sequence[float] | None = None,
    params: Parameters = TABLE_1,
    settings: MujocoSettings = DEFAULT_SETTINGS,
    progress: Any = None,
) -> StabilityResult:
    """Critical speeds [m/s] and eigenvalues [1/s] of straight rolling at u = 0.

    The analytic lines over `ANALYTIC_SPEEDS`; with ``mujoco`` MuJoCo's identification at
    `MUJOCO_SPEEDS` and its critical speed from runs at `FREE_SPEEDS`. ``speeds`` replaces both
    default speed grids; ``progress.stage(text)`` is told of each stage.
    """

    def stage(text: str) -> None:
        if progress is not None:
            progress.stage(text)

    t0 = time.perf_counter()
    grid = [float(v) for v in (speeds if speeds is not None else ANALYTIC_SPEEDS)]
    re, im = [], []
    stage(f"analytic eigenvalues at {len(grid)} speeds")
    for v in grid:
        r, i = _split(tilt_eigenvalues(v, params))
        re.append(r)
        im.append(i)
    lines = AnalyticLines(grid, re, im, [max(r) for r in re])
    points = None
    if mujoco:
        m_speeds = grid if speeds is not None else [float(v) for v in MUJOCO_SPEEDS]
        rows = []
        for v in m_speeds:
            stage(f"MuJoCo identification at {v:g} m/s")
            rows.append(identify_straight_rolling(v, params=params, settings=settings))
        stage(f"MuJoCo critical-speed runs at {len(FREE_SPEEDS)} speeds")
        # the speeds identified above are not run again (by default 4 of the 18)
        crit = critical_speed_runs(FREE_SPEEDS, params=params, settings=settings,
                                   identified={r.speed: r for r in rows})
        points = MujocoPoints(m_speeds, rows, crit)
    return StabilityResult(
        critical_speed=critical_speed_from_eigenvalues(params),
        critical_speed_formula=params.critical_speed,
        analytic=lines,
        mujoco=points,
        runtime_s=time.perf_counter() - t0,
    )


def format_stability(result: StabilityResult) -> str:
    """The result as text: critical speeds, then the growth rates per MuJoCo speed."""
    mj = result.mujoco
    lines = [
        f"critical speed: eigenvalues {result.critical_speed:.4f} m/s, "
        f"formula (18) {result.critical_speed_formula:.4f} m/s"
        + (
            f", MuJoCo {mj.critical.critical_speed_mujoco:.4f} m/s "
            f"({100 * mj.critical.relative_error:.3f} %)"
            if mj is not None
            else ""
        )
    ]
    if mj is not None:
        lines.append(
            f"  {'v [m/s]':>8} {'max Re MJ':>10} {'tilt fit':>9} {'max Re lin':>10}"
            "  eigenvalues MuJoCo (one-step map)"
        )
        for v, r in zip(mj.speeds, mj.identifications, strict=True):
            evs = " ".join(
                f"{z.real:+.3f}{z.imag:+.3f}j" if z.imag else f"{z.real:+.3f}"
                for z in r.eigenvalues_mujoco
            )
            tf = r.growth_rate_mujoco
            lines.append(
                f"  {v:8.3f} {r.max_real_part_dmd:10.4f} {(f'{tf:9.4f}' if tf else '        -')} "
                f"{r.max_real_part_analytic:10.4f}  {evs}"
            )
    return "\n".join(lines)


def log_stability(result: StabilityResult, recording: Any) -> None:
    """Log the stability chart to Rerun (`rr.RecordingStream` ``recording``).

    On the sequence timeline ``speed`` (mm/s): ``stability/real/analytic/<k>`` lines (Re of the
    k-th eigenvalue of (20), k by decreasing real part), ``stability/real/mujoco/<k>`` points
    (identified by the one-step map), ``stability/real/mujoco_tilt_fit`` points (growth rates of
    the tilt-signal fit), the same under ``stability/imag``; ``stability/summary`` markdown text.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    an = result.analytic
    idx = [rr.TimeColumn(SPEED_TIMELINE, sequence=mm_per_s(an.speeds))]
    for part in ("real", "imag"):
        # lines are drawn through sorted values so that they stay continuous in speed
        vals = np.sort(np.asarray(getattr(an, part), dtype=float), axis=1)[:, ::-1]
        for k in range(vals.shape[1]):
            path = f"stability/{part}/analytic/{k}"
            recording.log(
                path,
                rr.SeriesLines(names=f"{'Re' if part == 'real' else 'Im'} lambda_{k} (17)"),
                static=True,
            )
            recording.send_columns(
                path, indexes=idx, columns=rr.Scalars.columns(scalars=vals[:, k])
            )
    mj = result.mujoco
    if mj is not None:
        idx_mj = [rr.TimeColumn(SPEED_TIMELINE, sequence=mm_per_s(mj.speeds))]
        for part in ("real", "imag"):
            vals = np.asarray(getattr(mj, part), dtype=float)
            for k in range(vals.shape[1]):
                path = f"stability/{part}/mujoco/{k}"
                recording.log(
                    path,
                    rr.SeriesPoints(
                        names=f"{'Re' if part == 'real' else 'Im'} lambda_{k} MuJoCo",
                        marker_sizes=4.0,
                    ),
                    static=True,
                )
                recording.send_columns(
                    path, indexes=idx_mj, columns=rr.Scalars.columns(scalars=vals[:, k])
                )
        fit = [(v, g) for v, g in zip(mj.speeds, mj.growth_rate_tilt_fit, strict=True) if g]
        if fit:
            path = "stability/real/mujoco_tilt_fit"
            recording.log(
                path,
                rr.SeriesPoints(names="growth rate, MuJoCo tilt fit", marker_sizes=6.0),
                static=True,
            )
            recording.send_columns(
                path,
                indexes=[rr.TimeColumn(SPEED_TIMELINE, sequence=mm_per_s([v for v, _ in fit]))],
                columns=rr.Scalars.columns(scalars=[g for _, g in fit]),
            )
    text = "```\n" + format_stability(result) + "\n```"
    recording.log(
        "stability/summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True
    )
    x = "against speed [mm/s]: lines (17), points MuJoCo"
    recording.send_blueprint(
        rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.TimeSeriesView(origin="stability/real", name=f"Re lambda [1/s] {x}"),
                    rrb.TimeSeriesView(origin="stability/imag", name=f"Im lambda [1/s] {x}"),
                ),
                rrb.TextDocumentView(origin="stability/summary", name="critical speeds"),
                column_shares=[3, 2],
            ),
            collapse_panels=True,
        )
    )


def run(mujoco: bool = True, progress: Any = None) -> StabilityResult:
    """The stability study (see `stability_report`), a progress line per stage."""
    return stability_report(mujoco=mujoco, progress=progress)


def log(result: StabilityResult, recording: Any) -> None:
    log_stability(result, recording)
