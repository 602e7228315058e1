"""A command's process: its garbage collector while it imports
(`unicycle_mj.lifetime.imports_uncollected`: paused, then everything made frozen, only in a
process the command owns) and the environment it starts with (`process_defaults`)."""

import subprocess
import sys

import pytest

PROBE = """
import gc, json, sys
from unicycle_mj import lifetime
if sys.argv[1] == "own":
    lifetime.own_collector()
with lifetime.imports_uncollected():
    during = gc.isenabled()
    import fractions  # something to import within
print(json.dumps([during, gc.isenabled(), gc.get_freeze_count() > 0]))
"""


def probe(mode: str) -> list[bool]:
    import json

    out = subprocess.run([sys.executable, "-c", PROBE, mode], capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out)


def test_the_console_script_pauses_its_collector_while_it_imports_and_freezes_after():
    assert probe("own") == [False, True, True]


def test_a_library_caller_keeps_its_collector():
    assert probe("library") == [True, True, False]


def test_the_command_line_entry_owns_its_collector():
    """`unicycle_mj.cli.entry` (the console script, ``python -m unicycle_mj``) marks its process
    before the command runs; `main`, which tests and other programs call, does not."""
    code = ("import unicycle_mj.cli as cli; from unicycle_mj import lifetime; "
            "cli.main = lambda: print(lifetime._OWN_COLLECTOR[0]) or 3; cli.entry()")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert (r.returncode, r.stdout.strip()) == (3, "True")
    from unicycle_mj import lifetime
    from unicycle_mj.cli import main

    assert main(["scenarios"]) == 0
    assert lifetime._OWN_COLLECTOR == [False]


@pytest.mark.parametrize("user_gl, gl", [(None, "disable"), ("egl", "egl")])
def test_the_console_script_sets_its_environment_defaults_before_numpy_loads(user_gl, gl):
    """`unicycle_mj.lifetime.PROCESS_DEFAULTS` where the user set nothing, the user's value
    where they did, in place before the command imports numpy (which reads them on load)."""
    import os

    code = ("import os, sys; import unicycle_mj.cli as cli; "
            "cli.main = lambda: print(os.environ['OPENBLAS_NUM_THREADS'], "
            "os.environ['MUJOCO_GL'], 'numpy' in sys.modules) or 3; cli.entry()")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MUJOCO_GL")}
    if user_gl is not None:
        env["MUJOCO_GL"] = user_gl
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert (r.returncode, r.stdout.split()) == (3, ["1", gl, "False"])
