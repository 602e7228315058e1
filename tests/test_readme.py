"""The README's Python example runs exactly as written (own path, own controller, a Rerun file)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

from unicycle_mj.view.readback import read_rrd

README = Path(__file__).parent.parent / "README.md"


def api_example() -> str:
    text = README.read_text()
    marker = text.index("<!-- api-example")
    return re.search(r"```python\n(.*?)```", text[marker:], re.S).group(1)


def test_api_example_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(api_example(), "README.md", "exec"), scope)
    comparison, controller = scope["comparison"], scope["controller"]
    assert all(tr.status.ok for tr in comparison.runs.values())
    # each model flew its own copy of the user's object; the object itself is untouched
    assert controller.calls == 0 and comparison.controller is controller
    printed = float(capsys.readouterr().out.split()[0])
    assert 0 < printed < 1e-3
    data = read_rrd(tmp_path / "my-bend.rrd")
    assert "/my-bend/mujoco/lateral_error" in data and "/my-bend/analytic/lateral_error" in data


def test_results_table_is_what_the_code_computes_now():
    """The README's results table is exactly `tools/results_table.py`'s: the deviations of
    today's code beside today's targets, with their verdicts."""
    spec = importlib.util.spec_from_file_location("results_table", README.parent / "tools" /
                                                  "results_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    markdown = module.markdown

    text = README.read_text()
    start = text.index("<!-- results-table")
    table = text[text.index("\n", start) + 1 : text.index("<!-- end results-table -->")]
    assert table == markdown()
    assert "**FAIL**" not in table and table.count("| pass |") == 18
    start = text.index("<!-- margins-table")
    margins = text[text.index("\n", start) + 1 : text.index("<!-- end margins-table -->")]
    assert margins == module.margins_markdown()


def test_what_make_compare_prints_is_what_it_prints(tmp_path, monkeypatch, capsys):
    """The README's excerpt of `unicycle-mj compare` is lines of its real output."""
    from unicycle_mj.cli import main

    text = README.read_text()
    section = text[text.index("## What `make compare` prints") :]
    excerpt = re.search(r"```text\n(.*?)```", section, re.S).group(1).splitlines()
    monkeypatch.chdir(tmp_path)
    assert main(["compare", "--out", ""]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert len(excerpt) >= 3 and all(line in printed for line in excerpt), (excerpt, printed[:4])
    # and its default output file is the one the README names
    assert "**`unicycle-compare.rrd`**" in text
    from unicycle_mj.cli.parser import build_parser

    compare = build_parser()._subparsers._group_actions[0].choices["compare"]
    assert compare.get_default("out") == "unicycle-compare.rrd"


def test_links_resolve_and_it_stays_short():
    """A newcomer's README: every relative link names a file of the checkout; 150-200 lines."""
    text = README.read_text()
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert links and all(
        (README.parent / link).exists() for link in links if "://" not in link
    ), [link for link in links if not (README.parent / link).exists()]
    assert 150 <= text.count("\n") <= 200


def test_performance_table_keys_and_targets_are_the_benchmarks():
    """Each row of the README's performance table is a key of `benchmarks/run.py` with the
    target that script judges it by (its measured column is a run's, not checked here)."""
    spec = importlib.util.spec_from_file_location(
        "benchmarks_run", README.parent / "benchmarks" / "run.py")
    assert spec is not None and spec.loader is not None
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    text = README.read_text()
    block = text[text.index("<!-- performance-table"):text.index("<!-- end performance-table")]
    rows = re.findall(r"^\| `(\w+)` \|[^|]*\| (<=|>=) ([\d.]+) \|", block, re.M)
    assert len(rows) >= 4
    for key, op, bound in rows:
        assert run.TARGETS[key] == (op, float(bound)), key
    assert run.meets("compare_vs_physics", 2.5) and not run.meets("compare_vs_physics", 2.51)
    assert run.meets("suite_cpu_s", 240.0) and not run.meets("sweep_threads_speedup", 1.79)
