"""The main job's Rerun logging by part, and what a thread running Python costs runs beside it.

    python benchmarks/logging_parts.py [--repeats N] [--thread]

The main job's runs (both presets, both models) logged to an .rrd file ``N`` times (default 7)
with a wall clock around each part (rerun-sdk encodes and writes in its own threads, so the
elapsed time is what the caller waits for); medians in ms and as a share of the simulations
(benchmarks/run.py's ``logging_vs_sim``). Then the same with no data and an empty blueprint:
what a recording costs at all. With ``--thread``: the runs, then paper-slow on MuJoCo alone,
each alone and beside a thread that runs Python for as long (what compare's Rerun import in its
thread is to the runs), medians of ``N``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

from timers import PartTimes

ORDER = (
    "blueprint built",
    "sinks opened, blueprint sent",
    "series (static style + columns)",
    "unicycle: shapes and poses",
    "  of which poses (mj_kinematics)",
    "the rest (other entities, Python)",
    "flush",
    "file closed",
    "fsync and rename",
)


def _simulations() -> tuple[list, float]:
    from analytic.presets import PRESETS, preset
    from unicycle_mj.comparison import run_models

    runs = [run_models(preset(name)) for name in PRESETS]  # the libraries loaded
    times = []
    for _ in range(3):
        t = time.perf_counter()
        runs = [run_models(preset(name)) for name in PRESETS]
        times.append(time.perf_counter() - t)
    return runs, statistics.median(times)


def parts(repeats: int) -> None:
    import rerun as rr
    import rerun.blueprint as rrb

    import unicycle_mj.view.geometry as geometry
    import unicycle_mj.view.layout as layout
    import unicycle_mj.view.reaction as reaction
    import unicycle_mj.view.sinks as sinks

    runs, t_sim = _simulations()
    spent = PartTimes(time.perf_counter)
    wrap = spent.wrap

    wrap(layout, "blueprint", "blueprint built")
    wrap(rr.RecordingStream, "set_sinks", "sinks opened, blueprint sent")
    wrap(layout, "log_series", "series (static style + columns)")
    wrap(reaction, "log_series", "series (static style + columns)")
    wrap(layout, "log_unicycle", "unicycle: shapes and poses")
    wrap(geometry, "body_poses", "  of which poses (mj_kinematics)")
    wrap(rr.RecordingStream, "flush", "flush")
    wrap(rr.RecordingStream, "disconnect", "file closed")
    wrap(sinks, "commit", "fsync and rename")
    per_part: dict[str, list[float]] = defaultdict(list)
    totals, bare = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "parts.rrd"
        layout.log_comparisons(runs, out)
        for _ in range(repeats):
            spent.clear()
            t = time.perf_counter()
            layout.log_comparisons(runs, out)
            totals.append(time.perf_counter() - t)
            for part, s in spent.items():
                per_part[part].append(s)
            t = time.perf_counter()
            sinks.send(lambda rec: None, rrb.Blueprint(), out)
            bare.append(time.perf_counter() - t)
    total = statistics.median(totals)
    print(f"simulations {t_sim * 1e3:.0f} ms; logging {total * 1e3:.1f} ms "
          f"({total / t_sim:.3f} of them; range {min(totals) * 1e3:.1f}-{max(totals) * 1e3:.1f})")
    medians = {part: statistics.median(v) for part, v in per_part.items()}
    medians["the rest (other entities, Python)"] = total - sum(
        v for part, v in medians.items() if not part.startswith(" ")
    )
    for part in ORDER:
        s = medians.get(part, 0.0)
        print(f"  {part:<34} {s * 1e3:7.1f} ms  {s / t_sim:6.3f}")
    b = statistics.median(bare)
    print(f"no data, an empty blueprint: {b * 1e3:.1f} ms ({b / t_sim:.3f})")


def _spin(stop: threading.Event) -> None:
    while not stop.is_set():
        sum(range(1000))


def alone_and_beside(label: str, run: Callable[[], object], repeats: int) -> None:
    """Print ``run``'s wall time alone, then beside a thread running Python for as long
    (interleaved, medians and ranges in ms)."""
    alone, beside = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        alone.append(time.perf_counter() - t)
        stop = threading.Event()
        thread = threading.Thread(target=_spin, args=(stop,))
        thread.start()
        t = time.perf_counter()
        run()
        beside.append(time.perf_counter() - t)
        stop.set()
        thread.join()
    for name, v in (("alone", alone), ("beside a Python thread", beside)):
        print(f"{label} {name:<24} {statistics.median(v) * 1e3:6.0f} ms "
              f"(range {min(v) * 1e3:.0f}-{max(v) * 1e3:.0f})")


def beside_a_thread(repeats: int) -> None:
    """Both presets' comparisons, then MuJoCo's compiled loop alone (what its returns from C
    to the interpreter cost beside a thread that holds the GIL), each alone and beside it."""
    from analytic.controllers import default_controller
    from analytic.presets import PRESETS, preset
    from unicycle_mj.comparison import run_models
    from unicycle_mj.sim.model import load_model
    from unicycle_mj.sim.simulate import simulate

    alone_and_beside("runs", lambda: [run_models(preset(name)) for name in PRESETS], repeats)
    sc = preset("paper-slow")
    ctrl, model = default_controller(sc), load_model(sc.params)
    alone_and_beside("paper-slow on MuJoCo", lambda: simulate(sc, ctrl, model=model), repeats)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--thread", action="store_true")
    a = ap.parse_args()
    beside_a_thread(a.repeats) if a.thread else parts(a.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
