"""The studies: one module each, registered in `STUDIES`; the CLI subcommands come from here.

`STUDIES` is a `unicycle_mj.registry.Registry` of entry-point group ``unicycle_mj.studies``:
each entry is a `Study` (the built-ins below are declared in pyproject.toml by their names), so
a package installed beside the project adds a subcommand with one entry-point line.

A study module defines ``run(**options) -> Result`` where the result is a dataclass with
``as_dict()`` (the JSON) and ``text()`` (the table printed), and, if it draws a chart,
``log(result, recording)``; if it checks its inputs beyond the parser, ``check(**options)``
(raising `InvalidInputError`), which the CLI calls before any work. Studies never import studies: what several share lives in the
layers below (analytic, sim, the comparison layer, view).

The registry names each module without importing it, so ``unicycle-mj --help`` loads none.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

from unicycle_mj.registry import Kind, Param, Registry


@dataclass(frozen=True)
class Option:
    """One command-line option of a study: ``flag`` and argparse keyword arguments."""

    flag: str
    kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def dest(self) -> str:
        """The keyword argument of ``run`` it gives (argparse's ``dest``)."""
        return self.kwargs.get("dest", self.flag.lstrip("-").replace("-", "_"))


QUICK = Option("--quick", {"action": "store_true", "help": "a small version (seconds)"})


@dataclass(frozen=True)
class Study:
    """A registered study.

    Attributes:
        name: the subcommand.
        help: one line for ``--help``.
        module: the module with ``run`` (and ``log`` if it draws a chart).
        options: its command-line options (their ``dest`` are ``run``'s keyword arguments).
        default_out: the Rerun recording it writes by default, or None if it draws none.
        scenarios: it takes the maneuver flags (--scenario, --preset, the scenario flags, --dt,
            --friction); ``run`` then gets ``maneuvers``, a list of `Maneuver` (the presets
            when none is given).
        requires: the modules of an optional extra it needs (drake-fidelity: ``pydrake``);
            where one is missing `unicycle_mj.check_study` and the contract tests skip it.
        quick_options: ``run``'s options of its quick version, what `unicycle_mj.check_study`
            runs (None: ``quick=True`` where it takes --quick, else its defaults).
        models: with ``scenarios``, it takes --models too (the maneuvers' models).
        figure: it draws a publication figure (``--figure FILE``: the module's
            ``figure(result, path)``; the ``figure`` extra).
    """

    name: str
    help: str
    module: str
    options: tuple[Option, ...] = ()
    default_out: str | None = None
    scenarios: bool = False
    requires: tuple[str, ...] = ()
    quick_options: dict[str, Any] | None = None
    models: bool = False
    figure: bool = False

    def load(self) -> ModuleType:
        return importlib.import_module(self.module)

    def unavailable(self) -> str | None:
        """Why this study cannot run here (a module of ``requires`` is missing), else None."""
        from unicycle_mj.simulators import missing_requirement

        return missing_requirement(f"study {self.name!r}", self.requires)


AUDIT = Study(
    "audit",
    "printed equations against the derivation and MuJoCo",
    "unicycle_mj.studies.audit",
)

STABILITY = Study(
    "stability",
    "critical speed of uncontrolled straight rolling",
    "unicycle_mj.studies.stability",
    (
        Option(
            "--no-mujoco",
            {
                "dest": "mujoco",
                "action": "store_false",
                "help": "skip the MuJoCo runs (analytic eigenvalues only)",
            },
        ),
    ),
    "unicycle-stability.rrd",
    quick_options={"mujoco": False},
)

CONVERGENCE = Study(
    "convergence",
    "MuJoCo-analytic deviation as dt and solref shrink",
    "unicycle_mj.studies.convergence",
    (QUICK,),
    "unicycle-convergence.rrd",
)

CROSSVAL = Study(
    "crossval",
    "free rolling, steady turning, energy, off-preset loops, locked slider: "
    "analytic against MuJoCo (and Drake where installed)",
    "unicycle_mj.studies.crossval",
    (QUICK,),
)

FIDELITY = Study(
    "fidelity",
    "MuJoCo settings against the ideal rolling model",
    "unicycle_mj.studies.fidelity",
    (QUICK,),
)

FRICTION = Study(
    "friction",
    "the ground reaction the rolling needs (mu_required), MuJoCo's contact force, and "
    "the friction coefficient below which MuJoCo slips",
    "unicycle_mj.studies.friction",
    (
        QUICK,
        Option(
            "--slip-threshold",
            {
                "type": float,
                "metavar": "V",
                "help": "slip speed [m/s] that counts as slipping (default 1e-3)",
            },
        ),
        Option(
            "--drake",
            {
                "action": "store_true",
                "help": "also Drake's contact force and slip onset (the optional extra; "
                "several Drake runs per maneuver)",
            },
        ),
    ),
    "unicycle-friction.rrd",
    scenarios=True,
)

DRAKE_FIDELITY = Study(
    "drake-fidelity",
    "Drake settings against the ideal rolling model (the optional extra drake)",
    "unicycle_mj.studies.drake_fidelity",
    (
        QUICK,
        Option(
            "--agreement",
            {
                "action": "store_true",
                "help": "instead: the defaults' agreement with the analytic model "
                "(presets, growth rate, circle, energy; minutes)",
            },
        ),
    ),
    requires=("pydrake",),
)


ROBUSTNESS = Study(
    "robustness",
    "margins of the fixed law (delay, speed, masses, radius, held period): exact from the "
    "linear model, located by runs on every model; stability charts",
    "unicycle_mj.studies.robustness",
    (
        QUICK,
        Option("--jobs", {"type": int, "metavar": "N",
                          "help": "worker processes of the runs (default 2)"}),
    ),
    "unicycle-robustness.rrd",
    scenarios=True,
    # the contract's quick run: one preset on the analytic model alone (MuJoCo's runs cost
    # ~50 s a preset); paper-slow, the cheaper (~4.7 s against paper-fast's ~7.0 s: its delay
    # probes, flown by the Python loop, are fewer), and the run tests/test_robustness.py reads
    quick_options={"quick": True, "jobs": 1, "models": ("analytic",), "presets": ("paper-slow",)},
    models=True,
    figure=True,
)


def _check(obj: Any) -> str | None:
    return None if isinstance(obj, Study) else f"{obj!r} is not a unicycle_mj.studies.Study"


def options_schema(study: Study) -> tuple[Param, ...]:
    """A study's options as parameters: ``run``'s keyword arguments, typed by argparse's
    ``type`` (a switch is a bool)."""
    out = []
    for o in study.options:
        kw = o.kwargs
        action = kw.get("action")
        annotation = bool if action in ("store_true", "store_false") else kw.get("type", str)
        default = kw.get("default", action == "store_false" if action else None)
        out.append(Param(o.dest, annotation, default))
    return tuple(out)


STUDIES: Registry[Study] = Registry(
    "unicycle_mj.studies",
    Kind("study", _check, lambda s: s.help, options_schema, lambda s: s.name,
         lambda s: s.unavailable()),
)
"""Every study by its subcommand (entry points of group ``unicycle_mj.studies``)."""
