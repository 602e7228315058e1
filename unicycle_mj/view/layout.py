"""Comparisons to Rerun: the entity layout and the default blueprint, for any number of models.

One recording, one entity prefix per comparison (``/<run>``, the scenario name made unique), so
several runs share one file, one viewer and one time axis, and the blueprint has a tab per run.
Under each prefix, for every model NAME of the comparison (the reference first)::

    /<run>/ground                       static Mesh3D, the ground plane
    /<run>/NAME                         static Transform3D: each model drawn `MODEL_SPACING`
                                        to the side of the previous (the reference in front)
    /<run>/NAME/path                    static LineStrips3D, the desired path
    /<run>/NAME/track                   Points3D of the contact point P' per sample
    /<run>/NAME/unicycle/...            the MJCF visual geoms (static shapes) under their
                                        bodies (Transform3D per sample)
    /<run>/NAME/<signal>                Scalars per sample, signal in `SERIES`
    /<run>/deviation/NAME/<signal>      Scalars, NAME minus the reference, for every model but
                                        the reference, signal in deviation.SIGNALS, in the
                                        unit of its panel (`unicycle_mj.view.scale`: um, urad,
                                        mN... the unit in the series name)
    /<run>/NAME/reaction/...            the contact force and the friction cone
                                        (`unicycle_mj.view.reaction`)

Every model is posed through the same route: Trajectory.state -> state.to_mujoco -> qpos ->
mj_kinematics on the MuJoCo model -> body poses.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from unicycle_mj.comparison import Comparison, run_prefixes
from unicycle_mj.deviation import SIGNALS, UNITS
from unicycle_mj.sim.model import WHEEL
from unicycle_mj.view.calls import Script, recorded
from unicycle_mj.view.geometry import (
    TIMELINE,
    drawing,
    log_ground,
    log_series,
    log_unicycle,
    time_columns,
)
from unicycle_mj.view.palette import NEUTRAL, PATH_COLOR, SIGNAL_COLORS, model_color
from unicycle_mj.view.reaction import log_reaction, reaction_views
from unicycle_mj.view.scale import (
    DEVIATION_PANELS,
    deviation_peaks,
    deviation_units,
    peak_of,
    symmetric_range,
)
from unicycle_mj.view.sinks import Logged, RerunError, send, warm_rerun

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

    from unicycle_mj.view.recorder import Recorder
else:  # Rerun's own objects, or deferred calls for the recorder process (`calls`)
    from unicycle_mj.view.calls import rr, rrb

SERIES = {
    "lateral_error": "lateral error ε",
    "heading_error": "heading error θ",
    "tilt": "tilt ϑ",
    "slider_pos": "slider position r",
    "force": "force u",
}
"""Signals overlaid for all models, with their view titles."""
MODEL_SPACING = 2.5
"""How far apart the models are drawn, across the path [m]."""
TRACK_RADIUS = 0.015  # [m]


def model_offset(comparison: Comparison, name: str) -> tuple[float, float, float]:
    """Where model ``name`` is drawn [m]: the reference in front (-y), the others behind it."""
    if name == comparison.reference:
        return (0.0, -MODEL_SPACING, 0.0)
    others = [m for m in comparison.models if m != comparison.reference]
    return (0.0, MODEL_SPACING * others.index(name), 0.0)


def prepare() -> None:
    """Read now what a process's first recording reads once (`unicycle-mj compare` calls this
    in the thread that imports the module, while its models fly): the provenance block
    (`prepare_to_record`) and Rerun's first use (`unicycle_mj.view.sinks.warm_rerun`)."""
    prepare_to_record()
    warm_rerun()


def prepare_to_record() -> None:
    """Read now the provenance block's installed versions and file digests
    (`unicycle_mj.provenance.current`, ~30 ms), which a recording's properties carry."""
    from unicycle_mj.provenance import current

    current()


def log_comparisons(
    comparisons: Sequence[Comparison], path: str | Path | None = None, **sinks
) -> Logged:
    """Log ``comparisons`` and the default blueprint to an .rrd file and/or viewers.

    Args:
        comparisons: from `unicycle_mj.run_models`, any number of models each.
        path: the .rrd file to write (overwritten; its folder must exist).
        **sinks: ``recording``, ``spawn``, ``connect_url``, ``serve``, ``host``, ``port`` as
            in `unicycle_mj.view.sinks.send`.

    Returns:
        The `Logged` stream (keep it alive while serving).

    Raises:
        RerunError: no comparisons, or a sink that failed (see `send`).
    """
    write, layout = _layout(comparisons)
    return send(write, layout(), path, **sinks)


def record_comparisons(comparisons: Sequence[Comparison], path: str | Path,
                       recorder: Recorder) -> None:
    """The recording `log_comparisons` writes to the .rrd ``path``, written by ``recorder``'s
    process: the layout runs here with deferred calls (`unicycle_mj.view.calls`), Rerun
    makes them there (`unicycle_mj.view.recorder`); here if that process is gone.

    Raises:
        RerunError: as `log_comparisons`.
    """
    from unicycle_mj.provenance import current
    from unicycle_mj.view.recorder import Job, RecorderGone

    write, layout = _layout(comparisons)
    with recorded():
        script = Script()
        write(cast("rr.RecordingStream", script))  # it stands in for one
        job = Job(script, layout(), str(path), current())
    try:
        recorder.record(job)
    except RecorderGone:
        log_comparisons(comparisons, path)


def _layout(comparisons: Sequence[Comparison]) -> tuple[Callable[[rr.RecordingStream], None],
                                                        Callable[[], rrb.Blueprint]]:
    """The writer of ``comparisons``' entities and the maker of their blueprint."""
    if not comparisons:
        raise RerunError("no runs to log")
    prefixes = run_prefixes(comparisons)

    def write(rec: rr.RecordingStream) -> None:
        for prefix, c in zip(prefixes, comparisons, strict=True):
            log_comparison(rec, c, prefix)

    return write, lambda: blueprint(prefixes, comparisons)


def log_comparison(
    rec: rr.RecordingStream, c: Comparison, prefix: str, streamed: Mapping[str, int] | None = None
) -> None:
    """Log one comparison under ``/<prefix>`` (see the module docstring for the layout);
    ``streamed``: model -> how many of its first samples of `SERIES` were sent already (a live
    stream, `unicycle_mj.view.live`): only the rest of them is sent."""
    # every model is drawn from the MJCF geometry (MuJoCo's own file if it ran)
    drawn = drawing(c.scenario.params, c.settings.get("mujoco"))
    model = drawn.model
    path_xy = desired_path(c)
    offsets = {n: model_offset(c, n) for n in c.models}
    times: dict[str, list[rr.TimeColumn] | None] = {}  # per model, shared by all its columns
    log_ground(rec, prefix, model, np.vstack([path_xy + np.asarray(o[:2]) for o in offsets.values()]))
    for k, (name, tr) in enumerate(c.runs.items()):
        root = f"{prefix}/{name}"
        color = model_color(name, k)
        rec.log(root, rr.Transform3D(translation=offsets[name]), static=True)
        strip = np.column_stack([path_xy, np.full(len(path_xy), 1e-3)])
        rec.log(
            f"{root}/path",
            rr.LineStrips3D([strip], colors=PATH_COLOR, radii=0.008, labels=name),
            static=True,
        )
        t = time_columns(tr.time) if len(tr) else None
        times[name] = t
        # a live stream logged the style when it began the model (once: a second static log
        # may land in a chunk of its own, and then the viewer holds two)
        style = None if name in (streamed or {}) else series_style(name, k, c.reference)
        sent = (streamed or {}).get(name, 0)
        rest = time_columns(tr.time[sent:]) if len(tr) > sent else None
        for key in SERIES:
            log_series(rec, f"{root}/{key}", rest, tr.signal(key)[sent:] if rest else None, style)
        if t is None:
            continue
        cp = np.column_stack([tr.contact_point, np.full(len(tr), 2e-3)])
        rec.send_columns(
            f"{root}/track", t, rr.Points3D.columns(positions=cp).partition([1] * len(tr))
        )
        rec.log(
            f"{root}/track", rr.Points3D.from_fields(colors=color, radii=TRACK_RADIUS), static=True
        )
        log_unicycle(
            rec, f"{root}/unicycle", model, drawn.nodes, drawn.geometry, tr, c.scenario.params, t
        )
    log_reaction(rec, c, prefix, times)
    units = deviation_units(c)
    for name, dev in c.deviations.items():
        t = time_columns(dev.time) if len(dev.time) else None
        for key in SIGNALS:
            label, factor = units[key]
            style = rr.SeriesLines(
                colors=SIGNAL_COLORS.get(key, NEUTRAL), names=f"{name}: {key} [{label}]",
                widths=1.5,
            )
            values = dev.series[key] * factor if t else None
            log_series(rec, f"{prefix}/deviation/{name}/{key}", t, values, style)


def series_style(name: str, index: int, reference: str) -> rr.SeriesLines:
    """The line of model ``name`` (the ``index``-th of its comparison) in the signal plots."""
    return rr.SeriesLines(colors=model_color(name, index), names=name,
                          widths=5.0 if name == reference else 2.0)


PATH_POINT_SPACING = 0.02
"""m between the drawn points of the desired path (finer than the 0.3 m wheel's contact)."""

MAX_PATH_POINTS = 100_000
"""The most points the desired path is drawn with (a 2 km path at `PATH_POINT_SPACING`); a
longer one is drawn coarser, so memory is bounded whatever the path's length or the speed."""


def desired_path(c: Comparison) -> np.ndarray:
    """(M, 2) points of the desired path over its designed part and the arc length all runs
    covered [m] (a path without end, such as a straight line, over the distance covered), at
    most `MAX_PATH_POINTS` of them."""
    covered = [float(np.nanmax(tr.path.s)) for tr in c.runs.values()
               if len(tr) and not np.all(np.isnan(tr.path.s))]
    ends = [c.scenario.path.total_length, *covered]
    s_end = max([e for e in ends if math.isfinite(e)], default=0.0)
    n = min(MAX_PATH_POINTS, int(math.ceil(s_end / PATH_POINT_SPACING)) + 1)
    s = np.linspace(0.0, s_end, max(2, n))
    x, y = c.scenario.path.point(s)
    return np.column_stack([x, y])


# ----------------------------------------------------------------------------- blueprint
def run_tab(
    prefix: str, run: Comparison | None = None, models: Sequence[str] | None = None
) -> rrb.Container:
    """The views of one run, four rows: the 3D scene and a close-up; the signals of every
    model; their deviations from the reference (in their unit's magnitude); the contact force.
    Without ``run`` (before it flew), the views of ``models`` (the reference first) with the
    viewer's own ranges."""
    root = f"/{prefix}"

    def plot(title: str, entities: list[str], y_range=None) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(
            name=title,
            origin=root,
            contents=[f"+ {root}/{e}" for e in entities],
            plot_legend=rrb.PlotLegend(corner="LeftTop"),
            axis_y=None if y_range is None else rrb.ScalarAxis(range=y_range),
        )

    models = run.models if run is not None else tuple(models or ("analytic", "mujoco"))
    reference = run.reference if run is not None else models[0]
    others = [m for m in models if m != reference]
    signals = [
        plot(f"{t} [{UNITS[k]}]", [f"{m}/{k}" for m in models], _y_range(run, k))
        for k, t in SERIES.items()
    ]
    units = deviation_units(run) if run is not None else {}
    deviations = []
    for symbols, keys in DEVIATION_PANELS.items():
        label, factor = units.get(keys[0], (UNITS[keys[0]], 1.0))
        y_range = None if run is None else symmetric_range(factor * deviation_peaks(run, keys))
        deviations.append(plot(f"Δ {symbols} from {reference} [{label}]",
                               [f"deviation/{m}/{k}" for m in others for k in keys], y_range))
    contents = [f"+ {root}/ground"] + [
        f"+ {root}/{m}/{part}/**" for m in models for part in ("path", "track", "unicycle")
    ]
    front = others[0] if others else models[0]
    painted = rrb.VisibleTimeRange(  # the track: every P' up to the time cursor
        TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    view3d = rrb.Spatial3DView(
        name=f"{', '.join(others)} (back), {reference} (front): track of P′, desired path",
        origin=root,
        contents=contents,
        time_ranges=painted,
        eye_controls=_eye(run),
    )
    close_up = rrb.Spatial3DView(
        name=f"close-up on the {front} wheel",
        origin=root,
        contents=contents,
        time_ranges=painted,
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=(-2.6, 0.9, 1.5),  # behind the wheel, 3 m away: both models in sight
            look_target=(0.0, 0.0, 0.3),
            eye_up=(0, 0, 1),
            tracking_entity=f"{root}/{front}/unicycle/{WHEEL}/wheel_disc",
        ),
    )
    return rrb.Vertical(
        rrb.Horizontal(view3d, close_up, column_shares=[2, 1]),
        rrb.Horizontal(*signals),
        rrb.Horizontal(*deviations),
        rrb.Horizontal(*reaction_views(prefix, run, models)),
        row_shares=[0.28, 0.24, 0.24, 0.24],
        name=prefix,
    )


def _y_range(run: Comparison | None, key: str) -> tuple[float, float] | None:
    """The y range of signal ``key`` of every model of ``run`` (`symmetric_range`)."""
    if run is None:
        return None
    return symmetric_range(peak_of(tr.signal(key) for tr in run.runs.values()))


def _eye(run: Comparison | None) -> rrb.EyeControls3D | None:
    """A camera behind and to the right of the paths, looking at the middle of all."""
    if run is None:
        return None
    drawn = [
        tr.contact_point + np.asarray(model_offset(run, n)[:2])
        for n, tr in run.runs.items()
        if len(tr)
    ]
    if not drawn:
        return None
    xy = np.vstack(drawn)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
    span = max(hi[0] - lo[0], 4.0)
    return rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        position=centre + np.array([0.0, -0.34 * span, 0.3 * span]),
        look_target=centre,
        eye_up=(0, 0, 1),
    )


def blueprint(
    prefixes: Sequence[str],
    runs: Sequence[Comparison] | None = None,
    models: Sequence[Sequence[str]] | None = None,
) -> rrb.Blueprint:
    """The default layout: one tab per run, side panels collapsed, time cursor at the end
    (``models``: each run's models, before the runs exist)."""
    tabs = [run_tab(p, runs[i] if runs else None, models[i] if models else None)
            for i, p in enumerate(prefixes)]
    return rrb.Blueprint(
        rrb.Tabs(*tabs, active_tab=0) if len(tabs) > 1 else tabs[0],
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="following"),
        auto_views=False,
    )


