"""Helpers shared by the test modules (plain functions; fixtures live in conftest.py).

The `pythonpath = ["tests"]` option in pyproject.toml puts this folder on sys.path, so both
`pytest` and `python -m pytest` import it as `helpers`, from any working directory.
"""

from __future__ import annotations

import contextlib
import ctypes.util
import importlib.util
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from analytic.presets import preset
from analytic.state import State

IN_CI = os.environ.get("CI", "").lower() in ("true", "1")
"""CI (``CI=true``, which .ci/run sets) installs every part below: there a missing one fails."""


def _has_vulkan() -> bool:
    """A Vulkan loader and at least one driver manifest (Debian: libvulkan1, mesa-vulkan-drivers)."""
    if ctypes.util.find_library("vulkan") is None:
        return False
    if os.environ.get("VK_ICD_FILENAMES") or os.environ.get("VK_DRIVER_FILES"):
        return True
    dirs = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")
    return any(Path(d).is_dir() and any(Path(d).glob("*.json")) for d in dirs)


def _has_modules(*names: str) -> bool:
    return all(importlib.util.find_spec(n) is not None for n in names)


PARTS = {
    "vulkan": (_has_vulkan, "needs Vulkan for the headless viewer (Debian: apt-get install "
               "mesa-vulkan-drivers libvulkan1)"),
    "chromium": (lambda: bool(shutil.which("chromium") or shutil.which("chromium-browser")),
                 "needs Chromium for the web viewer (Debian: apt-get install chromium)"),
    "drake": (lambda: _has_modules("pydrake"), "needs the drake extra (pip install -e '.[drake]')"),
    "figure": (lambda: _has_modules("matplotlib"),
               "needs the figure extra (pip install -e '.[figure]')"),
    "dask": (lambda: _has_modules("distributed"), "needs the dask extra (pip install -e '.[dask]')"),
    "gym": (lambda: _has_modules("gymnasium"), "needs the gym extra (pip install -e '.[gym]')"),
    "docs": (lambda: _has_modules("mkdocs", "material", "mkdocstrings_handlers.python"),
             "needs the docs extra (pip install -e '.[docs]')"),
    "notebook": (lambda: _has_modules("nbformat", "nbclient", "rerun_notebook", "ipykernel",
                                      "matplotlib"),
                 "needs the notebook extra (pip install -e '.[notebook]')"),
}
"""What a test may need beyond `pip install -e '.[test]'`: name -> (present?, the one-line reason)."""


def missing(reason: str) -> None:
    """Skip with ``reason`` on a developer's machine; fail under CI, which installs everything."""
    if IN_CI:
        pytest.fail(f"{reason}: CI installs it, so it must be present", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def need(*parts: str) -> None:
    """Each of ``parts`` (keys of `PARTS`) present, or `missing` with its reason. Callable at a
    module's top (the whole module skipped, or failed in CI) or inside a test."""
    for part in parts:
        present, reason = PARTS[part]
        if not present():
            missing(reason)


def random_state(rng: np.random.Generator, tilt_max: float = 0.6) -> State:
    """A generic state: moderate tilt, nonzero r, sigma_r and every w."""
    return State(
        w1=rng.uniform(-2, 2),
        w2=rng.uniform(-15, 15),
        w3=rng.uniform(-2, 2),
        sigma_r=rng.uniform(-1, 1),
        tilt=rng.uniform(-tilt_max, tilt_max),
        slider_pos=rng.uniform(-0.3, 0.3),
        psi=rng.uniform(-np.pi, np.pi),
        phi=rng.uniform(-np.pi, np.pi),
        x_G=rng.uniform(-5, 5),
        y_G=rng.uniform(-5, 5),
    )


# The command line, run as a subprocess the way a user runs it.
CLI = [sys.executable, "-m", "unicycle_mj.cli"]
SLOW = ["--preset", "paper-slow"]
SHARP = ["--speed", "1", "--offset", "1", "--length", "1.7"]  # 1 - kappa*eps reaches 0


def cli(
    *argv: str, cwd: Path | None = None, env: dict | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    """`unicycle-mj ARGV` in a subprocess; text output captured."""
    return subprocess.run(
        [*CLI, *argv], capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env
    )


def in_process(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """`unicycle-mj ARGV` in this process (`unicycle_mj.cli.main`, in ``cwd``), its output
    captured: what `cli` returns, for a test of an error path (which needs no process of its own
    and would pay ~0.5-0.8 s of imports for one line)."""
    from unicycle_mj.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd or Path.cwd()), redirect_stdout(out), redirect_stderr(err), \
            warnings.catch_warnings():
        warnings.simplefilter("default")  # printed on the captured stderr, as in a process
        try:
            code = main(list(argv))
        except SystemExit as e:  # argparse: --help, or its own usage errors
            code = e.code if isinstance(e.code, int) else 1
    return subprocess.CompletedProcess(["unicycle-mj", *argv], code, out.getvalue(),
                                       err.getvalue())


def one_line_error(r: subprocess.CompletedProcess, *words: str) -> str:
    """Exit 2, exactly one line on stderr naming ``words``, no traceback; the line."""
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def strict_json(text: str):
    """json.loads that refuses NaN, Infinity and -Infinity."""

    def bad(c: str):
        raise AssertionError(f"non-finite number {c} in the JSON")

    return json.loads(text, parse_constant=bad)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago (no fixed ports: xdist-safe)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def check_recording(rrd: Path) -> None:
    """The .rrd of `compare --preset paper-slow` holds both models' full tilt series."""
    from unicycle_mj.view.readback import read_rrd

    data = read_rrd(rrd)
    sc = preset("paper-slow")
    for m in ("analytic", "mujoco"):
        assert len(data[f"/paper-slow/{m}/tilt"]["Scalars:scalars"]) == sc.n_steps + 1


def recording_differences(a: Path, b: Path, skip: frozenset[str] = frozenset()) -> list[str]:
    """Where two .rrd files' data differ, value by value (`read_rrd`; NaN equals NaN): the
    entities only one holds and each "ENTITY COLUMN" that differs; none: the same data.
    ``skip``: entities or columns not compared (what differs run to run, such as
    ``RecordingInfo:start_time``)."""
    import numpy as np

    from unicycle_mj.view.readback import read_rrd

    x, y = read_rrd(a), read_rrd(b)
    out = sorted(set(x) ^ set(y))
    for entity in sorted((set(x) & set(y)) - skip):
        if x[entity].keys() != y[entity].keys():
            out.append(entity)
            continue
        for col, u in x[entity].items():
            v = y[entity][col]
            equal = (u.shape == v.shape and np.array_equal(u, v, equal_nan=True)
                     if isinstance(u, np.ndarray) else u == v)
            if not equal and col not in skip:
                out.append(f"{entity} {col}")
    return out


@contextmanager
def deadline(seconds: float) -> Iterator[None]:
    """Fail (instead of hanging) if the block takes longer than ``seconds``."""

    def expired(*_):
        raise TimeoutError(f"took longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def refused(capsys, argv: list[str], *words: str) -> str:
    """``main(argv)`` in-process: exit 2, exactly one line on stderr naming ``words``; the line."""
    from unicycle_mj.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, err
    return err


def without_compiler(monkeypatch, tmp_path: Path, library_module) -> None:
    """No C compiler anywhere and an empty cache, so the compiled loop of ``library_module``
    (`analytic.compiled` or `unicycle_mj.sim.compiled`) cannot be built in this test."""
    monkeypatch.setattr(library_module, "_LIB", library_module._Library())
    monkeypatch.setenv("UNICYCLE_MJ_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "no-such-compiler")
    monkeypatch.setenv("PATH", str(tmp_path))  # no cc, gcc or clang either
    monkeypatch.setattr("sysconfig.get_config_var", lambda name: None)


def children(pid: int) -> set[int]:
    """The pids of the processes whose parent is ``pid`` (Linux /proc)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (exists and is not a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"
