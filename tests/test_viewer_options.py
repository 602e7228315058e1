"""The viewer's options of compare: --screenshot-time picks the instant shown, --live streams
each model's samples while it simulates and leaves the recording as it is without it."""

from __future__ import annotations

import pytest

from helpers import recording_differences, refused


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--screenshot-time", "1"], ["--screenshot-time needs --screenshot"]),
        (["--screenshot", "{tmp}/s.png", "--screenshot-time", "0.6"],
         ["--screenshot-time 0.6 is outside the run", "0 to 0.5 s"]),
        (["--screenshot", "{tmp}/s.png", "--screenshot-time", "-1"], ["outside the run"]),
        (["--screenshot", "{tmp}/s.png", "--screenshot-time", "nan"], ["outside the run"]),
    ],
)
def test_a_bad_screenshot_time_is_refused_before_any_work(tmp_path, capsys, extra, words):
    rrd = tmp_path / "r.rrd"
    argv = ["compare", "--preset", "paper-fast", "--duration", "0.5", "--out", str(rrd),
            *(x.format(tmp=tmp_path) for x in extra)]
    refused(capsys, argv, *words)
    assert not rrd.exists() and not (tmp_path / "s.png").exists()


def test_live_needs_a_viewer(tmp_path, capsys):
    rrd = tmp_path / "r.rrd"
    refused(capsys, ["compare", "--preset", "paper-fast", "--duration", "0.5", "--out", str(rrd),
                     "--live"], "--live streams to a viewer", "--spawn or --connect")
    assert not rrd.exists()


class Spy:
    """A recording stream that notes which model was flying at each `send_columns`."""

    def __init__(self, rec, flying):
        self.rec, self.flying, self.sends = rec, flying, []

    def send_columns(self, entity, *args, **kwargs):
        self.sends.append((entity, self.flying[0]))
        return self.rec.send_columns(entity, *args, **kwargs)

    def __getattr__(self, name):
        return getattr(self.rec, name)


def test_live_streams_chunks_while_a_model_flies_and_ends_as_the_rrd(tmp_path):
    from contextlib import contextmanager
    from dataclasses import replace

    import rerun as rr

    from analytic.presets import preset
    from unicycle_mj.comparison import run_models
    from unicycle_mj.view.layout import log_comparisons
    from unicycle_mj.view.live import LiveStream
    from unicycle_mj.view.readback import read_rrd

    sc = replace(preset("paper-fast"), duration=1.2)  # 121 samples: 3 chunks of 50
    models = ("analytic", "mujoco", "mujoco-ideal")
    rec = rr.RecordingStream("unicycle-mj")
    rec.set_sinks(rr.FileSink(str(tmp_path / "viewer.rrd")))
    flying = [None]
    spy = Spy(rec, flying)
    live = LiveStream(spy, [sc.name], [models])

    @contextmanager
    def watch(name):
        with live.watch(0)(name):
            flying[0] = name
            yield
        flying[0] = None

    run = run_models(sc, models=models, watch=watch)
    live.finish([run])
    rec.disconnect()
    during = [who for entity, who in spy.sends if entity == f"{sc.name}/mujoco/tilt"]
    # 50, 50 while it flew, the last 21 as its run ended; nothing more at the finish
    assert during == ["mujoco"] * 3
    log_comparisons([run], tmp_path / "file.rrd")  # the .rrd, as without a live stream
    # the recordings' start times aside (/__properties), the same data
    assert recording_differences(tmp_path / "viewer.rrd", tmp_path / "file.rrd",
                                 frozenset({"/__properties"})) == []
    file = read_rrd(tmp_path / "file.rrd")
    assert len(file[f"/{sc.name}/mujoco-ideal/force"]["Scalars:scalars"]) == 121
