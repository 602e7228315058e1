"""The documentation site builds with --strict (any warning fails), and its generated reference
pages hold what the code says: the API page of `run_models` with its docstring, every command's
help, every path type's keys, the README's example."""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [pytest.mark.needs("docs"), pytest.mark.slow]


def text_of(page: Path) -> str:
    """A page's visible text, tags stripped, whitespace collapsed."""
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", page.read_text())).split())


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    res = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
         "--site-dir", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    assert res.returncode == 0, res.stderr[-3000:]
    return out


def test_the_api_page_of_run_models_has_its_docstring(site):
    from unicycle_mj.comparison import run_models

    page = site / "reference" / "api" / "unicycle_mj.comparison" / "index.html"
    raw = page.read_text()
    assert 'id="unicycle_mj.comparison.run_models"' in raw
    text = text_of(page)
    doc = " ".join(run_models.__doc__.split("\n\n")[1].split()).replace("``", "").replace("`", "")
    squash = re.compile(r"\s+")
    # the docstring's paragraph after the summary, as rendered (tags put spaces around code)
    assert squash.sub("", doc) in squash.sub("", text)
    assert "Fly scenario on each of models with the same controller and compare." in text


def test_the_cli_page_is_every_command_s_help(site):
    from unicycle_mj.cli.parser import build_parser

    ap = build_parser()
    (sub,) = [a for a in ap._actions if a.__class__.__name__ == "_SubParsersAction"]
    text = text_of(site / "reference" / "cli" / "index.html")
    for name, p in sub.choices.items():
        assert f"unicycle-mj {name}" in text
        for action in p._actions:
            for flag in action.option_strings:
                assert flag in text, (name, flag)


def test_the_toml_page_lists_every_path_type_and_its_keys(site):
    from unicycle_mj.registry import PATHS

    text = text_of(site / "reference" / "toml" / "index.html")
    for entry in PATHS.entries():
        assert f'type = "{entry.name}"' in text
        assert all(p.name in text for p in entry.schema)


def test_the_home_page_is_the_readme_and_python_page_has_its_example(site):
    home = text_of(site / "index.html")
    assert "Two commands" in home and "make compare" in home
    assert 'src="images/compare.png"' in (site / "index.html").read_text()
    assert (site / "images" / "compare.png").is_file()
    assert "class Counted" in text_of(site / "python" / "index.html")
