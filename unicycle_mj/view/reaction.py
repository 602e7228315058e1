"""The ground reaction in Rerun: normal, longitudinal and lateral contact force per model, and the
friction force |F_t| beside the cone mu N it must stay inside (mu: MuJoCo's sliding friction).

Entities, under a comparison's prefix ``/<run>`` (`unicycle_mj.view.layout`), for every model
NAME that reports its reaction (`analytic.trajectory.Trajectory.reaction`)::

    /<run>/NAME/reaction/<signal>        Scalars per sample [N], signal in `REACTION_SERIES`
    /<run>/NAME/reaction/friction_cone   Scalars, mu N [N] with MuJoCo's friction coefficient mu
    /<run>/NAME/reaction/friction_use    Scalars, |F_t| / (mu N) [1]: the cone is 1 (it slips)
    /<run>/friction_limit                Scalars, 1 at the first and last sample: the cone
    /<run>/NAME/reaction/slip_speed      Scalars in `slip_unit` (um/s...), where the model
                                         reports its slip (MuJoCo's ``slip_speed`` extra)

The deviations of N, F_lon, F_lat from the reference are the layout's
``/<run>/deviation/NAME/<signal>`` (`unicycle_mj.deviation.REACTION_SIGNALS`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from unicycle_mj.comparison import Comparison
from unicycle_mj.deviation import REACTION_SETTLE
from unicycle_mj.view.geometry import log_series, time_columns
from unicycle_mj.view.palette import model_color
from unicycle_mj.view.scale import display_unit, peak_of

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb
else:  # Rerun's own objects, or deferred calls for the recorder process (`calls`)
    from unicycle_mj.view.calls import rr, rrb

REACTION_SERIES = {
    "normal_force": "normal force N",
    "longitudinal_force": "longitudinal F_lon (forward +)",
    "lateral_force": "lateral F_lat (left +)",
    "tangential_force": "friction force |F_t|",
}
"""Signals (`Trajectory.signal` names) drawn for every model, with their view titles."""
CONE = "friction_cone"
USE = "friction_use"
LIMIT = "friction_limit"
SLIP = "slip_speed"
LIMIT_COLOR = (214, 39, 40)  # red: the cone, where the wheel slips


def friction_coefficient(c: Comparison) -> float | None:
    """MuJoCo's sliding friction coefficient mu of the comparison, or None without MuJoCo."""
    settings = c.settings.get("mujoco")
    return None if settings is None else float(settings.friction)


def log_reaction(
    rec: rr.RecordingStream,
    c: Comparison,
    prefix: str,
    times: Mapping[str, Sequence[rr.TimeColumn] | None] | None = None,
) -> None:
    """Log each model's contact force and its friction cone under ``/<prefix>`` (``times``:
    each model's `time_columns`, if made already)."""
    mu = friction_coefficient(c)
    for k, (name, tr) in enumerate(c.runs.items()):
        if tr.reaction is None:
            continue
        root = f"{prefix}/{name}/reaction"
        color = model_color(name, k)
        style = rr.SeriesLines(colors=color, names=name, widths=4.0 if name == c.reference else 2.0)
        if times is not None and name in times:
            t = times[name]
        else:
            t = time_columns(tr.time) if len(tr) else None
        for key in REACTION_SERIES:
            log_series(rec, f"{root}/{key}", t, tr.signal(key) if t else None, style)
        if mu is not None:
            cone = mu * np.asarray(tr.reaction.normal, dtype=float) if t else None
            cone_style = rr.SeriesLines(
                colors=color, names=f"{name}: mu N (mu = {mu:g})", widths=1.0
            )
            log_series(rec, f"{root}/{CONE}", t, cone, cone_style)
            log_series(rec, f"{root}/{USE}", t, friction_use(tr, mu) if t else None, style)
        slip = tr.extras.get(SLIP)
        if slip is not None and t:
            log_series(rec, f"{root}/{SLIP}", t, slip * slip_unit(c)[1], style)
    ref = c.runs[c.reference]
    if mu is not None and len(ref):
        ends = np.asarray([ref.time[0], ref.time[-1]], dtype=float)
        limit = rr.SeriesLines(colors=LIMIT_COLOR, names="cone: slips at 1", widths=1.0)
        log_series(rec, f"{prefix}/{LIMIT}", time_columns(ends), np.ones(2), limit)


def slip_unit(c: Comparison | None) -> tuple[str, float]:
    """(prefixed unit, factor) of the slip speed plotted for ``c`` (`display_unit` of its
    largest slip from `REACTION_SETTLE` on; mm/s or um/s for a rolling wheel)."""
    if c is None:
        return "m/s", 1.0
    slips = [np.asarray(tr.extras[SLIP])[np.asarray(tr.time) >= REACTION_SETTLE - 1e-12]
             for tr in c.runs.values() if SLIP in tr.extras]
    return display_unit(peak_of(slips), "m/s")


def friction_use(tr, mu: float) -> np.ndarray:
    """|F_t| / (mu N) per sample [1]: how much of the friction cone the contact force uses
    (1: on the cone, it slips); NaN where N <= 0 (no load)."""
    normal = np.asarray(tr.reaction.normal, dtype=float)
    tangential = np.asarray(tr.signal("tangential_force"), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(normal > 0, tangential / (mu * normal), np.nan)


def reaction_views(
    prefix: str, run: Comparison | None = None, models: Sequence[str] | None = None
) -> list[rrb.TimeSeriesView]:
    """The contact-force views of one run: N, F_lon, F_lat, the friction use |F_t| / (mu N)
    against the cone at 1 (|F_t| [N] without MuJoCo's mu), and the slip speed."""
    root = f"/{prefix}"
    models = run.models if run is not None else tuple(models or ("analytic", "mujoco"))

    def plot(title: str, entities: list[str], y_range=None) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            name=title,
            origin=root,
            contents=[f"+ {root}/{e}" for e in entities],
            plot_legend=rrb.PlotLegend(corner="LeftTop"),
            axis_y=axis(y_range or settled_range(run, entities)),
        )

    views = [
        plot(f"{title} [N]", [f"{m}/reaction/{key}" for m in models])
        for key, title in REACTION_SERIES.items()
        if key != "tangential_force"
    ]
    mu = friction_coefficient(run) if run is not None else 0.0  # 0: not known yet
    if mu is None:
        views.append(plot("friction force |F_t| [N]",
                          [f"{m}/reaction/tangential_force" for m in models]))
    else:
        peak = settled_peak(run, [f"{m}/reaction/{USE}" for m in models]) if run else 1.0
        views.append(plot(f"friction use |F_t| / μN{f' (μ = {mu:g})' if mu else ''}",
                          [f"{m}/reaction/{USE}" for m in models] + [LIMIT],
                          (0.0, 1.12 * max(1.0, peak))))
    label, factor = slip_unit(run)
    slips = [f"{m}/reaction/{SLIP}" for m in models]
    views.append(plot(f"slip speed of P′ [{label}]", slips,
                      None if run is None else scaled(settled_range(run, slips), factor)))
    return views


def axis(y_range: tuple[float, float] | None) -> rrb.ScalarAxis | None:
    """A y axis of range ``y_range``, or the viewer's own (None)."""
    return None if y_range is None else rrb.ScalarAxis(range=y_range)


def scaled(y_range: tuple[float, float] | None, factor: float) -> tuple[float, float] | None:
    return None if y_range is None else (y_range[0] * factor, y_range[1] * factor)


def settled_peak(run: Comparison, entities: list[str]) -> float:
    """The largest value of ``entities`` from `REACTION_SETTLE` on (0 if none)."""
    lo_hi = settled_range(run, entities)
    return 0.0 if lo_hi is None else max(abs(v) for v in lo_hi) / 1.1


def settled_range(run: Comparison | None, entities: list[str]) -> tuple[float, float] | None:
    """A y range holding the series from `REACTION_SETTLE` on, 10 % padded, so that MuJoCo's
    unloaded start (N = 0 at t = 0) does not flatten the rest of the plot."""
    if run is None:
        return None
    values = []
    for e in entities:
        parts = e.split("/")
        if parts[0] == "deviation":
            dev = run.deviations.get(parts[1])
            if dev is None:
                continue
            t, y = dev.time, dev.series[parts[2]]
        else:
            tr = run.runs.get(parts[0])
            if tr is None or tr.reaction is None:
                continue
            t = tr.time
            if parts[2] == CONE:
                y = (friction_coefficient(run) or np.nan) * np.asarray(tr.reaction.normal)
            elif parts[2] == USE:
                y = friction_use(tr, friction_coefficient(run) or np.nan)
            elif parts[2] == SLIP:
                y = tr.extras.get(SLIP, np.full(len(t), np.nan))
            else:
                y = tr.signal(parts[2])
        y = np.asarray(y, dtype=float)[np.asarray(t) >= REACTION_SETTLE - 1e-12]
        values.append(y[np.isfinite(y)])
    if not values or not any(v.size for v in values):
        return None
    allv = np.concatenate(values)
    lo, hi = float(allv.min()), float(allv.max())
    pad = 0.1 * max(hi - lo, 1e-6 * max(abs(lo), abs(hi)), 1e-9)
    return (lo - pad, hi + pad)
