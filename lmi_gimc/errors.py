"""Exception hierarchy of lmi_gimc.

Every error the library raises on purpose is a :class:`LmiGimcError`, so a caller can
catch the library's failures without catching programming errors. Errors from
dependencies (cvxpy, scipy, python-control) are re-raised as one of these with
``raise ... from err`` so the original traceback is kept.
"""

from __future__ import annotations

__all__ = [
    "LmiGimcError",
    "ProblemError",
    "SystemError_",
    "ImproperSystemError",
    "AssumptionError",
    "SolverError",
    "InfeasibleError",
    "VerificationError",
    "OptionError",
]


class LmiGimcError(Exception):
    """Base class of every error raised by lmi_gimc."""


class ProblemError(LmiGimcError, ValueError):
    """A problem file or a Problem is malformed.

    The message names the file (when there is one), the key and the cause.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None):
        self.file = file
        self.key = key
        self.cause = message
        where = []
        if file:
            where.append(str(file))
        if key:
            where.append(f"[{key}]")
        prefix = ": ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class SystemError_(LmiGimcError, ValueError):
    """A system has the wrong shape, time base or structure for the operation.

    (Named with a trailing underscore so as not to shadow Python's builtin ``SystemError``;
    exported publicly as ``lmi_gimc.LinearSystemError``.)
    """


class ImproperSystemError(SystemError_):
    """A transfer function is improper (numerator degree above denominator degree)."""


class AssumptionError(LmiGimcError):
    """An assumption of a synthesis method fails (e.g. rank of D12 for the Riccati method).

    ``assumptions`` holds the failed :class:`lmi_gimc.assumptions.Assumption` records.
    """

    def __init__(self, message: str, assumptions=None):
        self.assumptions = list(assumptions or [])
        super().__init__(message)


class SolverError(LmiGimcError):
    """A numerical solver did not return an optimal solution.

    ``status`` is the solver's status string, ``details`` a dict of whatever the solver
    reported (residuals, iterations), ``hint`` what to try.
    """

    def __init__(self, message: str, *, status: str | None = None, details=None, hint=None):
        self.status = status
        self.details = dict(details or {})
        self.hint = hint
        text = message
        if status:
            text += f" (status: {status})"
        if hint:
            text += f". Try: {hint}"
        super().__init__(text)


class InfeasibleError(SolverError):
    """The convex program is infeasible: no controller meets the requested bound/specs."""


class VerificationError(LmiGimcError):
    """A designed controller failed independent verification (e.g. closed loop unstable)."""


class OptionError(LmiGimcError, ValueError):
    """An argument or option has a bad value (the message names it and the cause)."""
