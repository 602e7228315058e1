"""One registry type for the four seams: paths, controllers, simulators and studies.

A `Registry` maps a name to an object (a `Path` subclass, a controller class with
``design(speed, params, **parameters)``, a `Simulator`, a `Study`) and keeps, per name, an
`Entry`: the object, a one-line description, its parameter schema (`Param` descriptors read
from a signature or a settings dataclass), the distribution that provided it and whether its
optional extra is installed. The TOML tables, the CLI choices, ``--set KEY=VALUE`` and
``--vary`` are derived from the entries; there is no hand table of names or keys.

Entries come from entry points (``importlib.metadata``), group ``unicycle_mj.<seam>s``; the
built-ins are declared the same way in the project's pyproject.toml, so a package installed
beside the project extends it with no edit here. A registry loads on first use (``--help``
loads only what it lists). A broken plugin (an import error, an object of the wrong type, a
name taken) is one line on stderr naming its distribution and entry point; the rest loads.
`Registry.register` (or item assignment) adds an entry from code.

This module is the layer just above `analytic` (it imports only `analytic`): `PATHS` and
`CONTROLLERS` live here; `unicycle_mj.simulators.SIMULATORS` and
`unicycle_mj.studies.STUDIES` are registries of this type defined beside their entry types.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import sys
import threading
import types
import typing
from collections.abc import Callable, Iterator, MutableMapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

from analytic.errors import InvalidInputError, UnicycleError

if TYPE_CHECKING:
    from analytic.controllers import Controller
    from analytic.paths import Path

PROJECT = "unicycle-mj"
"""The distribution that declares the built-in entries."""

T = TypeVar("T")


class NotInstalledError(UnicycleError):
    """The project's own package metadata is missing or stale: its entry points are unknown."""


# ----------------------------------------------------------------------------- parameters
class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""The `Param.default` of a parameter without a default."""


@dataclass(frozen=True)
class Param:
    """One parameter of an entry: a key of its TOML table and of ``--set``/``--vary``.

    Attributes:
        name: the keyword argument or field name.
        annotation: its type as written (``float``, ``tuple[float, ...]``, ``float | None``,
            ``Sequence[complex]``); ``Any`` where none is declared.
        default: its default value, or `REQUIRED`.
    """

    name: str
    annotation: Any = Any
    default: Any = REQUIRED

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def type_text(self) -> str:
        """The type in words, for messages (``a number``, ``a list of numbers``)."""
        return _type_text(self.annotation)

    def coerce(self, value: Any, where: str) -> Any:
        """``value`` (plain data: a TOML value) converted to the annotation: an int for a float,
        a list for a tuple or sequence, a number or [re, im] pair for a complex; a number
        where a list is expected stands for the default's length of it.

        Raises:
            InvalidInputError: ``where = value`` and the type expected.
        """
        if (
            _is_sequence(self.annotation)
            and _is_scalar(value)
            and isinstance(self.default, Sequence)
            and not isinstance(self.default, str)
            and len(self.default)
        ):
            value = [value] * len(self.default)
        try:
            return _coerce(value, self.annotation)
        except _Mismatch:
            raise InvalidInputError(
                f"{where} = {value!r} is not {self.type_text()}"
            ) from None

    def parse(self, text: str, where: str) -> Any:
        """Command-line ``text`` as plain data of this parameter's type (checked by `coerce`):
        a string as given, a number, ``true``/``false``, or any TOML value (``[-6, -8]``);
        a list may be given without its brackets (``1,2,3``)."""
        text = text.strip()
        try:
            value = _parse_text(text, self.annotation)
        except _Mismatch:
            raise InvalidInputError(f"{where} = {text!r} is not {self.type_text()}") from None
        self.coerce(value, where)
        return value


class _Mismatch(Exception):
    pass


def _is_scalar(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _arms(annotation: Any) -> tuple[Any, ...]:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return typing.get_args(annotation)
    return (annotation,)


def _is_sequence(annotation: Any) -> bool:
    from collections.abc import Sequence as Seq

    return any(
        typing.get_origin(a) in (tuple, list, Seq) or a in (tuple, list) for a in _arms(annotation)
    )


def _coerce(value: Any, annotation: Any) -> Any:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if annotation is Any or isinstance(annotation, str | typing.TypeVar):
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        for arm in args:
            if arm is type(None):
                continue
            try:
                return _coerce(value, arm)
            except _Mismatch:
                pass
        raise _Mismatch
    if origin is typing.Literal:
        if value in args:
            return value
        raise _Mismatch
    if annotation is type(None):
        if value is None:
            return None
        raise _Mismatch
    if annotation is bool:
        if isinstance(value, bool):
            return value
        raise _Mismatch
    if annotation is float:
        if _is_scalar(value):
            return float(value)
        raise _Mismatch
    if annotation is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise _Mismatch
    if annotation is complex:
        if _is_scalar(value):
            return complex(value)
        if isinstance(value, list | tuple) and len(value) == 2 and all(map(_is_scalar, value)):
            return complex(value[0], value[1])
        raise _Mismatch
    if annotation is str:
        if isinstance(value, str):
            return value
        raise _Mismatch
    from collections.abc import Sequence as Seq

    if origin in (tuple, list, Seq) or annotation in (tuple, list):
        if not isinstance(value, list | tuple):
            raise _Mismatch
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise _Mismatch
            return tuple(_coerce(v, a) for v, a in zip(value, args, strict=True))
        item = args[0] if args else Any
        items = [_coerce(v, item) for v in value]
        return items if origin is list or annotation is list else tuple(items)
    if isinstance(annotation, type):
        if isinstance(value, annotation):
            return value
        raise _Mismatch
    return value


def _type_text(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        arms = [_type_text(a) for a in args if a is not type(None)]
        return " or ".join(arms) + (" (or absent)" if type(None) in args else "")
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    from collections.abc import Sequence as Seq

    if origin in (tuple, list, Seq) or annotation in (tuple, list):
        if origin is tuple and args and args[-1] is not Ellipsis:
            return f"a list of {len(args)} {_plural(args[0])}"
        return f"a list of {_plural(args[0] if args else Any)}"
    return {
        float: "a number",
        int: "a whole number",
        bool: "true or false",
        str: "a string",
        complex: "a number or an [re, im] pair",
    }.get(annotation, "a value")


def _plural(annotation: Any) -> str:
    word = _type_text(annotation)
    return {
        "a number": "numbers",
        "a whole number": "whole numbers",
        "a string": "strings",
        "true or false": "booleans",
        "a number or an [re, im] pair": "numbers or [re, im] pairs",
    }.get(word, "values")


def _parse_text(text: str, annotation: Any) -> Any:
    import tomllib  # only when a --set or --vary value is read

    arms = [a for a in _arms(annotation) if a is not type(None)]
    if arms == [str]:
        return text
    if arms in ([float], [complex]) or arms == [int]:
        try:
            return int(text) if arms == [int] else float(text)
        except ValueError:
            pass
    for candidate in (text, f"[{text}]" if _is_sequence(annotation) else None):
        if candidate is None:
            continue
        try:
            return tomllib.loads(f"v = {candidate}")["v"]
        except tomllib.TOMLDecodeError:
            pass
    if str in arms or annotation is Any:
        return text
    if _is_sequence(annotation):  # bare words: a list of strings
        return [t.strip() for t in text.split(",")]
    raise _Mismatch


def plain_value(value: Any) -> bool:
    """Whether ``value`` is of a type a TOML table can hold (or None)."""
    if value is None or isinstance(value, bool | int | float | str | complex):
        return True
    if isinstance(value, list | tuple):
        return all(plain_value(v) for v in value)
    return False


_PLAIN = (bool, int, float, str, complex, type(None))


def representable(annotation: Any) -> bool:
    """Whether a TOML value can stand for ``annotation`` (plain scalars and lists of them);
    a parameter of another type (an object) is for Python callers only."""
    from collections.abc import Sequence as Seq

    origin = typing.get_origin(annotation)
    if annotation is Any or annotation in _PLAIN or annotation in (tuple, list):
        return True
    if origin in (typing.Union, types.UnionType):
        return all(representable(a) for a in typing.get_args(annotation))
    if origin is typing.Literal:
        return True
    if origin in (tuple, list, Seq):
        return all(a is Ellipsis or representable(a) for a in typing.get_args(annotation))
    return False


def _hints(func: Any) -> dict[str, Any]:
    try:
        return typing.get_type_hints(func)
    except Exception:  # an annotation that does not resolve: fall back to the raw one
        return dict(getattr(func, "__annotations__", {}) or {})


def signature_schema(func: Callable[..., Any], skip: int = 0) -> tuple[Param, ...]:
    """The keyword parameters of ``func`` (after its first ``skip`` positional ones) whose
    type a TOML value can hold, with their defaults."""
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return ()
    hints = _hints(typing.cast(Any, func).__init__ if isinstance(func, type) else func)
    out = []
    for i, (name, p) in enumerate(sig.parameters.items()):
        if i < skip or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.POSITIONAL_ONLY):
            continue
        annotation = hints.get(name, Any if p.annotation is p.empty else p.annotation)
        default = REQUIRED if p.default is p.empty else p.default
        if representable(annotation) or (annotation is Any and plain_value(default)):
            out.append(Param(name, annotation, default))
    return tuple(out)


def dataclass_schema(obj: Any) -> tuple[Param, ...]:
    """The fields of a dataclass (class or instance), defaults from the instance if given."""
    if not dataclasses.is_dataclass(obj):
        return ()
    cls = obj if isinstance(obj, type) else type(obj)
    hints = _hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        if not isinstance(obj, type):
            default = getattr(obj, f.name)
        elif f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = REQUIRED
        annotation = hints.get(f.name, Any)
        if representable(annotation):
            out.append(Param(f.name, annotation, default))
    return tuple(out)


def bind(
    schema: Sequence[Param], table: Any, where: str, extra_keys: Sequence[str] = ()
) -> dict[str, Any]:
    """The keyword arguments a TOML table ``where`` gives, every key and value checked against
    ``schema``: an unknown key or a missing required one is one line listing the valid keys.

    ``extra_keys`` are keys of the table that are not parameters (``type``, the tables of a
    spec); they are valid and left out. ``where`` is the table's name ("" for the top level).
    """
    if not isinstance(table, typing.Mapping):
        raise InvalidInputError(f"{where}: {table!r} is invalid; expected a table of keys")
    prefix = f"{where}." if where else ""
    by_name = {p.name: p for p in schema}
    valid = ", ".join([*by_name, *extra_keys]) or "none"
    out = {}
    for key, value in table.items():
        if key in extra_keys:
            continue
        p = by_name.get(key)
        if p is None:
            raise InvalidInputError(f"{prefix}{key}: unknown key; expected one of {valid}")
        out[key] = p.coerce(value, f"{prefix}{key}")
    missing = [p.name for p in schema if p.required and p.name not in out]
    if missing:
        raise InvalidInputError(
            f"{prefix}{missing[0]}: missing; required: "
            + ", ".join(p.name for p in schema if p.required)
        )
    return out


# ----------------------------------------------------------------------------- entries
@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registered object and what is known of it.

    Attributes:
        name: the registry key (CLI choice, TOML ``type`` or table name).
        obj: the object.
        description: one line for ``--help`` and listings.
        distribution: the distribution that declared it (None: registered in code).
        available: whether its optional extra is installed.
        reason: why not, when it is not (``pip install ...``).
    """

    name: str
    obj: T
    description: str
    distribution: str | None = None
    available: bool = True
    reason: str | None = None
    schema_of: Callable[[T], tuple[Param, ...]] = field(default=lambda _obj: (), repr=False,
                                                        compare=False)

    @cached_property
    def schema(self) -> tuple[Param, ...]:
        """Its parameters (read when first asked: a settings default may import an engine)."""
        return tuple(self.schema_of(self.obj))

    def param(self, name: str) -> Param | None:
        return next((p for p in self.schema if p.name == name), None)


@dataclass(frozen=True)
class Kind(Generic[T]):
    """What a registry holds: how to check, describe and read the schema of an object.

    Attributes:
        noun: ``path``, ``controller``... (messages).
        check: an object -> what is wrong with it for this registry (None if nothing).
        describe: an object -> its one-line description.
        schema: an object -> its parameters.
        name_of: the name an object carries itself (a path's ``type_name``, a simulator's
            ``name``), which must equal its entry-point name; None where it carries none.
        unavailable: an object -> why it cannot run here (a module it requires is missing,
            e.g. a simulator's ``requires``), or None; with an entry point's own ``[extra]``
            markers, what makes an entry unavailable.
    """

    noun: str
    check: Callable[[Any], str | None]
    describe: Callable[[T], str]
    schema: Callable[[T], tuple[Param, ...]]
    name_of: Callable[[T], str | None] = lambda _obj: None
    unavailable: Callable[[T], str | None] = lambda _obj: None


def first_line(obj: Any) -> str:
    """The first line of ``obj``'s docstring (empty if none)."""
    doc = inspect.getdoc(obj) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def warn(line: str) -> None:
    """One line on stderr (a broken plugin; the rest keeps working)."""
    print(f"unicycle-mj: warning: {line}", file=sys.stderr, flush=True)


_LOADING = threading.RLock()
"""Held while a registry loads its entry points."""


class Registry(MutableMapping[str, T]):
    """Name -> object for one seam, loaded from entry points of ``group`` on first use.

    A mapping of the objects themselves (``SIMULATORS["mujoco"].simulate(...)``); `entry`
    gives the `Entry` with its schema and provenance. Item assignment and deletion register
    and remove entries from code (tests patch it like a dict).
    """

    def __init__(self, group: str, kind: Kind[T]) -> None:
        self.group = group
        self.kind = kind
        self._entries: dict[str, Entry[T]] | None = None
        self._ready = False
        self._unavailable: dict[str, str] = {}
        self.problems: list[str] = []
        """The broken plugins' lines (also printed on stderr when loaded)."""

    # -- loading ------------------------------------------------------------------------------
    def _loaded(self) -> dict[str, Entry[T]]:
        entries = self._entries
        if entries is not None and self._ready:
            return entries
        # under a lock: a registry first read by several threads at once (a thread pool's
        # tasks) must not hand the others its half-filled table; the loading thread itself,
        # re-entering, sees it as before
        with _LOADING:
            if self._entries is None:
                self._ready = False
                self._entries = {}
                try:
                    self._load()
                finally:
                    self._ready = True
            return self._entries

    def _load(self) -> None:
        eps = list(entry_points_of(self.group))
        if not any(_dist_name(ep) == PROJECT for ep in eps):
            raise NotInstalledError(_not_installed(self.group))
        eps.sort(key=lambda ep: _dist_name(ep) != PROJECT)  # the built-ins first
        assert self._entries is not None
        for ep in eps:
            dist = _dist_name(ep) or "an unnamed distribution"
            where = f"{dist} entry point {self.group}:{ep.name} = {ep.value}"
            reason = _missing_extra(ep)
            try:
                obj = ep.load()
            except Exception as e:  # noqa: BLE001 - any failure of a plugin is reported
                if reason is not None:
                    self._unavailable[ep.name] = reason
                    continue
                self._problem(f"{where} cannot be loaded ({type(e).__name__}: {e}); skipped")
                continue
            problem = self.kind.check(obj)
            own = None if problem else self.kind.name_of(obj)
            if problem is None and own is not None and own != ep.name:
                problem = f"its name is {own!r}, not the entry point's {ep.name!r}"
            if problem is None and ep.name in self._entries:
                other = self._entries[ep.name].distribution
                problem = f"the {self.kind.noun} {ep.name!r} is already registered by {other}"
            if problem is not None:
                self._problem(f"{where}: {problem}; skipped")
                continue
            self._entries[ep.name] = self._entry(ep.name, obj, dist, reason)

    def _problem(self, line: str) -> None:
        self.problems.append(line)
        warn(line)

    def _entry(
        self, name: str, obj: T, distribution: str | None, reason: str | None = None,
        description: str | None = None,
    ) -> Entry[T]:
        if reason is None:
            reason = self.kind.unavailable(obj)
        return Entry(
            name,
            obj,
            description if description is not None else self.kind.describe(obj),
            distribution,
            reason is None,
            reason,
            self.kind.schema,
        )

    # -- registering from code ------------------------------------------------------------------
    def register(self, obj: T, name: str | None = None, description: str | None = None) -> T:
        """Add ``obj`` under ``name`` (default: the name it carries); a name is registered once.

        Raises:
            TypeError: an object of the wrong type for this registry.
            ValueError: a name already registered.
        """
        name = name if name is not None else self.kind.name_of(obj)
        if not name:
            raise ValueError(f"a {self.kind.noun} registered from code needs a name")
        entries = self._loaded()
        if name in entries:
            raise ValueError(f"{self.kind.noun} {name!r} is already registered")
        self[name] = obj
        if description is not None:
            entries[name] = self._entry(name, obj, None, None, description)
        return obj

    def __setitem__(self, name: str, obj: T) -> None:
        problem = self.kind.check(obj)
        if problem is not None:
            raise TypeError(f"{self.kind.noun} {name!r}: {problem}")
        self._loaded()[name] = self._entry(name, obj, None)

    def __delitem__(self, name: str) -> None:
        del self._loaded()[name]

    # -- reading ------------------------------------------------------------------------------
    def __getitem__(self, name: str) -> T:
        return self._loaded()[name].obj

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._loaded()))

    def __len__(self) -> int:
        return len(self._loaded())

    def __repr__(self) -> str:
        return f"Registry({self.group!r}, {list(self)})"

    def entries(self) -> list[Entry[T]]:
        return list(self._loaded().values())

    def available(self) -> list[str]:
        """The names whose optional extra is installed (every other one says why in
        ``entry(name).reason``)."""
        return [e.name for e in self._loaded().values() if e.available]

    def entry(self, name: Any) -> Entry[T]:
        """The entry ``name``.

        Raises:
            InvalidInputError: an unknown name (the message lists the registered ones), or one
                whose optional extra is not installed (the message says what to install).
        """
        entries = self._loaded()
        if isinstance(name, str) and name in entries:
            return entries[name]
        if isinstance(name, str) and name in self._unavailable:
            raise InvalidInputError(
                f"{self.kind.noun} {name!r} is not available: {self._unavailable[name]}"
            )
        raise InvalidInputError(
            f"{self.kind.noun} {name!r} is unknown; expected one of {', '.join(entries)}"
        )

    def lookup(self, name: Any) -> T:
        """The object ``name`` (`entry`'s errors)."""
        return self.entry(name).obj


def _dist_name(ep: Any) -> str | None:
    dist = getattr(ep, "dist", None)
    if dist is None:
        return None
    # each read of dist.metadata parses its METADATA file (email's parser): once per
    # distribution folder, not per entry point and registry
    key = getattr(dist, "_path", None)
    if key is not None and str(key) in _DIST_NAMES:
        return _DIST_NAMES[str(key)]
    name = dist.metadata["Name"] if dist.metadata else getattr(dist, "name", None)
    if key is not None:
        _DIST_NAMES[str(key)] = name
    return name


_DIST_NAMES: dict[str, str | None] = {}


def entry_points_of(group: str) -> list[Any]:
    """The entry points of ``group`` among the distributions on ``sys.path``.

    Every ``importlib.metadata.entry_points`` call reads the entry points of every installed
    distribution (~130 here, ~9 ms); the registries of one command share one read, made anew
    whenever ``sys.path`` differs (a plugin folder put on it)."""
    from importlib.metadata import entry_points

    key = tuple(sys.path)
    if not _ENTRY_POINTS or _ENTRY_POINTS[0][0] != key:
        _ENTRY_POINTS[:] = [(key, entry_points())]
    return list(_ENTRY_POINTS[0][1].select(group=group))


_ENTRY_POINTS: list[tuple[tuple[str, ...], Any]] = []
"""The last read of every entry point (`entry_points_of`), with the sys.path it was read on."""


def _not_installed(group: str) -> str:
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        dist = distribution(PROJECT)
    except PackageNotFoundError:
        return (f"{PROJECT} is not installed (no package metadata, so none of its entry points "
                f"{group}): run pip install -e . in the checkout")
    return (f"the installed metadata of {PROJECT} {dist.version} declares no entry points "
            f"{group} (installed before they existed): run pip install -e . in the checkout")


_REQUIREMENT = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)")


def _missing_extra(ep: Any) -> str | None:
    """Why the optional extras ``ep`` declares (``module:obj [extra]``) are not installed, or
    None when they are (or it declares none)."""
    from importlib.metadata import PackageNotFoundError, distribution

    extras = list(getattr(ep, "extras", None) or ())
    dist = getattr(ep, "dist", None)
    if not extras or dist is None:
        return None
    for extra in extras:
        marker = re.compile(rf"""extra\s*==\s*["']{re.escape(extra)}["']""")
        for req in dist.requires or ():
            if not marker.search(req):
                continue
            m = _REQUIREMENT.match(req)
            if m is None:
                continue
            try:
                distribution(m.group(1))
            except PackageNotFoundError:
                name = _dist_name(ep)
                return (f"it needs {m.group(1)}, the optional extra {extra}: "
                        f"pip install '{name}[{extra}]'")
    return None


# ----------------------------------------------------------------------------- paths, controllers
def _check_path(obj: Any) -> str | None:
    from analytic.paths import Path

    if not (isinstance(obj, type) and issubclass(obj, Path)):
        return f"{obj!r} is not a subclass of analytic.paths.Path"
    if inspect.isabstract(obj):
        return f"{obj.__name__} is abstract (it lacks {', '.join(sorted(obj.__abstractmethods__))})"
    if not isinstance(getattr(obj, "type_name", None), str):
        return f"{obj.__name__} has no type_name"
    return None


def _check_controller(obj: Any) -> str | None:
    if not (isinstance(obj, type) and callable(getattr(obj, "design", None))):
        return f"{obj!r} is not a class with design(speed, params, **parameters)"
    return None


class ControllerClass(Protocol):
    """What the controller registry holds: a class whose ``design(speed, params,
    **parameters)`` builds a `Controller` (no common base class: any class that has one)."""

    design: Callable[..., Controller]


PATHS: Registry[type[Path]] = Registry(
    "unicycle_mj.paths",
    Kind(
        "path type",
        _check_path,
        first_line,
        lambda cls: signature_schema(cls),
        lambda cls: cls.type_name,
    ),
)
"""Path types by their ``type_name`` (the ``type`` of a [path] table and of ``describe()``);
the schema is the constructor's signature."""

CONTROLLERS: Registry[ControllerClass] = Registry(
    "unicycle_mj.controllers",
    Kind("controller", _check_controller, first_line, lambda cls: signature_schema(cls.design, 2)),
)
"""Controller classes by name, each built by ``cls.design(speed, params, **parameters)``; the
schema is ``design``'s keyword parameters after ``speed`` and ``params``."""

