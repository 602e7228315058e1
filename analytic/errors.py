"""Typed errors raised by the analytic package (the CLI turns them into one line and exit 2)."""


class UnicycleError(Exception):
    """Base class of every error this project raises on purpose."""


class InvalidInputError(UnicycleError, ValueError):
    """An input value is outside its valid range; the message names the value and the range."""


class SimulationFailure(UnicycleError):
    """A simulation diverged; the message names the time and the state."""
