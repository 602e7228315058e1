"""benchmarks/ab.py: one command from several source trees, interleaved."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load_ab():
    spec = importlib.util.spec_from_file_location("benchmarks_ab", ROOT / "benchmarks" / "ab.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("trees, words", [
    (["a=/nonexistent", "b=."], ["'/nonexistent'", "holds no unicycle_mj/cli/"]),
    (["a=."], ["1 given", "two or more"]),
    (["a=.", "a=."], ["2 given", "its own name"]),
    (["noequals", "b=."], ["'noequals'", "NAME=FOLDER"]),
])
def test_bad_trees_are_refused_before_any_run(trees, words, capsys, monkeypatch):
    ab = load_ab()
    monkeypatch.setattr(ab, "run_once", lambda *a: pytest.fail("a command ran"))
    argv = [x for t in trees for x in ("--tree", t.replace("=.", f"={ROOT}"))]
    with pytest.raises(SystemExit) as exc:
        ab.main([*argv, "--", "--version"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err


def test_each_tree_runs_once_a_repeat_in_turn_and_is_summarised(capsys, monkeypatch):
    ab = load_ab()
    order = []
    fake = iter([ab.Times(1.0, 2.0), ab.Times(3.0, 3.0), ab.Times(2.0, 4.0), ab.Times(5.0, 9.0)])

    def run_once(tree, argv, cwd):
        order.append((tree.name, tuple(argv)))
        return next(fake)

    monkeypatch.setattr(ab, "run_once", run_once)
    monkeypatch.setattr(ab.compileall, "compile_dir", lambda *a, **k: True)
    assert ab.main(["--tree", f"a={ROOT}", "--tree", f"b={ROOT}", "--repeats", "2", "--",
                    "compare", "--out", "c.rrd"]) == 0
    assert order == [("a", ("compare", "--out", "c.rrd")), ("b", ("compare", "--out", "c.rrd"))] * 2
    a_line, b_line = capsys.readouterr().out.splitlines()
    # a: cpu 1, 2 -> 1.5 [1-2], wall 2, 4 -> 3; b: cpu 3, 5 -> 4, wall 3, 9 -> 6
    assert re.search(r"cpu 1\.500 \[1\.000-2\.000\] s +wall 3\.000 \[2\.000-4\.000\]", a_line)
    assert "(x1.00 cpu, x1.00 wall)" in a_line
    assert re.search(r"cpu 4\.000 \[3\.000-5\.000\] s +wall 6\.000 \[3\.000-9\.000\]", b_line)
    assert "(x2.67 cpu, x2.00 wall)" in b_line


def test_a_real_command_runs_from_the_tree(tmp_path):
    ab = load_ab()
    t = ab.run_once(ab.Tree("here", ROOT), ["--version"], str(tmp_path))
    assert t.cpu > 0 and t.wall > 0
    with pytest.raises(SystemExit, match="exited 2"):
        ab.run_once(ab.Tree("here", ROOT), ["no-such-command"], str(tmp_path))
