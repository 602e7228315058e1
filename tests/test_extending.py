"""docs/extending.md's plugin package (examples/plugin, unicycle-slalom), installed for real by
pip: its four entries register beside the built-ins, each passes its public checker, and the
path, controller and simulator fly from flags, ``--set``, a TOML file and ``sweep --vary``; the
study runs from the CLI.

pip installs it with ``--target`` into a temporary directory (setuptools' build backend, no
network). For importlib.metadata the package is then a ``*.dist-info`` folder in a directory
on sys.path: subprocesses get that directory on PYTHONPATH; in process it is put on sys.path
and ``importlib.invalidate_caches()`` drops metadata's cached directory listings, and the
registries, which load once, are reloaded (and restored afterwards). The commands run in
process on those registries; one runs in a fresh interpreter, which finds the package on
PYTHONPATH alone."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import cli, in_process

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "examples" / "plugin"
DIST = "unicycle-slalom"


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The tutorial's package installed by pip into a fresh directory (its source copied
    first: setuptools writes build/ and *.egg-info beside the sources)."""
    tmp = tmp_path_factory.mktemp("plugin")
    src = tmp / "src"
    shutil.copytree(PLUGIN, src)
    target = tmp / "site"
    r = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
         "--no-index", "--quiet", "--target", str(target), str(src)],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert (target / "unicycle_slalom" / "simulator.py").is_file()
    return target


@pytest.fixture(scope="module")
def env(site) -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(site), *filter(None, [e.get("PYTHONPATH")])])
    return e


@pytest.fixture(scope="module")
def registries(site, plugin_registries):
    """The four registries reloaded with the package on sys.path, then restored as they were
    (the rest of the session sees no plugin)."""
    with plugin_registries(site, "unicycle_slalom") as regs:
        yield regs


ENTRIES = {"path": "slalom", "controller": "smooth-limit", "simulator": "analytic-rk4",
           "study": "slalom"}
MODULES = {"path": "unicycle_slalom.path", "controller": "unicycle_slalom.controller",
           "simulator": "unicycle_slalom.simulator", "study": "unicycle_slalom.study"}


def test_the_four_entries_are_registered_beside_the_builtins(registries):
    for seam, name in ENTRIES.items():
        reg = registries[seam]
        entry = reg.entry(name)
        assert entry.distribution == DIST and entry.available, entry
        obj = entry.obj
        module = getattr(obj, "__module__", None) if seam in ("path", "controller") else None
        assert module in (MODULES[seam], None)
        assert not reg.problems, reg.problems
        assert any(e.distribution == "unicycle-mj" for e in reg.entries())  # built-ins kept
    assert [p.name for p in registries["path"].entry("slalom").schema] == [
        "amplitude", "period", "count"]
    assert registries["simulator"]["analytic-rk4"].run.__module__ == MODULES["simulator"]
    assert registries["study"]["slalom"].module == MODULES["study"]


def test_each_extension_passes_its_checker(registries):
    from unicycle_mj import check_controller, check_path, check_simulator, check_study

    slalom = registries["path"]["slalom"]
    check_path(slalom.example())
    check_path(slalom())
    check_controller(registries["controller"]["smooth-limit"].design)
    sim = registries["simulator"]["analytic-rk4"]
    cases = check_simulator(sim)
    # the deviations are RK4's error, not zero: analytic-rk4 is a second integration
    worst = max(c.deviation.signals["lateral_error"].max_abs for c in cases)
    assert 0.0 < worst <= sim.tolerances["lateral_error"]
    result = check_study(registries["study"]["slalom"])
    assert {r.model for r in result.rows} == {"analytic", "analytic-rk4"}
    assert all(r.status == "ok" and 0.0 < r.max_lateral_error < 0.5 for r in result.rows)


FLY = ["--path", "slalom", "--controller", "smooth-limit", "--models", "analytic,analytic-rk4",
       "--speed", "2", "--duration", "1", "--out", "", "--json", "-"]


def one_run(r: subprocess.CompletedProcess) -> dict:
    assert r.returncode == 0, r.stderr[-2000:]
    (run,) = json.loads(r.stdout)["runs"]
    return run


def test_compare_from_flags_within_the_declared_tolerances(registries):
    from unicycle_slalom.simulator import TOLERANCES

    run = one_run(in_process("compare", *FLY))
    assert run["scenario"]["path"] == {"type": "slalom", "amplitude": 0.2, "period": 8.0,
                                       "count": 2}
    assert run["controller"]["type"] == "smooth-limit" and run["controller"]["limit"] == 20.0
    assert run["settings"]["analytic-rk4"] == {"step": 0.001}
    assert [m["status"] for m in run["models"].values()] == ["ok", "ok"]
    dev = run["deviation"]["analytic-rk4"]
    for signal, limit in TOLERANCES.items():
        assert dev[signal]["max_abs"] <= limit, (signal, dev[signal])
    assert dev["lateral_error"]["max_abs"] > 0.0


def test_set_reaches_each_extension(registries):
    base = one_run(in_process("compare", *FLY))
    run = one_run(in_process("compare", *FLY, "--set", "path.amplitude=0.3", "--set",
                             "controller.limit=0.5", "--set", "analytic-rk4.step=0.002"))
    assert run["scenario"]["path"]["amplitude"] == 0.3
    assert run["controller"]["limit"] == 0.5
    assert run["settings"]["analytic-rk4"] == {"step": 0.002}
    for model in run["models"].values():  # the smooth saturation bounds the force
        assert 0.45 < model["u_max"] <= 0.5 < base["models"]["analytic"]["u_max"]
    # a coarser step, a larger deviation from the reference
    assert (run["deviation"]["analytic-rk4"]["lateral_error"]["max_abs"]
            > base["deviation"]["analytic-rk4"]["lateral_error"]["max_abs"])


def test_a_toml_file_and_a_sweep_over_plugin_keys(registries, tmp_path):
    f = tmp_path / "slalom.toml"
    text = (PLUGIN / "slalom.toml").read_text().replace("duration = 6.0", "duration = 1.0")
    f.write_text(text)
    run = one_run(in_process("compare", "--scenario", str(f), "--out", "", "--json", "-"))
    assert run["scenario"]["path"] == {"type": "slalom", "amplitude": 0.3, "period": 8.0,
                                       "count": 2}
    assert run["controller"]["limit"] == 2.0 and run["settings"]["analytic-rk4"]["step"] == 0.002
    r = in_process("sweep", "--scenario", str(f), "--vary", "path.amplitude=0.1,0.3", "--vary",
                   "analytic-rk4.step=0.001,0.002", "--jobs", "1", "--quiet", "--out", "",
                   "--json", "-")
    assert r.returncode == 0, r.stderr[-2000:]
    points = {(p["point"]["path.amplitude"], p["point"]["analytic-rk4.step"]):
              p["deviation"]["analytic-rk4"]["lateral_error"]["max_abs"]
              for p in json.loads(r.stdout)["runs"]}
    assert sorted(points) == [(0.1, 0.001), (0.1, 0.002), (0.3, 0.001), (0.3, 0.002)]
    assert points[(0.3, 0.002)] == pytest.approx(run["deviation"]["analytic-rk4"][
        "lateral_error"]["max_abs"], rel=1e-12)  # the file's own point
    for amplitude in (0.1, 0.3):  # each point flew its own step
        assert points[(amplitude, 0.002)] > points[(amplitude, 0.001)] > 0.0


def test_the_study_runs_from_the_cli(env):
    """In a fresh interpreter: the package found from PYTHONPATH alone."""
    r = cli("slalom", "--quick", "--json", "-", env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = json.loads(r.stdout)["rows"]
    assert sorted({row["speed"] for row in rows}) == [1.0, 2.0]
    by = {(row["speed"], row["model"]): row["max_lateral_error"] for row in rows}
    for v in (1.0, 2.0):  # the two integrations of one model agree
        assert by[(v, "analytic-rk4")] == pytest.approx(by[(v, "analytic")], abs=1e-6)
    assert by[(2.0, "analytic")] > by[(1.0, "analytic")] > 0.0


def test_the_plugin_is_logged_and_exported_like_a_builtin(registries, tmp_path):
    """`--out` logs the plugin simulator's run beside the reference and `--export` writes its
    samples: read back from both files, its lateral error is the one the JSON reports."""
    import numpy as np

    from unicycle_mj.export import read_run
    from unicycle_mj.view.readback import read_rrd

    rrd, folder = tmp_path / "plugin.rrd", tmp_path / "export"
    folder.mkdir()
    fly = [a for a in FLY if a not in ("--out", "")]
    run = one_run(in_process("compare", *fly, "--out", str(rrd), "--export", str(folder)))
    reported = run["deviation"]["analytic-rk4"]["lateral_error"]["max_abs"]
    (table,) = folder.iterdir()
    runs = read_run(table)
    ref, rk4 = runs["analytic"], runs["analytic-rk4"]
    assert rk4.model == "analytic-rk4" and len(rk4.time) == len(ref.time) > 1
    assert np.max(np.abs(rk4.path.lateral_error - ref.path.lateral_error)) == reported
    logged = [e for e in read_rrd(rrd) if "analytic-rk4" in e]
    assert logged, "the plugin model has no entity in the recording"
