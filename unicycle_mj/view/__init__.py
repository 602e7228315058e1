"""Rerun: sinks, the comparison layout (any number of models), charts, geometry, read-back,
screenshots, one palette; deferred calls and the recorder process of ``compare``. Nothing
below this layer imports it.

The names below are imported lazily, so ``import unicycle_mj.view`` loads neither Rerun nor
MuJoCo until one is used.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "log_comparisons": "unicycle_mj.view.layout",
    "blueprint": "unicycle_mj.view.layout",
    "read_rrd": "unicycle_mj.view.readback",
    "screenshot": "unicycle_mj.view.screenshot",
    "RerunError": "unicycle_mj.view.sinks",
    "file_recording": "unicycle_mj.view.sinks",
    "check_writable": "unicycle_mj.view.sinks",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'unicycle_mj.view' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
