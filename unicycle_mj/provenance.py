"""Provenance of a report: what produced it, enough to produce it again.

The scenario flown (path, speed, duration, parameters) and the scenario file it was read from
(path and sha256), the model file and the files it includes (paths and sha256), each model's
settings (MuJoCo's, Drake's), the controller and its parameters, the versions of the packages
that compute (pydrake's where installed), and the command line less where its outputs went
(`OUTPUT_FLAGS`: --json, --out, --screenshot, --export and its format are left out, with their
values; input paths such as --scenario and --mjcf stay as given, their files recorded
resolved, with their hashes). No wall clock and no host name: the same command gives the same
JSON.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

PACKAGES = ("unicycle-mj", "mujoco", "rerun-sdk", "numpy", "scipy")
"""Distributions whose versions a report records."""
OPTIONAL_PACKAGES = ("drake",)
"""Distributions of the optional extras recorded where installed (pydrake is ``drake``)."""


def versions() -> dict[str, str | None]:
    """The installed version of each of `PACKAGES` (None where one is not installed) and of
    the `OPTIONAL_PACKAGES` installed."""
    return dict(_installed_versions())


@lru_cache(maxsize=1)
def _installed_versions() -> tuple[tuple[str, str | None], ...]:
    # read once a process: each lookup parses a distribution's whole METADATA (~3 ms each;
    # a recording's provenance asked twice)
    from importlib.metadata import PackageNotFoundError, version

    out: list[tuple[str, str | None]] = []
    for name in PACKAGES + OPTIONAL_PACKAGES:
        try:
            out.append((name, version(name)))
        except PackageNotFoundError:
            if name in PACKAGES:
                out.append((name, None))
    return tuple(out)


@lru_cache(maxsize=32)
def _sha256(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def file_record(path: str | Path) -> dict[str, Any]:
    """A file a run read: its resolved path and the sha256 of its bytes."""
    p = Path(path).resolve()
    st = p.stat()
    return {"path": str(p), "sha256": _sha256(str(p), st.st_mtime_ns, st.st_size)}


def model_file(path: str | Path | None) -> dict[str, Any]:
    """The MJCF file a MuJoCo run reads: its path (None: the one shipped in the package), the
    sha256 of its bytes, and ``includes``: each file its ``<include file=...>`` elements pull
    in, recursively (`mjcf_includes`), with its sha256 (they are part of the model too)."""
    from unicycle_mj.sim.model import DEFAULT_MJCF

    p = Path(DEFAULT_MJCF if path is None else path)
    st = p.stat()
    return {"path": str(p), "shipped": path is None,
            "sha256": _sha256(str(p), st.st_mtime_ns, st.st_size),
            "includes": [file_record(f) for f in mjcf_includes(p)]}  # fmt: skip


def mjcf_includes(path: Path) -> list[Path]:
    """The files ``<include file="...">`` pulls into the MJCF ``path``, in document order, each
    once, recursively; a relative name is resolved against the main file's folder, as MuJoCo
    does. A file that cannot be parsed or found here is MuJoCo's to report at load."""
    import xml.etree.ElementTree as ET

    root_dir, seen, out = path.resolve().parent, {path.resolve()}, []
    todo = [path]
    while todo:
        try:
            tree = ET.parse(todo.pop(0))
        except (OSError, ET.ParseError):
            continue
        for el in tree.iter("include"):
            name = el.get("file")
            if not name:
                continue
            f = (root_dir / name).resolve()
            if f in seen or not f.is_file():
                continue
            seen.add(f)
            out.append(f)
            todo.append(f)
    return out


def maneuver(man: Any) -> dict[str, Any]:
    """One maneuver's parameters, controller, settings and model file."""
    from analytic.controllers import describe_controller
    from unicycle_mj.comparison import describe_scenario, settings_dict

    settings = {name: settings_dict(s) for name, s in man.settings.items()}
    scenario = describe_scenario(man.scenario)  # the path, speed, duration, grid, control
    out: dict[str, Any] = {
        "name": man.scenario.name,
        "params": dataclasses.asdict(man.scenario.params),
        **{k: v for k, v in scenario.items() if k not in ("name", "params")},
        "controller": describe_controller(man.controller),
        "models": list(man.models),
        "settings": settings,
    }
    # the models that read an MJCF file: MuJoCo's own (its --mjcf), Drake the shipped one
    for name in ("mujoco", "mujoco-ideal", "drake"):
        if name in man.models and "model_file" not in out:
            out["model_file"] = model_file(getattr(man.settings.get(name), "mjcf", None))
    return out


def defaults() -> dict[str, Any]:
    """What a command that builds no maneuver (gains, the studies) starts from."""
    from analytic.params import TABLE_1
    from unicycle_mj.comparison import settings_dict
    from unicycle_mj.sim.model import DEFAULT_SETTINGS

    out = {
        "params": dataclasses.asdict(TABLE_1),
        "mujoco_settings": settings_dict(DEFAULT_SETTINGS),
        "model_file": model_file(None),
    }
    if versions().get("drake") is not None:  # a study may fly Drake at its defaults
        from unicycle_mj.drake.model import DEFAULT_DRAKE_SETTINGS  # imports no pydrake

        out["drake_settings"] = settings_dict(DEFAULT_DRAKE_SETTINGS)
    return out


OUTPUT_FLAGS = ("--json", "--out", "--screenshot", "--export", "--export-format")
"""Flags that say where results go, not what they are: left out of the recorded command, so
that the same run written to two places gives the same JSON."""
SILENT_FLAGS = ("--quiet", "--no-progress")
EXECUTION_FLAGS = ("--jobs",)
"""Flags that change how a command runs but not its results (a sweep's JSON is the same on any
number of workers): left out of the recorded command with their values."""


def command(argv: Sequence[str]) -> list[str]:
    """The command line that produced the results: ``argv`` less the output destinations
    (`OUTPUT_FLAGS`), the worker count (`EXECUTION_FLAGS`) with their values, and the progress
    switches."""
    out: list[str] = ["unicycle-mj"]
    skip = False
    for tok in argv:
        if skip:
            skip = False
            continue
        flag = tok.split("=", 1)[0]
        if flag in OUTPUT_FLAGS or flag in EXECUTION_FLAGS:
            skip = "=" not in tok
            continue
        if tok in SILENT_FLAGS:
            continue
        out.append(tok)
    return out


def provenance(argv: Sequence[str], maneuvers: Sequence[Any] = (),
               extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The provenance block: ``command`` (`command`), ``versions`` and either the
    ``maneuvers`` flown or the ``defaults`` used; ``extra`` adds command-specific entries."""
    out: dict[str, Any] = {"command": command(argv), "versions": versions()}
    if maneuvers:
        out["maneuvers"] = [maneuver(m) for m in maneuvers]
    else:
        out["defaults"] = defaults()
    out.update(extra or {})
    return out


RUN: dict[str, Any] = {"argv": [], "maneuvers": [], "extra": {}}
"""What the running command was given and built, for the provenance of its JSON and its .rrd
(set by the CLI's `main`, `maneuvers_from_args` and the commands)."""


def current() -> dict[str, Any]:
    """The provenance block of the running command (`RUN`): what its JSON carries and its
    recordings' properties (`unicycle_mj.view.sinks.send_provenance`)."""
    return provenance(RUN["argv"], RUN["maneuvers"], RUN["extra"])
