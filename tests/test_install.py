"""It installs like a library: a wheel built from the checkout, installed into a fresh venv,
runs from a folder outside the checkout with the model file and the scenarios read from inside
the package; the sdist carries what its tests read, and they pass from it unpacked."""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd: list[str], cwd: Path, timeout: float = 300,
         bytecode: bool = False) -> subprocess.CompletedProcess:
    """``cmd`` without this checkout on the path; with ``bytecode``, free to write .pyc files
    (which this machine's PYTHONDONTWRITEBYTECODE forbids), as a user's installed commands do."""
    drop = ("PYTHONPATH", "VIRTUAL_ENV") + (("PYTHONDONTWRITEBYTECODE",) if bytecode else ())
    env = {k: v for k, v in os.environ.items() if k not in drop}
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert res.returncode == 0, f"{' '.join(cmd)} failed:\n{res.stdout}\n{res.stderr}"
    return res


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT), "-w", str(out)], ROOT)
    (whl,) = out.glob("unicycle_mj-*.whl")
    return whl


def test_wheel_contains_the_model_and_main(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    # the top-level models/ folder, shipped inside the package by the build configuration
    for model in ("unicycle.xml", "scene.xml"):
        shipped = zipfile.ZipFile(wheel).read(f"unicycle_mj/models/{model}")
        assert shipped == (ROOT / "models" / model).read_bytes()
    # so are the scenarios and the examples, every file of them
    for folder in ("scenarios", "examples"):
        files = [f for f in (ROOT / folder).rglob("*") if f.is_file() and "__pycache__" not in
                 f.parts and not f.name.endswith(".egg-info")]
        assert files
        for f in files:
            rel = f.relative_to(ROOT).as_posix()
            assert zipfile.ZipFile(wheel).read(f"unicycle_mj/{rel}") == f.read_bytes(), rel
    assert "unicycle_mj/__main__.py" in names
    assert {"analytic/py.typed", "unicycle_mj/py.typed"} <= set(names)  # typed packages
    assert not [n for n in names if n.startswith("tests/")]


def test_wheel_carries_the_licence(wheel):
    """Apache-2.0: the LICENSE file and its SPDX expression in the wheel's metadata."""
    z = zipfile.ZipFile(wheel)
    (meta,) = [n for n in z.namelist() if n.endswith(".dist-info/METADATA")]
    text = z.read(meta).decode()
    assert "License-Expression: Apache-2.0" in text.splitlines()
    (lic,) = [n for n in z.namelist() if n.endswith(".dist-info/licenses/LICENSE")]
    assert z.read(lic) == (ROOT / "LICENSE").read_bytes()
    assert b"Apache License" in z.read(lic) and b"Version 2.0" in z.read(lic)


def test_building_leaves_nothing_in_the_tree(wheel):
    """The wheel was built from the checkout: no build/ or *.egg-info appeared there (read
    from the file system, not git: an unpacked sdist has no repository)."""
    assert not (ROOT / "build").exists()
    assert not list(ROOT.glob("*.egg-info"))


@pytest.mark.slow
def test_fresh_venv_runs_outside_the_checkout(wheel, tmp_path):
    """A real fresh venv (no system site-packages); dependencies from the index (pip's cache
    makes it quick); no .pyc compiled at install, which is most of an install's time."""
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp_path)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-compile",
          str(wheel)], tmp_path, timeout=600)
    away = tmp_path / "elsewhere"
    away.mkdir()
    # the commands below write the bytecode of what they import into the venv, once (nothing
    # was compiled at install), instead of each compiling numpy, scipy, mujoco, ... again
    run = functools.partial(_run, bytecode=True)
    version = run([str(py), "-m", "unicycle_mj", "--version"], away).stdout
    from importlib.metadata import version as installed_version

    assert version.strip() == f"unicycle-mj {installed_version('unicycle-mj')}"
    where = run([str(py), "-c", "import unicycle_mj.sim.model as m; print(m.DEFAULT_MJCF)"],
                away).stdout.strip()
    assert where.startswith(str(venv)) and where.endswith("unicycle_mj/models/unicycle.xml")
    res = run([str(venv / "bin" / "unicycle-mj"), "simulate", "--model", "mujoco",
               "--preset", "paper-slow", "--duration", "0.2", "--json", "-"], away)
    rep = json.loads(res.stdout)
    assert rep["status"] == "ok"
    # the shipped scenarios, listed and found by name from inside the installed package
    listed = run([str(venv / "bin" / "unicycle-mj"), "scenarios"], away).stdout.splitlines()
    assert sorted(ln.split()[0] for ln in listed) == sorted(
        p.stem for p in (ROOT / "scenarios").glob("*.toml"))
    res = run([str(venv / "bin" / "unicycle-mj"), "simulate", "--scenario", "paper-fast",
               "--duration", "0.2", "--json", "-"], away)
    man = json.loads(res.stdout)["provenance"]["maneuvers"][0]
    assert man["name"].startswith("paper-fast") and man["controller"]["design_speed"] == 5.0
    assert sorted(p.name for p in away.iterdir()) == []  # no MUJOCO_LOG.TXT, nothing else


SDIST_SUBSET = [
    "tests/test_versions.py",
    "tests/test_layers.py",
    "tests/test_scenario_files.py::test_the_folder_holds_what_it_promises",
    "tests/test_scenario_files.py::test_shipped_scenarios_are_the_folder",
    "tests/test_benchmark.py::test_markdown_is_rendered_from_the_committed_json",
]
"""Cheap tests that read the top-level folders (scenarios/, docs/, constraints.txt) and every
module's source; the whole suite from an unpacked sdist is a run by hand (docs/packaging.md)."""


@pytest.mark.slow
def test_sdist_is_self_contained(tmp_path):
    """The sdist (as `python -m build --sdist` makes it) holds the folders its tests read, and
    a cheap part of its tests passes from it unpacked, away from the checkout."""
    out = tmp_path / "dist"
    _run([sys.executable, "-m", "build", "--sdist", "--outdir", str(out), str(ROOT)], ROOT)
    (sdist,) = out.glob("unicycle_mj-*.tar.gz")
    with tarfile.open(sdist) as tar:
        tar.extractall(tmp_path, filter="data")
    (src,) = [p for p in tmp_path.iterdir() if p.name.startswith("unicycle_mj-")]
    for folder in ("models", "scenarios", "examples", "docs", "tests", "analytic", "unicycle_mj"):
        tracked = {f.relative_to(ROOT) for f in (ROOT / folder).rglob("*")
                   if f.is_file() and "__pycache__" not in f.parts}
        unpacked = {f.relative_to(src) for f in (src / folder).rglob("*") if f.is_file()}
        assert tracked <= unpacked, sorted(map(str, tracked - unpacked))[:5]
    assert (src / "LICENSE").read_bytes() == (ROOT / "LICENSE").read_bytes()
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV",)}
    env["PYTHONPATH"] = str(src)  # the unpacked copy's modules, not the checkout's
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          *SDIST_SUBSET], cwd=src, env=env, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]
    assert " passed" in res.stdout and "failed" not in res.stdout
