"""The compiled MuJoCo loop: the steps between two output samples in C, called through ctypes.

Python stays in charge at the sample level (recording arrays, checks, failure reports); the C
code in ``_loop.c`` runs the steps in between with the same arithmetic as the Python loop: the
state map (`unicycle_mj.sim.state.read_state`), the contact point P' (12), its projection on the
path (Newton from an extrapolated s over a table of the path's pieces; the global search is a
call back into `Path.locate_scalar`), the linear law u = -K y (23) and ``mj_step``. In
continuous mode the law is evaluated at every stage of RK4 (MuJoCo calls ``mjcb_control`` in
each ``mj_forwardSkip``); in held mode every ``hold_steps`` steps.

The C code also flags a recorded sample that needs the caller's check (not finite, off the
path frame, fallen, MuJoCo warned), so that Python builds a report only there, and reads the
contact force of each sample in the first step from it: mj_step split after its mj_forward
(`split_step`, the calls of `unicycle_mj.sim.simulate.split_step` and the float operations of
`unicycle_mj.sim.contact.ContactReader.reaction`, the same bits), with one mj_forward at the
last sample (`CompiledLoop.finish`).

Why C through ctypes: one small source file, no new dependency (a C compiler, which every
platform that builds MuJoCo's Python wheels has); numba reached about the same speed but costs
~0.25 s per process start and 64 MB of dependencies. The law in C costs ~0.15 us per evaluation
(perf: 1.65 Newton iterations and 0.8 Fresnel calls per evaluation on paper-fast), ~3 % of a
continuous run; most of what separates a run from MuJoCo's raw step rate (both with MuJoCo's
profiling timers off, as every run steps: `unicycle_mj.sim.simulate.mujoco_timer_off`) is
MuJoCo's own work on the controlled trajectory: the same forces applied open loop
(``mj_step`` with ctrl set per sample, ``benchmarks/run.py``'s ``open_loop_vs_raw``) reach only
~0.9 of that rate. The contact force costs no forward computation of its own: it is read
after the mj_forward that the first step from each sample starts with.

The library is built at first use into a cache directory (``$UNICYCLE_MJ_CACHE``, else
``$XDG_CACHE_HOME/unicycle-mj`` or ``~/.cache/unicycle-mj``) against the headers and the
libmujoco of the installed mujoco package, keyed by the source, the mujoco version and the
compiler; ``python -m unicycle_mj.sim.compiled`` builds it ahead. Where it cannot be built (no
compiler, another platform) or cannot serve a run (a controller without linear gains, a path
that is not a table of pieces), `compiled_loop` returns None and the caller runs the Python
loop; the first reason the build failed is said once on stderr.

The Fresnel integrals come from scipy itself (``scipy.special.cython_special``'s C function,
the one behind ``scipy.special.fresnel``), so both loops evaluate the same path.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path as FilePath
from typing import Any

import mujoco
import numpy as np

from analytic import native
from analytic.compiled import gains_of as gains_of  # the same K for both loops

UCM_VERSION = 8
CONTINUOUS, HELD = 0, 1
PATH_PIECES, PATH_STRAIGHT, PATH_CIRCLE = 0, 1, 2
OK, WARNING, CALLBACK_ERROR, FLAGGED = 0, 1, 2, 3
N_ROW = 16  # State (10), PathState (3), u, x_P', y_P'
RUN_AHEAD = 256
"""Samples `CompiledLoop.advance` steps in one call into C at most (fewer where a sample needs
a report): a run takes the GIL back once per stretch, and a live viewer still sees the run
arrive a few seconds of simulated time at a time."""
PIECE_FIELDS = 16
N_GAUSS = 24
SPLIT_INTEGRATORS = (
    mujoco.mjtIntegrator.mjINT_EULER,
    mujoco.mjtIntegrator.mjINT_RK4,
    mujoco.mjtIntegrator.mjINT_IMPLICIT,
    mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
)
"""The integrators whose mj_step the loops run split after its mj_forward (all of
`unicycle_mj.sim.model.INTEGRATORS`)."""
_FRESNEL_SIGNATURE = b"void (double, double *, double *)"


CompiledLoopUnavailable = native.CompiledLoopUnavailable



# ----------------------------------------------------------------------------- the path table
@dataclass(frozen=True)
class PathTable:
    """A path as the C code sees it: a kind, a few parameters, and a table of pieces.

    Straight lines and circles keep their closed forms; a path made of `Clothoid` pieces
    (its `PieceTable`, `Path.piece_table`) is a table with one row per piece: s0, x0, y0, psi0, k0, c, the
    Fresnel form's sg, a, shift, factor (real, imaginary), S0, C0, and for a piece integrated by
    quadrature the number of its nodes, the first one's row in ``nodes`` and their spacing.
    """

    kind: int
    params: tuple[float, ...]
    pieces: np.ndarray
    starts: np.ndarray
    nodes: np.ndarray


def path_table(path: Any) -> PathTable | None:
    """The `PathTable` of ``path``, or None if the C code does not know how to evaluate it."""
    from analytic.paths import Circle, Clothoid, Path, PiecewisePath, StraightLine

    empty, one = np.zeros((1, PIECE_FIELDS)), np.zeros(1)
    no_nodes = np.zeros((1, 2))
    if type(path) is StraightLine:
        return PathTable(PATH_STRAIGHT, (*path.origin, path.psi0), empty, one, no_nodes)
    if type(path) is Circle:
        params = (path.radius, path.psi0, *path.centre, path.total_length)
        return PathTable(PATH_CIRCLE, params, empty, one, no_nodes)
    cls = type(path)
    # the C code repeats these two: a path that changes either is evaluated in Python
    if not (isinstance(path, PiecewisePath) and cls.frame_scalar is PiecewisePath.frame_scalar
            and cls.locate_scalar is Path.locate_scalar):
        return None
    starts, pieces = path.piece_table()
    if not pieces or len(starts) != len(pieces) or not all(type(p) is Clothoid for p in pieces):
        return None
    rows: list[list[float]] = []
    nodes: list[Any] = []
    for p in pieces:
        row = [p.s0, p.x0, p.y0, p.psi0, p.k0, p.c] + [0.0] * (PIECE_FIELDS - 6)
        if p.c != 0.0:
            row[6:13] = [p.sg, p.a, p.shift, p.factor_re, p.factor_im, p.S0, p.C0]
        if p.quadrature_step is not None:
            row[13:16] = [len(p.node_xy), len(nodes), p.quadrature_step]
            nodes.extend(p.node_xy)
        rows.append(row)
    return PathTable(
        PATH_PIECES,
        (),
        np.ascontiguousarray(rows, dtype=float),
        np.ascontiguousarray(starts, dtype=float),
        np.ascontiguousarray(nodes or [(0.0, 0.0)], dtype=float),
    )


# ----------------------------------------------------------------------------- the library
_FRESNEL = ctypes.CFUNCTYPE(
    None, ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)
)
_GLOBAL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double, ctypes.c_double,
                           ctypes.POINTER(ctypes.c_double))
_P = ctypes.POINTER(ctypes.c_double)


class _Ctx(ctypes.Structure):
    """Mirror of ucm_ctx in _loop.c (its size is checked against the library's)."""

    _fields_ = [
        ("m", ctypes.c_void_p),
        ("d", ctypes.c_void_p),
        ("mode", ctypes.c_int),
        ("hold_steps", ctypes.c_int),
        ("actuator", ctypes.c_int),
        ("path_kind", ctypes.c_int),
        ("n_pieces", ctypes.c_int),
        ("n_rows", ctypes.c_int),
        ("radius", ctypes.c_double),
        ("gains", ctypes.c_double * 6),
        ("path", ctypes.c_double * 6),
        ("pieces", _P),
        ("starts", _P),
        ("nodes", _P),
        ("gauss", ctypes.c_double * (2 * N_GAUSS)),
        ("fresnel", ctypes.c_void_p),
        ("global_project", _GLOBAL),
        ("rec", _P),
        ("rec_qpos", _P),
        ("rec_qvel", _P),
        ("rec_margin", _P),
        ("tilt_limit", ctypes.c_double),
        ("frame_margin", ctypes.c_double),
        ("slider_limit", ctypes.c_double),
        ("rec_reaction", _P),
        ("contact_ids", ctypes.c_int * 3),
        ("row", ctypes.c_int),
        ("have_x", ctypes.c_int),
        ("have_hint", ctypes.c_int),
        ("cached", ctypes.c_int),
        ("error", ctypes.c_int),
        ("n_reactions", ctypes.c_int),
        ("step", ctypes.c_longlong),
        ("x", ctypes.c_double * 10),
        ("q", ctypes.c_double * 3),
        ("u", ctypes.c_double),
        ("kappa", ctypes.c_double),
        ("xp", ctypes.c_double),
        ("yp", ctypes.c_double),
        ("t1", ctypes.c_double),
        ("s1", ctypes.c_double),
        ("t0", ctypes.c_double),
        ("s0", ctypes.c_double),
        ("pre_qpos", ctypes.c_double * 8),
        ("pre_qvel", ctypes.c_double * 7),
        ("pre_time", ctypes.c_double),
    ]


@dataclass
class _Library(native.Library):
    what: str = "MuJoCo loop"
    fresnel: int = 0
    control: int = 0  # ucm_control, the mjcb_control every run of the process shares
    quiet: int = 0  # ucm_quiet, the mju_user_warning while runs step


_LIB = _Library()


def source_path() -> FilePath:
    """The C source shipped with the package."""
    return FilePath(str(resources.files("unicycle_mj.sim").joinpath("_loop.c")))


def mujoco_library() -> FilePath:
    """The libmujoco shared library of the installed mujoco package (the one its bindings use)."""
    folder = FilePath(mujoco.__file__).parent
    names = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    if not names:
        raise OSError(f"no libmujoco shared library in {folder}")
    return names[0]


def library_path() -> FilePath:
    """The cached library's file name for this source, mujoco and compiler (not built)."""
    return native.library_path(
        "_loop",
        source_path().read_bytes(),
        (str(UCM_VERSION), mujoco.__version__, str(mujoco_library())),
        native.CFLAGS,
    )


def build(force: bool = False) -> FilePath:
    """Compile _loop.c into the cache (atomically: `analytic.native.build`)."""
    mj = mujoco_library()
    include = FilePath(mujoco.__file__).parent / "include"
    return native.build(
        library_path(),
        source_path(),
        native.CFLAGS,
        before=(f"-I{include}",),
        after=(str(mj), f"-Wl,-rpath,{mj.parent}", "-lm"),
        force=force,
    )


def _fresnel_pointer() -> int:
    """The address of scipy's real Fresnel function, void fresnel(x, *S, *C)."""
    from analytic.light_import import submodule

    cs = submodule("scipy.special", "cython_special")

    for name, capsule in cs.__pyx_capi__.items():
        if name.endswith("fresnel") and not name.startswith("mod"):
            get_name = ctypes.pythonapi.PyCapsule_GetName
            get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
            if get_name(capsule) == _FRESNEL_SIGNATURE:
                get = ctypes.pythonapi.PyCapsule_GetPointer
                get.restype, get.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
                return int(get(capsule, _FRESNEL_SIGNATURE))
    raise OSError("scipy.special.cython_special has no real fresnel(double, *, *)")


def _open() -> ctypes.CDLL:
    lib = ctypes.CDLL(str(build()))
    if lib.ucm_version() != UCM_VERSION:
        raise OSError(f"library version {lib.ucm_version()}, expected {UCM_VERSION}")
    if lib.ucm_sizeof_ctx() != ctypes.sizeof(_Ctx):
        raise OSError("ucm_ctx layout differs from compiled.py's mirror")
    if lib.ucm_piece_fields() != PIECE_FIELDS:
        raise OSError("piece table layout differs from compiled.py's")
    lib.ucm_advance.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.ucm_advance.restype = ctypes.c_int
    lib.ucm_advance_rows.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int,
                                     ctypes.POINTER(ctypes.c_int)]
    lib.ucm_advance_rows.restype = ctypes.c_int
    lib.ucm_frame.argtypes = [ctypes.c_void_p, ctypes.c_double, _P]
    lib.ucm_frame.restype = None
    lib.ucm_locate.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                               ctypes.c_int, ctypes.c_double, _P]
    lib.ucm_locate.restype = ctypes.c_int
    lib.ucm_observe.argtypes = [ctypes.c_void_p, ctypes.c_double, _P]
    lib.ucm_observe.restype = ctypes.c_int
    lib.ucm_finish.argtypes = [ctypes.c_void_p]
    lib.ucm_finish.restype = None
    lib.ucm_split_step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                                   ctypes.c_int, ctypes.c_int, _P]
    lib.ucm_split_step.restype = None
    _LIB.fresnel = _fresnel_pointer()
    _LIB.control = ctypes.cast(lib.ucm_control, ctypes.c_void_p).value or 0
    _LIB.quiet = ctypes.cast(lib.ucm_quiet, ctypes.c_void_p).value or 0
    return lib


def load() -> ctypes.CDLL | None:
    """The compiled library, built on first use; None if it cannot be (`unavailable` says why)."""
    return _LIB.load(_open)


def unavailable() -> str:
    """Why the compiled loop cannot be built or loaded ('' if it can, or was not tried)."""
    return _LIB.reason


def available() -> bool:
    """True if the compiled loop can run (building it if needed)."""
    return load() is not None


def callbacks() -> tuple[int, int] | None:
    """The addresses of the library's (mjcb_control, mju_user_warning) if it is loaded, else
    None (not loaded here: nothing built or opened).

    The C loop is re-entrant (runs in several threads at once, each on its own MjData) and writes
    no MuJoCo callback: its caller holds mjcb_control at the first while any run steps (it
    serves the run of its own thread, continuous mode, on that run's MjData only, and does
    nothing for any other mj_step) and the warning handler at the second (the warnings counted
    in MjData.warning, reported with the trajectory): `unicycle_mj.sim.simulate` does.
    """
    return None if _LIB.lib is None else (_LIB.control, _LIB.quiet)


def warn_unavailable() -> None:
    """Say once per process, on stderr, that the Python loop runs instead, and why."""
    _LIB.warn_unavailable()


# ----------------------------------------------------------------------------- one run
def _new_ctx(
    table: PathTable, global_project: Callable[[float, float], tuple[float, float, float]]
) -> tuple[_Ctx, Any, list[BaseException | None]]:
    """A context holding the path (table, Fresnel, global search); errors land in the list."""
    errors: list[BaseException | None] = [None]

    def _global(px: float, py: float, out: Any) -> int:
        try:
            s, eps, psi_des = global_project(px, py)
            out[0], out[1], out[2] = s, eps, psi_des
            return 0
        except BaseException as e:  # re-raised by the caller: ctypes would only print it
            errors[0] = e
            return 1

    callback = _GLOBAL(_global)
    c = _Ctx()
    c.path_kind, c.n_pieces = table.kind, len(table.starts)
    c.path[: len(table.params)] = table.params
    c.pieces = table.pieces.ctypes.data_as(_P)
    c.starts = table.starts.ctypes.data_as(_P)
    c.nodes = table.nodes.ctypes.data_as(_P)
    from analytic.paths import GAUSS_UNIT

    c.gauss[:] = [v for pair in GAUSS_UNIT for v in pair]
    c.fresnel = _LIB.fresnel
    c.global_project = callback
    return c, callback, errors


def _raise(errors: list[BaseException | None], what: str) -> None:
    err, errors[0] = errors[0], None
    raise err if err is not None else RuntimeError(what)


class CompiledPath:
    """The C code's path evaluation alone (`Path.frame_scalar`, `Path.locate_scalar`)."""

    def __init__(self, path: Any) -> None:
        lib, table = load(), path_table(path)
        if lib is None or table is None:
            raise OSError(_LIB.reason or f"no path table for {type(path).__name__}")
        self._lib, self._table = lib, table
        self._ctx, self._callback, self._errors = _new_ctx(
            table, lambda x, y: path.locate_scalar(x, y, None)
        )
        self._ptr = ctypes.addressof(self._ctx)

    def frame(self, s: float) -> tuple[float, float, float, float]:
        """(x, y, psi_des, kappa) at s."""
        out = (ctypes.c_double * 4)()
        self._lib.ucm_frame(self._ptr, s, out)
        return out[0], out[1], out[2], out[3]

    def locate(self, px: float, py: float, hint: float | None) -> tuple[float, float, float]:
        """(s, eps, psi_des(s)) of the closest point, Newton from ``hint`` (None: global)."""
        out = (ctypes.c_double * 4)()
        if self._lib.ucm_locate(self._ptr, px, py, hint is not None, hint or 0.0, out):
            _raise(self._errors, "the global projection failed")
        return out[0], out[1], out[2]


class CompiledObserver:
    """The Python loop's path from MuJoCo's state to the controller's floats, in C: the
    compiled loop's evaluation without its law (`unicycle_mj.sim.state.state_from_lists`, P'
    (12), the projection from the extrapolated hint, theta), one ctypes call instead of ~10 us
    of Python per evaluation; the same operations, so the same floats (tests/test_compiled.py).
    `observe` (t) reads ``data``'s state: x (10), (s, eps, theta), x_P', y_P', kappa(s).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, table: PathTable,
                 global_project: Callable[[float, float], tuple[float, float, float]],
                 radius: float) -> None:
        lib = load()
        if lib is None:
            raise OSError(_LIB.reason)
        if model.nq != 8 or model.nv != 7:
            raise ValueError("the compiled observation needs the unicycle's layout (nq 8, nv 7)")
        c, self._callback, self._errors = _new_ctx(table, global_project)
        self._keep = (model, data, table)  # alive while C holds them
        c.m, c.d, c.radius = model._address, data._address, radius
        self.ctx = c
        self._ptr = ctypes.addressof(c)
        self._out = (ctypes.c_double * 16)()  # x (10), q (3), x_P', y_P', kappa
        self._observe = lib.ucm_observe

    def observe(self, t: float) -> list[float]:
        """The floats at ``data``'s state and time t [s] (module doc of the class).

        Raises whatever the global projection (Python) raised.
        """
        if self._observe(self._ptr, t, self._out):
            _raise(self._errors, "the compiled observation failed")
        return self._out[:]

    def split_step(self, reaction: np.ndarray, row: int) -> None:
        """`split_step` of ``data`` with the contact force read into ``reaction[row]`` (an
        (n, 3) C-contiguous float64 array): the Python loop's first step from a sample in held
        mode (no Python callback runs inside it)."""
        if not hasattr(self, "_ids"):
            from unicycle_mj.sim.contact import ContactReader

            ids = ContactReader(self._keep[0])
            self._ids = (ids.wheel_geom, ids.ground_geom, ids.wheel_body)
            self._split = load().ucm_split_step  # type: ignore[union-attr]
        address = reaction.ctypes.data + 3 * 8 * row
        self._split(self.ctx.m, self.ctx.d, *self._ids, ctypes.cast(address, _P))

    def last(self) -> tuple[list[float], float]:
        """(the State of the last observation, its s; 0 before any)."""
        c = self.ctx
        return list(c.x), c.s1 if c.have_hint else 0.0


def observer(model: mujoco.MjModel, data: mujoco.MjData, path: Any,
             radius: float) -> CompiledObserver | None:
    """The `CompiledObserver` of a run on ``path``, or None where the Python loop evaluates
    the path itself (no library, a path without a table, another model layout)."""
    table = path_table(path)
    if table is None or load() is None or model.nq != 8 or model.nv != 7:
        return None
    return CompiledObserver(model, data, table, lambda x, y: path.locate_scalar(x, y, None),
                            radius)


class CompiledLoop:
    """One closed-loop run's compiled stepping, recording into the caller's arrays.

    ``rec`` (n, 16) receives (*State, *PathState, u, x_P', y_P') per sample; ``qpos``,
    ``qvel`` MuJoCo's state; ``margin`` 1 - kappa(s) eps. `advance` (n_steps) runs that many
    steps and records the next row; `advance` (0) records the current state. A recorded row
    with |tilt| >= ``tilt_limit``, a margin <= ``frame_margin``, |r| >= ``slider_limit``, a
    non-finite State or PathState, or a MuJoCo warning is flagged (`advance` returns FLAGGED)
    for the caller's check: every row where the caller may end the run.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        table: PathTable,
        global_project: Callable[[float, float], tuple[float, float, float]],
        gains: Sequence[float],
        radius: float,
        mode: int,
        hold_steps: int,
        actuator: int,
        rec: np.ndarray,
        qpos: np.ndarray,
        qvel: np.ndarray,
        margin: np.ndarray,
        reaction: np.ndarray,
        contact_ids: Sequence[int],
        tilt_limit: float = math.inf,
        frame_margin: float = -math.inf,
        slider_limit: float = math.inf,
    ) -> None:
        lib = load()
        if lib is None:
            raise OSError(_LIB.reason)
        for a, cols in ((rec, N_ROW), (qpos, model.nq), (qvel, model.nv), (reaction, 3)):
            if a.dtype != np.float64 or not a.flags.c_contiguous or a.shape[1:] != (cols,):
                raise ValueError("record arrays must be C-contiguous float64 (n, columns)")
        if model.nq != 8 or model.nv != 7:
            raise ValueError("the compiled loop needs the unicycle's layout (nq 8, nv 7)")
        if margin.dtype != np.float64 or margin.shape != (rec.shape[0],):
            raise ValueError("margin must be float64 of one value per row")
        if reaction.shape[0] != rec.shape[0]:
            raise ValueError("reaction must have one row per record row")
        if model.opt.integrator not in SPLIT_INTEGRATORS:
            raise ValueError(f"integrator {model.opt.integrator} is not one the loop can split")
        c, self._callback, self._errors = _new_ctx(table, global_project)
        # alive while C holds them
        self._keep = (model, data, table, rec, qpos, qvel, margin, reaction)
        c.m, c.d = model._address, data._address
        c.mode, c.hold_steps, c.actuator = mode, max(int(hold_steps), 1), actuator
        c.n_rows = rec.shape[0]
        c.radius = radius
        c.tilt_limit, c.frame_margin, c.slider_limit = tilt_limit, frame_margin, slider_limit
        c.gains[:] = tuple(gains)
        c.rec, c.rec_qpos = rec.ctypes.data_as(_P), qpos.ctypes.data_as(_P)
        c.rec_qvel, c.rec_margin = qvel.ctypes.data_as(_P), margin.ctypes.data_as(_P)
        c.rec_reaction = reaction.ctypes.data_as(_P)
        c.contact_ids[:] = tuple(contact_ids)
        self.ctx = c
        self._ptr = ctypes.addressof(c)
        self._advance_rows = lib.ucm_advance_rows
        self._done = ctypes.c_int(0)
        self._ok_ahead = 0  # rows C recorded ahead of the caller, each OK
        self._last: int | None = None  # the code of the stretch's last call, not yet returned
        self._lib, self._model = lib, model

    def advance(self, n_steps: int) -> int:
        """Run ``n_steps`` steps and record the next row: OK, FLAGGED (recorded, to be
        checked), or WARNING (nothing recorded).

        C steps up to `RUN_AHEAD` samples in one call, up to the first that is not OK; the
        calls after it return those samples' codes without stepping (every call of a run
        has the same ``n_steps``), and `rows` counts the rows returned. The run stops where
        its caller would: at a flagged row, a warning or the last row.

        Raises whatever the global projection (Python) raised.
        """
        if self._ok_ahead:
            self._ok_ahead -= 1
            return OK
        if self._last is not None:
            rc, self._last = self._last, None
        else:
            c = self.ctx
            stretch = min(RUN_AHEAD, c.n_rows - c.row) if n_steps > 0 else 1
            rc = self._advance_rows(self._ptr, n_steps, max(stretch, 1), self._done)
            if self._done.value > 1:
                self._ok_ahead, self._last, rc = self._done.value - 2, rc, OK
        if rc == CALLBACK_ERROR:
            _raise(self._errors, "the compiled loop ran past its record arrays")
        return rc

    def finish(self) -> None:
        """Read the contact force at the last recorded sample if no step has (one mj_forward
        there, under the run's control)."""
        self._lib.ucm_finish(self._ptr)

    @property
    def rows(self) -> int:
        """Rows recorded so far, as `advance` returned them."""
        ahead = self._ok_ahead + (self._last in (OK, FLAGGED))
        return self.ctx.row - ahead

    def running(self) -> contextlib.AbstractContextManager[None]:
        """Nothing to set up of its own around a run: the caller holds MuJoCo's callbacks at
        `callbacks` (``control`` is the one it needs)."""
        return contextlib.nullcontext()

    @property
    def control(self) -> int:
        """The mjcb_control this run steps under (`callbacks`)."""
        return _LIB.control

    def pre_step(self) -> tuple[list[float], list[float], float]:
        """(qpos, qvel, time) at the start of the last step taken."""
        c = self.ctx
        return list(c.pre_qpos), list(c.pre_qvel), c.pre_time

    def last_evaluation(self) -> tuple[list[float], float]:
        """(the State of the last evaluation of the law, its s)."""
        return list(self.ctx.x), self.ctx.s1


def split_step(model: mujoco.MjModel, data: mujoco.MjData,
               reaction: np.ndarray | None = None) -> None:
    """One ``mj_step`` as the C loop runs the first step from a sample (split after its
    mj_forward, the contact force read into ``reaction`` (3,) there if given).

    Raises:
        OSError: the compiled library is unavailable.
    """
    from unicycle_mj.sim.contact import ContactReader

    lib = load()
    if lib is None:
        raise OSError(_LIB.reason)
    ids = ContactReader(model)
    out = None
    if reaction is not None:
        if reaction.dtype != np.float64 or reaction.shape != (3,):
            raise ValueError("reaction must be float64 of shape (3,)")
        out = reaction.ctypes.data_as(_P)
    lib.ucm_split_step(model._address, data._address, ids.wheel_geom, ids.ground_geom,
                       ids.wheel_body, out)


def main() -> int:
    """Build the library ahead of use and say where it is (or why it cannot be built)."""
    try:
        path = build(force="--force" in sys.argv[1:])
    except (OSError, subprocess.SubprocessError) as e:
        print(f"cannot build the compiled loop: {e}", file=sys.stderr)
        return 1
    print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
