"""The outcome of one design attempt: status, reason, the warnings it raised, its wall time.

:func:`attempt` runs a design call and never lets a failure of the method escape: an
:class:`~lmi_gimc.errors.AssumptionError` is ``"not applicable"``, any other
:class:`~lmi_gimc.errors.LmiGimcError` is ``"failed"`` with its message, and a design
comes back ``"ok"`` or ``"unverified"`` (:func:`design_status`). The warnings the call
emits are recorded for the thread that makes the call (:func:`record_warnings`), so
:mod:`lmi_gimc.compare` and :mod:`lmi_gimc.sweep` keep them beside the figures instead of
printing or losing them. Numerics-free: no printing, no files.
"""

from __future__ import annotations

import contextlib
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from .errors import AssumptionError, LmiGimcError

__all__ = [
    "STATUSES",
    "Outcome",
    "attempt",
    "design_status",
    "error_status",
    "public_name",
    "one_line",
    "record_warnings",
    "warning_text",
]

#: Values of an outcome's status:
#:
#: ``"ok"``             the controller is verified: closed loop stable and exact norm at most
#:                      the target (``Design.verified``);
#: ``"unverified"``     the method returned a controller that fails that check;
#: ``"not applicable"`` the method's assumptions fail (:class:`AssumptionError`);
#: ``"failed"``         any other error of the method (solver failure, infeasibility, ...);
#: ``"far"``            (:func:`lmi_gimc.compare.compare` only) verified, but its exact norm
#:                      lies more than the comparison's ``gap_flag`` above the sound lower
#:                      bound of the optimum.
STATUSES = ("ok", "unverified", "not applicable", "failed", "far")


def one_line(text) -> str:
    """A message on one line (for table cells and CSV rows)."""
    return " ".join(str(text).split())


def public_name(cls: type) -> str:
    """The name under which :mod:`lmi_gimc` exports ``cls`` (else its own name)."""
    import lmi_gimc

    for name in lmi_gimc.__all__:
        if getattr(lmi_gimc, name, None) is cls:
            return name
    return cls.__name__


def error_status(err: BaseException) -> tuple[str, str]:
    """``(status, reason)`` of a design call that raised ``err``."""
    if isinstance(err, AssumptionError):
        return "not applicable", one_line(err)
    name = public_name(type(err))
    if isinstance(err, LmiGimcError):
        return "failed", f"{name}: {one_line(err)}"
    return "failed", f"unexpected {name} (a bug, please report): {one_line(err)}"


def design_status(design) -> tuple[str, str | None]:
    """``("ok", None)`` for a verified :class:`~lmi_gimc.synthesis.Design`, else
    ``("unverified", why)``."""
    if design.verified:
        return "ok", None
    if not design.stable:
        return "unverified", "the closed loop with the delivered controller is unstable"
    return "unverified", (f"exact closed-loop norm {design.gamma:.6g} exceeds the target "
                          f"{design.gamma_target:.6g} the controller was designed for")


def warning_text(message: warnings.WarningMessage) -> str:
    """``"Category: message"`` on one line."""
    return f"{message.category.__name__}: {one_line(message.message)}"


class _WarningRouter:
    """Sends each warning to the recorder of the thread that raised it.

    Python keeps one ``warnings.showwarning`` and one filter list per process, and
    :class:`warnings.catch_warnings` is not thread-safe. While any thread records, the
    router is ``showwarning`` and an ``"always"`` filter comes first (a warning repeated at
    the same place is recorded each time); a thread that is not recording gets the
    previous ``showwarning``. The last recorder to finish restores both. Thread-safe.
    """

    _ALWAYS = ("always", None, Warning, None, 0)

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._local = threading.local()
        self._users = 0
        self._previous: Callable[..., Any] = warnings.showwarning

    def _show(self, message, category, filename, lineno, file=None, line=None) -> None:
        logs = getattr(self._local, "logs", None)
        if logs:
            logs[-1].append(warnings.WarningMessage(message, category, filename, lineno,
                                                    file, line))
        else:
            self._previous(message, category, filename, lineno, file, line)

    @contextlib.contextmanager
    def record(self) -> Iterator[list[warnings.WarningMessage]]:
        log: list[warnings.WarningMessage] = []
        logs = self._local.__dict__.setdefault("logs", [])
        logs.append(log)
        with self._lock:
            if self._users == 0:
                if warnings.showwarning != self._show:  # bound methods: equal, not identical
                    self._previous = warnings.showwarning
                    warnings.showwarning = self._show
                warnings.simplefilter("always")
            self._users += 1
        try:
            yield log
        finally:
            with self._lock:
                self._users -= 1
                if self._users == 0:
                    if warnings.showwarning == self._show:
                        warnings.showwarning = self._previous
                    with contextlib.suppress(ValueError):
                        warnings.filters.remove(self._ALWAYS)
            logs.pop()


_ROUTER = _WarningRouter()


def record_warnings() -> contextlib.AbstractContextManager[list[warnings.WarningMessage]]:
    """Context manager that collects the warnings this thread raises inside it.

    Yields the list that fills with :class:`warnings.WarningMessage` objects; warnings of
    other threads are not in it (thread-safe, unlike :class:`warnings.catch_warnings`). In
    nested recorders of one thread the innermost gets each warning.
    """
    return _ROUTER.record()


@dataclass(frozen=True)
class Outcome:
    """What one design call gave.

    Attributes
    ----------
    value : object or None
        What the call returned (None when it raised).
    status : str
        One of :data:`STATUSES`.
    reason : str or None
        Why the status is not ``"ok"``.
    warnings : tuple of str
        The distinct warnings the call emitted, ``"Category: message"``, in order.
    seconds : float
        Wall time of the call.
    """

    value: Any
    status: str
    reason: str | None
    warnings: tuple[str, ...]
    seconds: float


def attempt(call: Callable[[], Any], *,
            design_of: Callable[[Any], Any] | None = lambda v: v,
            strict: bool = False) -> Outcome:
    """Run ``call()`` and classify it; failures of the method become the status.

    Parameters
    ----------
    call : callable
        No arguments; returns a design result.
    design_of : callable or None
        The :class:`~lmi_gimc.synthesis.Design` inside what ``call`` returns (e.g.
        ``lambda r: r.design`` for a GIMC design), whose verification decides between
        ``"ok"`` and ``"unverified"``; None: a call that returns is ``"ok"``.
    strict : bool
        Let exceptions that are not :class:`~lmi_gimc.errors.LmiGimcError` propagate
        (programming errors) instead of becoming a ``"failed"`` outcome.
    """
    t0 = time.perf_counter()
    value = None
    with record_warnings() as caught:
        try:
            value = call()
        except LmiGimcError as err:
            status, reason = error_status(err)
        except Exception as err:  # a bug in a method must not sink a comparison or sweep
            if strict:
                raise
            status, reason = error_status(err)
        else:
            status, reason = ("ok", None) if design_of is None else \
                design_status(design_of(value))
    texts = tuple(dict.fromkeys(warning_text(w) for w in caught))
    return Outcome(value, status, reason, texts, time.perf_counter() - t0)
