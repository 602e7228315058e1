"""One `unicycle-mj` command from several source trees, interleaved: CPU and wall, median [range].

    python benchmarks/ab.py --tree before=/tmp/old --tree after=. --repeats 5 -- compare --out c.rrd

Each repeat runs the command once from each tree in turn (``python -m unicycle_mj.cli ARGS``
in a scratch folder, the tree first on PYTHONPATH), so the machine's drift and other work fall
on every tree alike; a tree is a checkout or a ``git archive`` of one (``git archive REV | tar
-x -C DIR``). CPU is the command's and its waited-for children's (user + system). The trees'
bytecode is compiled first, as an install writes it (these machines set
PYTHONDONTWRITEBYTECODE). Each tree's line ends with the ratio of its medians to the first
tree's.
"""

from __future__ import annotations

import argparse
import compileall
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

PACKAGES = ("analytic", "unicycle_mj")


@dataclass(frozen=True)
class Tree:
    """A source tree to run the command from: its label and its folder."""

    name: str
    path: Path


@dataclass(frozen=True)
class Times:
    """One command's seconds of CPU (user + system, with waited-for children) and wall."""

    cpu: float
    wall: float


def parse_tree(text: str) -> Tree:
    name, sep, folder = text.partition("=")
    path = Path(folder).expanduser().resolve()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=FOLDER")
    if not (path / "unicycle_mj" / "cli").is_dir():
        raise argparse.ArgumentTypeError(
            f"{text!r}: {str(path)!r} holds no unicycle_mj/cli/ (a checkout of this project)")
    return Tree(name, path)


def children_cpu() -> float:
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


def run_once(tree: Tree, argv: list[str], cwd: str) -> Times:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = os.pathsep.join([str(tree.path), *filter(None, [env.get("PYTHONPATH")])])
    c0, t0 = children_cpu(), time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "unicycle_mj.cli", *argv], cwd=cwd, env=env,
                         capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, children_cpu() - c0
    if res.returncode != 0:
        tail = " ".join(res.stderr.split())[-300:]
        raise SystemExit(f"ab: {tree.name}: the command exited {res.returncode}: {tail}")
    return Times(cpu, wall)


def summary(values: list[float]) -> str:
    return f"{statistics.median(values):.3f} [{min(values):.3f}-{max(values):.3f}]"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=parse_tree, action="append", required=True,
                    metavar="NAME=FOLDER", help="a source tree to run from (give two or more)")
    ap.add_argument("--repeats", type=int, default=5, help="runs per tree (default 5)")
    ap.add_argument("command", nargs=argparse.REMAINDER,
                    help="the unicycle-mj command after --, e.g. -- compare --out c.rrd")
    a = ap.parse_args(argv)
    command = a.command[1:] if a.command[:1] == ["--"] else a.command
    if len(a.tree) < 2 or len({t.name for t in a.tree}) < len(a.tree):
        ap.error(f"--tree: {len(a.tree)} given ({', '.join(t.name for t in a.tree)}); expected "
                 "two or more, each with its own name")
    if a.repeats < 1:
        ap.error(f"--repeats {a.repeats}: expected a whole number >= 1")
    if not command:
        ap.error("no command: expected the unicycle-mj command after --, e.g. -- compare")
    for tree in a.tree:
        for package in PACKAGES:
            compileall.compile_dir(tree.path / package, quiet=1)
    times: dict[str, list[Times]] = {t.name: [] for t in a.tree}
    with tempfile.TemporaryDirectory() as scratch:
        for _ in range(a.repeats):
            for tree in a.tree:
                times[tree.name].append(run_once(tree, command, scratch))
    first = times[a.tree[0].name]
    for name, runs in times.items():
        cpu, wall = [r.cpu for r in runs], [r.wall for r in runs]
        ratio_cpu = statistics.median(cpu) / statistics.median([r.cpu for r in first])
        ratio_wall = statistics.median(wall) / statistics.median([r.wall for r in first])
        print(f"{name:12s} cpu {summary(cpu)} s  wall {summary(wall)} s  "
              f"(x{ratio_cpu:.2f} cpu, x{ratio_wall:.2f} wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
