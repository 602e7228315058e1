"""The part timers of the benchmarks' ``*_parts.py`` scripts."""

from __future__ import annotations

import functools
from collections import defaultdict
from collections.abc import Callable
from typing import Any


class PartTimes(defaultdict):
    """Seconds spent per part, summed over calls of the functions `wrap` timed."""

    def __init__(self, clock: Callable[[], float]) -> None:
        super().__init__(float)
        self.clock = clock

    def wrap(self, owner: Any, name: str, part: str) -> None:
        """Time every call of ``owner.name`` into ``part`` (nothing if the code has no such
        function any more)."""
        fn: Callable | None = getattr(owner, name, None)
        if fn is None:
            return
        clock = self.clock

        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            t = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                self[part] += clock() - t

        setattr(owner, name, timed)
