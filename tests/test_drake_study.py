"""The Drake fidelity study as a CLI study: its quick form's JSON, and one clear line without
pydrake."""

import importlib.util
import json

import pytest

from unicycle_mj.cli import main
from unicycle_mj.studies import STUDIES


def test_registered_with_quick():
    study = STUDIES["drake-fidelity"]
    assert "--quick" in [o.flag for o in study.options]
    assert study.load().run.__module__ == "unicycle_mj.studies.drake_fidelity"


@pytest.mark.needs("drake")
def test_quick_cli_json(capsys, monkeypatch, quick_study):
    """The command's JSON of the quick study; the study's rows are the session's quick run
    (`quick_study`, which the contract and test_drake check), the command calling for that run."""
    from unicycle_mj.drake import fidelity

    session = quick_study("drake-fidelity").study

    def the_session_s(quick: bool = False, progress: object = None) -> object:
        assert quick is True  # what --quick asks for, as check_study ran it
        return session

    monkeypatch.setattr(fidelity, "fidelity_study", the_session_s)
    assert main(["drake-fidelity", "--quick", "--quiet", "--json", "-"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["study"] == "drake-fidelity" and rep["quick"] is True
    labels = [r["label"] for r in rep["rows"]]
    assert labels == ["defaults", "sap, dt 0.001", "0.001"]
    d = rep["rows"][0]
    assert d["failures"] == [] and d["settings"]["time_step"] == 0.00025
    # the defaults' paper-slow lane change (to 4 s) within the 0.1 mm / 0.1 mrad target
    assert d["lane_change"]["lateral"] < 1e-4 and d["lane_change"]["heading"] < 1e-4
    # every wall time sits under timing, so the rest of the JSON repeats from run to run
    assert "runtime_s" not in rep and set(rep["timing"]) == {"/runtime_s"}
    assert set(rep["timing"]["/runtime_s"]) == {"runtime_s", "rows_s"}


def test_without_pydrake_one_line_exit_2(monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "pydrake" else real(name, *a)
    )
    assert main(["drake-fidelity", "--quick", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pydrake" in err[0] and "unicycle-mj[drake]" in err[0]
