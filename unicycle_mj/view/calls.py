"""Rerun calls written once and made either here or later, in a process that imports only Rerun.

The layout's modules (`unicycle_mj.view.layout`, `geometry`, `reaction`) name Rerun through
`rr` and `rrb`, which stand for ``rerun`` and ``rerun.blueprint``. Outside `recorded`, every
attribute is Rerun's own (Rerun imported on first use), so the layout logs as it reads.
Inside, an attribute or a call is a `Deferred` node instead and a recording stream is a
`Script`, which keeps the calls made on it, in order. Nodes, scripts and what they hold (numpy
arrays, strings, numbers) pickle, so a process that has imported nothing but Rerun makes the
same calls on a real stream (`replay`) and gets the same recording: the recorder process of
``unicycle-mj compare`` (`unicycle_mj.view.recorder`), which imports Rerun (~0.4 s of CPU,
a third of the command's) on the other core while this one computes.

A layout written for both may pass Rerun's objects to Rerun and call their methods, but not
read them (a `Deferred` has no value until it is replayed).
"""

from __future__ import annotations

import contextvars
import importlib
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

MODULES = {"rr": "rerun", "rrb": "rerun.blueprint"}
"""The stand-in names and the modules they stand for."""

_RECORDING = contextvars.ContextVar("unicycle_mj_rerun_recorded", default=False)


class Deferred:
    """A Rerun name, an attribute of a deferred value or a call of one, made by `evaluate`.

    ``base`` None: the module named ``name`` (a key of `MODULES`); ``name`` given: that
    attribute of ``base``; else ``base`` called with ``args`` and ``kwargs``."""

    __slots__ = ("base", "name", "args", "kwargs")

    def __init__(self, base: Deferred | None, name: str | None = None,
                 args: tuple[Any, ...] = (), kwargs: dict[str, Any] | None = None) -> None:
        self.base, self.name, self.args, self.kwargs = base, name, args, kwargs or {}

    def __getattr__(self, name: str) -> Deferred:
        if name.startswith("__"):  # pickle's and copy's probes: not Rerun's names
            raise AttributeError(name)
        return Deferred(self, name)

    def __call__(self, *args: Any, **kwargs: Any) -> Deferred:
        return Deferred(self, None, args, kwargs)

    def __reduce__(self) -> tuple[Any, ...]:
        return Deferred, (self.base, self.name, self.args, self.kwargs)

    def __repr__(self) -> str:
        if self.base is None:
            return str(self.name)
        if self.name is not None:
            return f"{self.base!r}.{self.name}"
        return f"{self.base!r}(...)"


class _Module:
    """`rr` or `rrb`: the real module's attributes, or `Deferred` names inside `recorded`."""

    def __init__(self, key: str) -> None:
        self._key, self._module = key, MODULES[key]
        self._real: ModuleType | None = None
        self._root = Deferred(None, key)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        if _RECORDING.get():
            return Deferred(self._root, name)
        if self._real is None:
            self._real = importlib.import_module(self._module)
        return getattr(self._real, name)


rr: Any = _Module("rr")
rrb: Any = _Module("rrb")


def recording_now() -> bool:
    """Whether this context is inside `recorded` (a cache of Rerun objects keys on it)."""
    return _RECORDING.get()


@contextmanager
def recorded() -> Iterator[None]:
    """Within, in this thread, `rr` and `rrb` make `Deferred` nodes instead of Rerun objects."""
    token = _RECORDING.set(True)
    try:
        yield
    finally:
        _RECORDING.reset(token)


class Script:
    """A recording stream's stand-in: each method call on it (``log``, ``send_columns``...)
    kept as (method, args, kwargs), in order, for `replay`; the calls return nothing."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = []

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)

        def call(*args: Any, **kwargs: Any) -> None:
            self.calls.append((name, args, kwargs))

        return call


def evaluate(value: Any, memo: dict[int, Any] | None = None) -> Any:
    """``value`` with every `Deferred` in it made with the real Rerun (inside lists, tuples
    and dicts); a node met twice (one time column for many series) is made once."""
    memo = {} if memo is None else memo
    if isinstance(value, Deferred):
        key = id(value)
        if key not in memo:
            memo[key] = _make(value, memo)
        return memo[key]
    if type(value) is list:
        return [evaluate(v, memo) for v in value]
    if type(value) is tuple:
        return tuple(evaluate(v, memo) for v in value)
    if type(value) is dict:
        return {k: evaluate(v, memo) for k, v in value.items()}
    return value


def _make(node: Deferred, memo: dict[int, Any]) -> Any:
    if node.base is None:
        return importlib.import_module(MODULES[str(node.name)])
    base = evaluate(node.base, memo)
    if node.name is not None:
        return getattr(base, node.name)
    return base(*evaluate(node.args, memo), **evaluate(node.kwargs, memo))


def replay(script: Script, rec: Any) -> None:
    """Make ``script``'s calls on the real recording stream ``rec``, in order."""
    memo: dict[int, Any] = {}
    for name, args, kwargs in script.calls:
        getattr(rec, name)(*evaluate(args, memo), **evaluate(kwargs, memo))
