"""Plugins: a package installed beside the project (here a module and its ``*.dist-info`` on
PYTHONPATH) adds a path, a controller with a parameter and a simulator with settings, which
work from the flags, ``--set``, a TOML file and ``sweep --vary`` with no edit to the project;
a broken plugin is one line naming it and the rest keeps working; ``--set`` errors are one
line each. And the one Registry type itself (`unicycle_mj.registry`)."""

from __future__ import annotations

import json
import os
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

from analytic.errors import InvalidInputError
from helpers import cli, in_process, one_line_error, refused
from unicycle_mj.registry import (
    CONTROLLERS,
    PATHS,
    Kind,
    NotInstalledError,
    Param,
    Registry,
    bind,
    entry_points_of,
)

PLUGIN = '''
"""A third party's extensions of unicycle-mj (a test's fake distribution)."""
import dataclasses

from analytic.controllers import PolePlacement
from analytic.paths import StraightLine
from unicycle_mj.simulators import SIMULATORS, Simulator


class TiltedLine(StraightLine):
    """A straight line through the origin at ``angle`` [rad] (a plugin's path)."""

    type_name = "tilted_line"

    def __init__(self, angle: float = 0.0) -> None:
        super().__init__(heading=angle)

    def describe(self):
        return {"type": self.type_name, "angle": self.psi0}


@dataclasses.dataclass(frozen=True)
class Scaled:
    """The paper's pole placement with its force times ``scale`` (a plugin's controller)."""

    inner: PolePlacement
    scale: float

    @classmethod
    def design(cls, speed, params=None, scale: float = 1.0):
        return cls(PolePlacement.design(speed, params), scale)

    def force(self, x, q):
        return self.scale * self.inner.force(x, q)

    def describe(self):
        return {"type": "scaled", "scale": self.scale}


@dataclasses.dataclass(frozen=True)
class ShiftSettings:
    shift: float = 0.0
    repeats: int = 1


def _shifted(scenario, controller, settings):
    tr = SIMULATORS["analytic"].simulate(scenario, controller)
    return dataclasses.replace(tr, model="shifted", path=tr.path._replace(
        lateral_error=tr.path.lateral_error + settings.shift * settings.repeats))


SHIFTED = Simulator("shifted", _shifted, ShiftSettings, "the analytic run, eps shifted")
FAKE_MUJOCO = Simulator("mujoco", _shifted, ShiftSettings, "a second simulator named mujoco")
NOT_A_CLASS = 3
'''
ENTRY_POINTS = """
[unicycle_mj.paths]
tilted_line = fakeplug:TiltedLine

[unicycle_mj.controllers]
scaled = fakeplug:Scaled

[unicycle_mj.simulators]
shifted = fakeplug:SHIFTED
"""
BROKEN_ENTRY_POINTS = """
[unicycle_mj.paths]
broken = nosuchmodule_xyz:Path

[unicycle_mj.controllers]
wrongtype = fakeplug:NOT_A_CLASS

[unicycle_mj.simulators]
mujoco = fakeplug:FAKE_MUJOCO
"""


def distribution(root: Path, name: str, entry_points: str) -> None:
    info = root / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(entry_points))


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("site")
    (root / "fakeplug.py").write_text(PLUGIN)
    distribution(root, "fakeplug", ENTRY_POINTS)
    return root


@pytest.fixture(scope="module")
def plugin_env(plugin_site) -> dict[str, str]:
    """A subprocess's environment with the plugin on PYTHONPATH (a fresh interpreter finds it)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(plugin_site), *filter(None, [env.get("PYTHONPATH")])])
    return env


@pytest.fixture
def plugin_loaded(plugin_site, plugin_registries) -> Iterator[None]:
    """The registries of this process reloaded with the plugin (restored after the test): the
    commands that fly it run in process."""
    with plugin_registries(plugin_site, "fakeplug"):
        yield


FLY = ["--speed", "1", "--path", "tilted_line", "--controller", "scaled", "--models",
       "analytic,shifted", "--duration", "0.2", "--out", ""]


def test_a_plugin_shows_in_the_choices(plugin_env):
    r = cli("compare", "--help", env=plugin_env)
    assert r.returncode == 0, r.stderr
    help_text = " ".join(r.stdout.split())
    assert "tilted_line" in help_text and "scaled" in help_text and "shifted" in help_text
    assert r.stderr == ""


def test_a_plugin_flies_from_flags_and_set(plugin_loaded):
    r = in_process("compare", *FLY, "--set", "path.angle=0.02", "--set", "controller.scale=1.25",
                   "--set", "shifted.shift=0.002", "--set", "shifted.repeats=2", "--json", "-")
    assert r.returncode == 0, r.stderr
    (run,) = json.loads(r.stdout)["runs"]
    assert run["scenario"]["path"] == {"type": "tilted_line", "angle": 0.02}
    assert run["controller"] == {"type": "scaled", "scale": 1.25}
    dev = run["deviation"]["shifted"]["lateral_error"]["max_abs"]
    assert dev == pytest.approx(0.004, rel=1e-9)  # shift x repeats, both from --set


def test_a_plugin_flies_from_toml_and_is_swept(plugin_loaded, tmp_path):
    f = tmp_path / "plugin.toml"
    f.write_text(textwrap.dedent("""
        speed = 1.0
        duration = 0.2
        models = ["analytic", "shifted"]
        [path]
        type = "tilted_line"
        angle = 0.01
        [controller]
        type = "scaled"
        scale = 0.9
        [shifted]
        shift = 0.001
    """))
    r = in_process("compare", "--scenario", str(f), "--out", "", "--json", "-")
    assert r.returncode == 0, r.stderr
    (run,) = json.loads(r.stdout)["runs"]
    assert run["controller"]["scale"] == 0.9
    assert run["deviation"]["shifted"]["lateral_error"]["max_abs"] == pytest.approx(1e-3)
    r = in_process("sweep", "--scenario", str(f), "--vary", "controller.scale=0.8,1.2",
                   "--vary", "shifted.repeats=1,3", "--jobs", "1", "--quiet", "--out", "",
                   "--json", "-")
    assert r.returncode == 0, r.stderr
    runs = json.loads(r.stdout)["runs"]
    got = sorted((p["point"]["controller.scale"], p["point"]["shifted.repeats"],
                  round(p["deviation"]["shifted"]["lateral_error"]["max_abs"], 9)) for p in runs)
    assert got == [(0.8, 1, 0.001), (0.8, 3, 0.003), (1.2, 1, 0.001), (1.2, 3, 0.003)]
    bad = in_process("compare", "--scenario", str(f), "--set", "controller.gain=2")
    one_line_error(bad, "controller.gain", "unknown key", "scale")


def test_a_broken_plugin_is_one_line_and_the_rest_works(plugin_env, tmp_path):
    distribution(tmp_path, "brokenplug", BROKEN_ENTRY_POINTS)
    env = {**plugin_env, "PYTHONPATH": os.pathsep.join([str(tmp_path), plugin_env["PYTHONPATH"]])}
    r = cli("compare", *FLY, "--json", "-", env=env)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    lines = [x for x in r.stderr.splitlines() if "warning" in x]
    assert len(lines) == 3, lines
    for entry, why in (("unicycle_mj.paths:broken", "ModuleNotFoundError"),
                       ("unicycle_mj.controllers:wrongtype", "not a class"),
                       ("unicycle_mj.simulators:mujoco", "already registered by unicycle-mj")):
        (line,) = [x for x in lines if entry in x]
        assert "brokenplug" in line and why in line and "skipped" in line, line
    assert json.loads(r.stdout)["runs"][0]["models"]["shifted"]["status"] == "ok"


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--set", "path.nope=1"], ["path.nope", "unknown key", "offset, length"]),
        (["--set", "path.offset=wide"], ["path.offset", "'wide'", "not a number"]),
        (["--set", "params.point_mass"], ["--set", "KEY=VALUE"]),
        (["--set", "mujoco.condim=2.5"], ["mujoco.condim", "whole number"]),
        (["--set", "nosuch.key=1"], ["nosuch", "unknown table"]),
    ],
)
def test_set_errors_are_one_line_before_any_work(capsys, tmp_path, argv, words):
    js = tmp_path / "out.json"
    js.write_text("keep")
    refused(capsys, ["compare", "--preset", "paper-slow", *argv, "--json", str(js)], *words)
    assert js.read_text() == "keep"


def test_set_is_typed_by_the_schema(capsys):
    from unicycle_mj.cli.maneuvers import apply_sets

    base = {"speed": 1.0, "path": {"type": "lane_change", "offset": 1, "length": 6}}
    spec = apply_sets(base, {"path.offset": "0.5", "controller.poles": "-6",
                             "mujoco.mjcf": "my.xml", "mujoco.solimp": "0.9,0.95,0.001,0.5,2",
                             "control.period": "0.002", "models": "analytic,mujoco-ideal"})
    assert spec["path"]["offset"] == 0.5 and spec["controller"]["poles"] == -6
    assert spec["mujoco"] == {"mjcf": "my.xml", "solimp": [0.9, 0.95, 0.001, 0.5, 2]}
    assert spec["control"]["period"] == 0.002
    assert spec["models"] == ["analytic", "mujoco-ideal"]


def test_the_registry_type():
    kind = Kind("thing", lambda o: None if isinstance(o, int) else "not an int", str,
                lambda o: (Param("size", int, o),))
    reg: Registry[int] = Registry("unicycle_mj.nothing", kind)
    with pytest.raises(NotInstalledError, match="pip install -e ."):
        len(reg)
    reg._entries = {}  # as loaded, with nothing declared
    reg.register(3, "three", "a number")
    assert reg["three"] == 3 and reg.entry("three").description == "a number"
    assert reg.entry("three").schema == (Param("size", int, 3),)
    with pytest.raises(ValueError, match="already registered"):
        reg.register(4, "three")
    with pytest.raises(TypeError, match="not an int"):
        reg["four"] = "4"
    with pytest.raises(InvalidInputError, match="'five' is unknown; expected one of three"):
        reg.lookup("five")
    del reg["three"]
    assert list(reg) == []


def test_the_registries_share_one_read_of_the_entry_points(monkeypatch, plugin_site):
    import importlib.metadata

    reads = []

    def counted(**params):
        reads.append(params)
        return real(**params)

    real = importlib.metadata.entry_points
    monkeypatch.setattr(importlib.metadata, "entry_points", counted)
    monkeypatch.setattr("unicycle_mj.registry._ENTRY_POINTS", [])
    builtin = {ep.name for ep in entry_points_of("unicycle_mj.paths")}
    assert builtin and "tilted_line" not in builtin
    assert {ep.group for ep in entry_points_of("unicycle_mj.simulators")} == {
        "unicycle_mj.simulators"}
    assert len(reads) == 1  # the second group from the same read
    monkeypatch.syspath_prepend(str(plugin_site))  # a plugin's folder: read anew
    assert {ep.name for ep in entry_points_of("unicycle_mj.paths")} == builtin | {"tilted_line"}
    assert len(reads) == 2


def test_bind_checks_keys_and_types():
    schema = (Param("a", float), Param("b", tuple[float, ...], (1.0, 2.0)),
              Param("c", complex | None, None))
    assert bind(schema, {"a": 1, "b": 3, "c": [1, 2]}, "t") == {"a": 1.0, "b": (3.0, 3.0),
                                                                  "c": 1 + 2j}
    with pytest.raises(InvalidInputError, match=r"^t\.d: unknown key; expected one of a, b, c"):
        bind(schema, {"a": 1, "d": 2}, "t")
    with pytest.raises(InvalidInputError, match=r"^t\.a: missing"):
        bind(schema, {}, "t")
    with pytest.raises(InvalidInputError, match=r"t\.a = True is not a number"):
        bind(schema, {"a": True}, "t")


def test_analytic_lookups_agree_with_the_registry():
    """analytic keeps its own tables of its built-ins (it may not import the registry); each
    of them is registered under the same name as the same object."""
    from analytic.controllers import CONTROLLERS as ANALYTIC_CONTROLLERS
    from analytic.paths import PATH_TYPES

    for name, cls in PATH_TYPES.items():
        assert PATHS[name] is cls and PATHS.entry(name).distribution == "unicycle-mj"
    for name, design in ANALYTIC_CONTROLLERS.items():
        assert CONTROLLERS[name].design == design
