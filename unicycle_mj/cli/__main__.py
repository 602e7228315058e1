"""``python -m unicycle_mj.cli``: the same as the ``unicycle-mj`` command (`entry`: its exit
without the interpreter's teardown too)."""

from unicycle_mj.cli import entry

entry()
