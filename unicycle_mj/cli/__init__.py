"""Command line: argument parsing, printing and exit codes only; no physics here.

Every deliberate error (`analytic.errors.UnicycleError`) becomes one line on stderr and exit 2.
The package has one file per job: `parser` (the flags of every command), `maneuvers` (the
scenario flags and ``--set`` into specs), `outputs` (the --json, --out, --export and --web
targets, checked before any work), `text` (the tables printed) and `commands` (one ``cmd_*``
per subcommand); this module is the entry point (`main`, `entry`) and the exit codes.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from contextlib import contextmanager
from typing import NoReturn

from analytic.errors import UnicycleError
from unicycle_mj.cli.outputs import RUN, check_connect_url, check_host
from unicycle_mj.cli.parser import EXIT_USAGE, build_parser, join_option_values
from unicycle_mj.cli.text import format_run, split_timing, status_text

__all__ = [  # the names callers and tests import from the package
    "EXIT_USAGE", "RUN", "build_parser", "check_connect_url", "check_host", "entry",
    "format_run", "join_option_values", "main", "split_timing", "status_text",
]



def entry() -> NoReturn:
    """The ``unicycle-mj`` command: `main`, then an exit without the interpreter's teardown.

    Every output is complete when `main` returns (files written whole and renamed, the .rrd
    flushed and closed, viewers separate processes), so tearing down every module and Rerun's
    threads (0.2-0.4 s) only delays the shell; the standard streams are flushed first. An
    exception `main` does not handle still ends the process the ordinary way (traceback).

    The environment's unset defaults come first (`unicycle_mj.lifetime.PROCESS_DEFAULTS`:
    MuJoCo without OpenGL, one BLAS thread), before numpy and mujoco load; then, for a
    comparison that writes a recording, the recorder process that imports Rerun meanwhile
    (`unicycle_mj.view.recorder`), ended at exit if the command did not take it.
    """
    from unicycle_mj.lifetime import own_collector, process_defaults
    from unicycle_mj.view import recorder

    process_defaults()
    own_collector()  # its imports pause the garbage collector (`imports_uncollected`)
    recorder.start(argv_of(None))
    try:
        code = main()
    finally:
        recorder.stop()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing left to say
            pass
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    from unicycle_mj.lifetime import imports_uncollected

    try:
        with imports_uncollected():  # the registries' modules, numpy, scipy
            ap = build_parser()
    except UnicycleError as e:  # the project's metadata is missing: no registry can load
        print(f"unicycle-mj: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    RUN.update(argv=argv_of(argv), maneuvers=[], extra={})
    a = ap.parse_args(join_option_values(argv_of(argv)))
    from analytic.driver import step_budget_restored
    from unicycle_mj.lifetime import Stopped, stop_signals_raise

    try:
        with quiet_numpy(), stop_signals_raise(), step_budget_restored():
            return a.func(a)
    except UnicycleError as e:
        print(f"unicycle-mj {a.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # the reader left (`... --json - | head -1`): exit quietly
        return _stdout_gone()
    except KeyboardInterrupt:  # Ctrl-C outside a command's own handling: one line, as a shell
        print(f"unicycle-mj {a.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Stopped as e:  # SIGTERM or SIGHUP: every child ended by the unwinding
        print(f"unicycle-mj {a.command}: {e}", file=sys.stderr)
        return 128 + e.signum
    except (ArithmeticError, np_linalg_error()) as e:
        print(f"unicycle-mj {a.command}: error: {numeric_failure(argv_of(argv), e)}",
              file=sys.stderr)
        return EXIT_USAGE


@contextmanager
def quiet_numpy():
    """numpy's floating-point warnings off: a run that overflows says so in its status (and
    a computation that breaks down in one error line), not in warnings between the lines."""
    import numpy as np

    with np.errstate(all="ignore"):
        yield


def argv_of(argv: Sequence[str] | None) -> list[str]:
    return list(sys.argv[1:] if argv is None else argv)


def np_linalg_error() -> type[Exception]:
    import numpy as np

    return np.linalg.LinAlgError


EXIT_INTERRUPTED = 128 + 2
"""The exit status of a command stopped by Ctrl-C (SIGINT), as a shell reports a process it
killed; no output is left half-written (every file is written to a temp file and renamed)."""

EXTREME = 1e12
"""A number given on the command line this many times from 1 (above or below) is out of any
physical scale in SI units; it is named when the computation it fed breaks down."""


def numeric_failure(argv: Sequence[str], exc: BaseException) -> str:
    """One line for an overflow or a singular matrix: the extreme inputs that caused it."""
    import math

    extreme = []
    for i, tok in enumerate(argv):
        flag, sep, value = tok.partition("=")
        if not sep:
            flag, value = (argv[i - 1], tok) if i and argv[i - 1].startswith("--") else ("", "")
        try:
            x = abs(float(value))
        except ValueError:
            continue
        if flag.startswith("--") and (x > EXTREME or 0 < x < 1 / EXTREME or math.isinf(x)):
            extreme.append(f"{flag} {value}")
    what = f"{type(exc).__name__}: {' '.join(str(exc).split()) or 'no message'}"
    inputs = (f"the inputs {', '.join(extreme)} are out of physical scale"
              if extreme else "an input is out of the range the equations can be solved for")
    return (f"the computation broke down ({what}): {inputs}; expected values of physical "
            "size in SI units")


def _stdout_gone() -> int:
    """stdout's reader closed the pipe: point stdout at /dev/null so that the interpreter's
    final flush is silent too, and exit as a process killed by SIGPIPE would (128 + 13)."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 141
