"""Parameter sweeps: a family of Problems × synthesis methods → one resumable results table.

A sweep is the Cartesian product of :class:`~lmi_gimc.problem.SweepAxis` axes (declared in
the problem file's ``[[sweep]]`` tables or given as ``"W1.dc_gain=10:1000:log7"`` specs,
:func:`parse_param_spec`). Every axis names a documented parameter of the weights, of K0 or
of the uncertainty (:data:`lmi_gimc.problem.PARAMETERS`); each point is the Problem
returned by :meth:`Problem.with_params` — a substitution into the data, never string
templating.

For every point and method, :func:`run_sweep` designs the point with
:func:`lmi_gimc.design_problem` (GIMC Youla parameter Q when the problem has a K0,
otherwise a plain mixed-sensitivity controller; the ``[design]`` table applies as in every
other command), verifies it (exact closed-loop H∞ norm, stability) and, for GIMC, analyses
the loop: disturbance rejection improvement, small-gain robust-stability margin, tracking
metrics. The warnings of each point are kept in its ``warnings`` column.

Results
    A :class:`pandas.DataFrame`, one row per (point, method), sorted by point index and then
    by the order of ``methods`` — the same table whichever executor computed it. With
    ``out=`` each row is appended to a CSV file as soon as it is known (by the parent
    process alone, flushed and fsync'ed), so an interrupted or crashed sweep loses no
    finished row; run again with the same ``out`` and only the missing rows are computed.
    Each row carries a ``key`` (:func:`point_key`), so a changed problem or option is
    recomputed, never mistaken for a finished point. ``.parquet`` files are supported when
    pyarrow (or fastparquet) is installed: rows are journaled to ``<out>.partial.csv`` as
    they finish and the Parquet file is (re)written at the end.

Failures
    A point whose parameters make an invalid problem (e.g. a K0 that no longer stabilises
    the plant), a method that does not apply or fails, or an analysis that fails gives a row
    with ``status`` and ``reason``; the sweep goes on. A worker process that dies (killed,
    segfault) is detected: the points it may have been computing are re-run one at a time
    in a fresh process, and the one that kills its process again is recorded as
    ``"failed"`` with reason ``"worker process died ..."``. Ctrl-C stops the sweep and its
    workers and raises :class:`SweepInterrupted` with the finished rows.

Executors
    ``"local"`` (default): a :class:`concurrent.futures.ProcessPoolExecutor` on all cores
    (``spawn`` start method; one BLAS/OpenMP thread per worker, since the cores are used by
    the processes; workers ignore SIGINT). ``"dask"``: a Dask distributed cluster at
    ``scheduler`` (an address, a ``distributed.Client`` or a cluster object); a point holds
    no state shared with other points, so Dask workers may run several threads. ``"serial"``:
    this process. Scripts using ``"local"`` (or a local Dask cluster) need the usual
    ``if __name__ == "__main__":`` guard. Design notes and measurements: ``docs/sweep.md``.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import difflib
import hashlib
import io
import itertools
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ALL_COMPLETED, FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np

from .compare import as_float, design_figures
from .errors import OptionError, ProblemError
from .gimc_design import GimcDesign, synthesis_function
from .outcome import attempt, one_line, public_name
from .pipeline import design_problem
from .problem import PARAMETERS, Problem, SweepAxis
from .simulate import simulate

__all__ = [
    "parse_param_spec",
    "parse_param_specs",
    "sweep_points",
    "point_key",
    "run_sweep",
    "read_results",
    "SweepInterrupted",
    "RESULT_COLUMNS",
    "EXECUTORS",
]

#: Executors accepted by :func:`run_sweep`.
EXECUTORS = ("local", "dask", "serial")

#: Columns of a results table after ``point`` and the swept parameters (one column per
#: parameter, named like it, e.g. ``W1.dc_gain``):
#:
#: ``method, status, reason, warnings, kind`` — the method (label), ``"ok"``/
#: ``"unverified"``/``"not applicable"``/``"failed"`` (see
#: :data:`lmi_gimc.outcome.STATUSES`), why, the distinct warnings of the point
#: (``"Category: message"``, ``"; "``-joined; empty when there were none), and ``"gimc"`` or
#: ``"mixed_sensitivity"``;
#: ``gamma_claimed`` (``Design.gamma_opt``), ``gamma_opt_accuracy``, ``gamma_target``,
#: ``gamma_exact`` (verified exact norm; inf if unstable), ``stable``, ``verified``;
#: ``order`` (of the controller, for GIMC also of Q = −K), ``fastest_pole`` (rad/s,
#: ``Design.fastest_controller_pole``);
#: GIMC only (NaN otherwise): ``rejection_max_db`` and ``rejection_max_freq`` (largest
#: disturbance-rejection improvement of the inner loop, dB, and where, rad/s),
#: ``rejection_dc_db``, ``rejection_100mrad_db``, ``rejection_1rad_db`` (at 0, 0.1 and
#: 1 rad/s), ``rs_margin`` (small-gain robust-stability margin ``1/‖W_Δ T‖∞`` of the GIMC
#: loop; ≥ 1 means robustly stable), ``rs_peak``, ``rs_holds``, ``rs_margin_pi`` (the same
#: margin with K0 alone), ``control_gain`` and ``control_gain_pi`` (exact ``‖T_ud‖∞``,
#: output disturbance to plant input, GIMC and K0 alone), the GIMC
#: time-response metrics of the scenario ``overshoot_percent``, ``settling_time`` (s),
#: ``iae``, ``disturbance_peak``, ``disturbance_recovery_time`` (s), ``peak_control``;
#: timings in seconds ``compile_time``, ``solve_time``, ``verify_time`` (from the method),
#: ``synthesis_time`` (wall time of the design, verification included),
#: ``analysis_time``, ``total_time``; ``key`` (see :func:`point_key`).
RESULT_COLUMNS: tuple[str, ...] = (
    "method", "status", "reason", "warnings", "kind",
    "gamma_claimed", "gamma_opt_accuracy", "gamma_target", "gamma_exact", "stable", "verified",
    "order", "fastest_pole",
    "rejection_max_db", "rejection_max_freq", "rejection_dc_db", "rejection_100mrad_db",
    "rejection_1rad_db", "rs_margin", "rs_peak", "rs_holds", "rs_margin_pi",
    "control_gain", "control_gain_pi",
    "overshoot_percent", "settling_time", "iae", "disturbance_peak",
    "disturbance_recovery_time", "peak_control",
    "compile_time", "solve_time", "verify_time", "synthesis_time", "analysis_time",
    "total_time",
    "key",
)

_STR_COLUMNS = ("method", "status", "reason", "warnings", "kind", "key")
_BOOL_COLUMNS = ("stable", "verified", "rs_holds")
_INT_COLUMNS = ("order",)
_TRACKING = ("overshoot_percent", "settling_time", "iae", "disturbance_peak",
             "disturbance_recovery_time", "peak_control")
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS", "BLIS_NUM_THREADS")
_KEY_VERSION = 2
_MAX_VALUES = 100_000  # values of one axis (as problem.py)
_MAX_POINTS = 1_000_000


# --------------------------------------------------------------------------------------
# axes
# --------------------------------------------------------------------------------------
def _spec_error(spec: str, message: str, name: str | None = None) -> ProblemError:
    return ProblemError(f"bad parameter spec {spec!r}: {message}", key=name)


def _number(text: str, spec: str, name: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise _spec_error(spec, f"{text.strip()!r} is not a number", name) from None
    if not math.isfinite(x):
        raise _spec_error(spec, f"{text.strip()!r} is not a finite number", name)
    return x


def parse_param_spec(spec: str) -> SweepAxis:
    """Parse a command-line sweep axis ``NAME=VALUES``.

    Parameters
    ----------
    spec : str
        ``NAME`` is one of :data:`lmi_gimc.problem.PARAMETERS` (e.g. ``W1.dc_gain``,
        ``W3.corner``, ``K0.gain``). ``VALUES`` is one of

        * ``START:STOP:logN`` — ``N`` ≥ 2 geometrically spaced values (``START, STOP > 0``),
        * ``START:STOP:linN`` or ``START:STOP:N`` — ``N`` ≥ 2 evenly spaced values,
        * ``V1,V2,...`` — explicit values (in the given order),
        * ``V`` — a single value.

    Returns
    -------
    SweepAxis
        ``scale="log"`` for a ``log`` range, else ``"linear"``.

    Raises
    ------
    ProblemError
        (a ``ValueError`` and an :class:`~lmi_gimc.errors.LmiGimcError`) naming the bad spec:
        no ``=``, an unknown parameter (with a did-you-mean suggestion), a value that is not
        a finite number, a bad count, ``log`` with a non-positive end.

    Examples
    --------
    >>> parse_param_spec("W1.dc_gain=10:1000:log3").values
    (10.0, 100.0, 1000.0)
    """
    if not isinstance(spec, str):
        raise ProblemError(f"a parameter spec must be a string NAME=VALUES, got {spec!r}")
    name, sep, rhs = spec.partition("=")
    name = name.strip()
    if not sep:
        raise _spec_error(spec, "expected NAME=VALUES, e.g. W1.dc_gain=10:1000:log7")
    if name not in PARAMETERS:
        close = difflib.get_close_matches(name, PARAMETERS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise _spec_error(spec, f"unknown parameter {name!r}{hint}; known: "
                          f"{', '.join(PARAMETERS)}", name)
    rhs = rhs.strip()
    if not rhs:
        raise _spec_error(spec, "no values after '='", name)
    if ":" in rhs:
        parts = rhs.split(":")
        if len(parts) != 3:
            raise _spec_error(spec, "a range is START:STOP:logN or START:STOP:linN", name)
        start = _number(parts[0], spec, name)
        stop = _number(parts[1], spec, name)
        count = parts[2].strip().lower()
        scale = "linear"
        if count.startswith("log"):
            scale, count = "log", count[3:]
        elif count.startswith("lin"):
            count = count[3:]
        if not count.isdigit():
            raise _spec_error(spec, f"the count {parts[2].strip()!r} must be logN or linN "
                              "with an integer N >= 2", name)
        num = int(count)
        if not 2 <= num <= _MAX_VALUES:
            raise _spec_error(spec, f"the number of values must be in [2, {_MAX_VALUES}], "
                              f"got {num}", name)
        if scale == "log":
            if start <= 0 or stop <= 0:
                raise _spec_error(spec, "a log range needs START > 0 and STOP > 0", name)
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
        return SweepAxis(name, tuple(float(v) for v in values), scale)
    values = tuple(_number(v, spec, name) for v in rhs.split(","))
    if len(values) > _MAX_VALUES:
        raise _spec_error(spec, f"more than {_MAX_VALUES} values", name)
    return SweepAxis(name, values, "linear")


def parse_param_specs(specs: Iterable[str]) -> tuple[SweepAxis, ...]:
    """Parse several specs (:func:`parse_param_spec`); a parameter may appear only once."""
    axes = tuple(parse_param_spec(s) for s in specs)
    _check_axes(axes)
    return axes


def _check_axes(axes: Sequence[SweepAxis]) -> None:
    seen: set[str] = set()
    for axis in axes:
        if not isinstance(axis, SweepAxis):
            raise ProblemError(f"a sweep axis must be a SweepAxis or a 'NAME=VALUES' string, "
                               f"got {type(axis).__name__}")
        if axis.param not in PARAMETERS:
            raise ProblemError(f"unknown sweep parameter {axis.param!r}", key=axis.param)
        if axis.param in seen:
            raise ProblemError(f"parameter {axis.param!r} is swept twice", key=axis.param)
        if not axis.values:
            raise ProblemError(f"sweep axis {axis.param!r} has no values", key=axis.param)
        seen.add(axis.param)


def _as_axes(axes) -> tuple[SweepAxis, ...]:
    if isinstance(axes, (str, SweepAxis)):
        axes = [axes]
    out = tuple(parse_param_spec(a) if isinstance(a, str) else a for a in axes)
    _check_axes(out)
    return out


def sweep_points(problem: Problem, axes: Sequence[SweepAxis | str] | None = None
                 ) -> list[dict[str, float]]:
    """The points of a sweep: the Cartesian product of the axes, first axis slowest.

    Parameters
    ----------
    problem : Problem
        Its ``sweep`` is used when ``axes`` is None.
    axes : sequence of SweepAxis or ``"NAME=VALUES"`` strings, optional

    Returns
    -------
    list of dict
        ``{parameter name: value}`` per point; with no axes, one point ``{}`` (the
        problem itself).
    """
    axes = _as_axes(problem.sweep if axes is None else axes)
    names = [a.param for a in axes]
    n = math.prod(len(a.values) for a in axes)
    if n > _MAX_POINTS:
        raise ProblemError(f"the sweep has {n} points, more than {_MAX_POINTS}")
    return [dict(zip(names, (float(v) for v in combo), strict=True))
            for combo in itertools.product(*(a.values for a in axes))]


# --------------------------------------------------------------------------------------
# keys
# --------------------------------------------------------------------------------------
def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (set, frozenset)):
        return sorted(obj, key=repr)
    return repr(obj)


def point_key(problem_data: Mapping[str, Any], params: Mapping[str, float], method: str,
              options: Mapping[str, Any] | None = None, form: str | None = None, *,
              analyse: bool = True) -> str:
    """Stable identifier of one (point, method) computation (20 hexadecimal digits).

    SHA-256 of the JSON of the substituted problem's data (``Problem.to_dict()`` without
    the descriptive ``description``, ``source`` and ``paper`` entries), the point's
    parameters in order, the method, its options, the form and whether the loop is
    analysed. Options should be plain data: other objects enter through their ``repr``.
    """
    data = {k: v for k, v in problem_data.items() if k not in ("description", "source",
                                                                "paper", "sweep")}
    payload = {
        "v": _KEY_VERSION,
        "problem": data,
        "params": [[str(k), float(v)] for k, v in params.items()],
        "method": str(method),
        "options": dict(options or {}),
        "form": form,
        "analyse": bool(analyse),
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]



# --------------------------------------------------------------------------------------
# the work of one (point, method): runs in the workers, plain data out
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Task:
    """One (point, method) computation, as a worker receives it (pickled)."""

    key: str
    point: int
    params: Mapping[str, float]
    method: str
    problem: Problem
    form: str | None
    options: Mapping[str, Any]
    analyse: bool


def _empty_row(key: str, point: int, params: Mapping[str, float],
               method: str) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(RESULT_COLUMNS)
    row.update(point=point, **params, method=method, key=key)
    return row


def _task_row(task: _Task) -> dict[str, Any]:
    return _empty_row(task.key, task.point, task.params, task.method)


def _failed_row(task: _Task, reason: str) -> dict[str, Any]:
    row = _task_row(task)
    row.update(status="failed", reason=reason)
    return row


def _analysis_columns(result: GimcDesign) -> dict[str, Any]:
    """The GIMC analysis columns of :data:`RESULT_COLUMNS`."""
    imp, w = result.max_rejection_improvement
    rej = result.rejection_improvement_db
    rs = result.robust_stability
    metrics = simulate(result.loop, result.problem.scenario).metrics  # no PI response column
    gain = result.control_gain
    return {"rejection_max_db": imp, "rejection_max_freq": w, "rejection_dc_db": rej[0.0],
            "rejection_100mrad_db": rej[0.1], "rejection_1rad_db": rej[1.0],
            "rs_margin": rs["GIMC"].margin, "rs_peak": rs["GIMC"].peak,
            "rs_holds": bool(rs["GIMC"].holds), "rs_margin_pi": rs["PI"].margin,
            "control_gain": gain["GIMC"], "control_gain_pi": gain["PI"],
            **{k: as_float(metrics.get(k)) for k in _TRACKING}}


def _analyse(result: GimcDesign, row: dict[str, Any]) -> tuple[str, ...]:
    """Fill the analysis columns of ``row``; a failure keeps the synthesis figures and
    marks the row failed. Returns the analysis warnings."""
    analysis = attempt(lambda: _analysis_columns(result), design_of=None)
    row["analysis_time"] = analysis.seconds
    if analysis.value is not None:
        row.update(analysis.value)
    else:
        row.update(status="failed",
                   reason=f"analysis of the GIMC loop failed: {analysis.reason}")
    return analysis.warnings


def _run_task(task: _Task) -> dict[str, Any]:
    """Compute one (point, method) row. Never raises: failures become the row's status."""
    t0 = time.perf_counter()
    row = _task_row(task)
    row["kind"] = "gimc" if task.problem.K0 is not None else "mixed_sensitivity"
    design = attempt(lambda: design_problem(task.problem, task.method, form=task.form,
                                            **task.options),
                     design_of=lambda result: result.design)
    row.update(status=design.status, reason=design.reason, synthesis_time=design.seconds)
    caught = design.warnings
    result = design.value
    if result is not None:
        row.update(design_figures(result.design), verified=bool(result.design.verified))
        if task.analyse and result.kind == "gimc":
            caught += _analyse(result, row)
    row["warnings"] = "; ".join(dict.fromkeys(caught)) or None
    row["total_time"] = time.perf_counter() - t0
    return row


def _crash_row(task: _Task, how: str) -> dict[str, Any]:
    return _failed_row(task, f"worker process died while computing this point ({how}); it "
                       "died again when the point was re-run alone")


# --------------------------------------------------------------------------------------
# executors: each yields rows as they finish
# --------------------------------------------------------------------------------------
def _ignore_interrupts() -> None:
    """Worker initializer: Ctrl-C is for the parent, which stops the workers itself."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _worker_inheritance() -> Iterator[None]:
    """What spawned workers inherit from this process while they start: one BLAS/OpenMP
    thread each (set before they import numpy; the parent's own thread pools are already
    initialised) and, from the main thread, SIGINT ignored (so no worker sees Ctrl-C,
    even before its initializer runs)."""
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update(dict.fromkeys(_THREAD_VARS, "1"))
    handler = None
    if threading.current_thread() is threading.main_thread():
        handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        if handler is not None:
            signal.signal(signal.SIGINT, handler)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _iter_serial(tasks: Sequence[_Task], workers: int, scheduler) -> Iterator[dict[str, Any]]:
    for task in tasks:
        yield _run_task(task)


def _new_pool(n: int) -> ProcessPoolExecutor:
    with _worker_inheritance():
        return ProcessPoolExecutor(max_workers=n, initializer=_ignore_interrupts,
                                   mp_context=multiprocessing.get_context("spawn"))


def _submit(pool: ProcessPoolExecutor, task: _Task):
    # worker processes start on submit (all at once, or on demand)
    with _worker_inheritance():
        return pool.submit(_run_task, task)


def _stop(pool: ProcessPoolExecutor) -> None:
    """End the pool's workers now: queued points are cancelled, running ones abandoned."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    # before 3.14 the executor has no public way to end its workers: its process table
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join()


#: Seconds between the main thread's checks for a pending Ctrl-C while it waits on workers.
_POLL_SECONDS = 0.2


def _wait(futures, return_when=ALL_COMPLETED) -> set:
    """``concurrent.futures.wait`` in short timed slices: a SIGINT that the kernel hands to
    another thread of this process (the pool's manager or feeder thread) only sets a flag,
    and the main thread acts on it when its wait returns, not when the slow point ends."""
    while True:
        done, pending = wait(futures, timeout=_POLL_SECONDS, return_when=return_when)
        if not pending or (done and return_when == FIRST_COMPLETED):
            return done


def _drain(pool: ProcessPoolExecutor, queue: deque[_Task], suspects: list[_Task],
           workers: int) -> Iterator[dict[str, Any]]:
    """Rows of the queued points, computed on ``pool`` until the queue is empty or the pool
    breaks (then the points it may have been computing are appended to ``suspects``)."""
    inflight: dict[Any, _Task] = {}
    broken = False
    while (queue or inflight) and not broken:
        while queue and len(inflight) < 2 * workers:
            task = queue.popleft()
            try:
                inflight[_submit(pool, task)] = task
            except BrokenProcessPool:
                queue.appendleft(task)
                broken = True
                break
        if not inflight:
            break
        done = _wait(list(inflight), FIRST_COMPLETED)
        for fut in done:
            task = inflight.pop(fut)
            if isinstance(fut.exception(), BrokenProcessPool):
                suspects.append(task)
                broken = True
                continue
            yield _future_row(fut, task)
    # after a break every unfinished future fails with the pool; some may have finished
    _wait(list(inflight))
    for fut, task in inflight.items():
        if isinstance(fut.exception(), BrokenProcessPool):
            suspects.append(task)
        else:
            yield _future_row(fut, task)


def _iter_local(tasks: Sequence[_Task], workers: int, scheduler) -> Iterator[dict[str, Any]]:
    queue = deque(tasks)
    suspects: list[_Task] = []
    while queue or suspects:
        if suspects:
            yield from _run_isolated(suspects)
            suspects = []
            continue
        pool = _new_pool(min(workers, len(queue)))
        try:
            yield from _drain(pool, queue, suspects, workers)
        except BaseException:  # Ctrl-C, or the caller stopped consuming rows
            _stop(pool)
            raise
        pool.shutdown(wait=True)


def _future_row(fut, task: _Task) -> dict[str, Any]:
    """The row of a finished future; an error of the transport itself (e.g. an option that
    cannot be pickled) becomes a failed row, a Ctrl-C that reached the worker stops the
    sweep."""
    err = fut.exception()
    if err is None:
        return fut.result()
    if isinstance(err, KeyboardInterrupt):
        raise KeyboardInterrupt from err
    return _failed_row(task, f"could not run the point in a worker: "
                       f"{public_name(type(err))}: {one_line(err)}")


def _run_isolated(tasks: Sequence[_Task]) -> Iterator[dict[str, Any]]:
    """Re-run points suspected of killing their worker, one at a time in one process."""
    pool = None
    try:
        for task in tasks:
            if pool is None:
                pool = _new_pool(1)
            fut = _submit(pool, task)
            _wait([fut])
            if isinstance(fut.exception(), BrokenProcessPool):
                pool.shutdown(wait=True)
                pool = None
                row = _crash_row(task, "local process pool")
            else:
                row = _future_row(fut, task)
            yield row
    except BaseException:
        if pool is not None:
            _stop(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def _dask_client(scheduler, workers: int):
    """``(client, own)``: a client of ``scheduler`` (or of a new local cluster)."""
    try:
        from distributed import Client
    except ImportError as err:  # pragma: no cover - depends on the installation
        raise OptionError("executor='dask' needs dask.distributed: pip install "
                          "'dask[distributed]'") from err
    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        client = Client(scheduler) if scheduler is not None else Client(
            n_workers=workers, threads_per_worker=1, dashboard_address=":0")
    except (OSError, TimeoutError, ValueError) as err:
        raise OptionError(f"cannot connect to the Dask scheduler {scheduler!r}: "
                          f"{err}") from err
    return client, True


def _iter_dask(tasks: Sequence[_Task], workers: int, scheduler) -> Iterator[dict[str, Any]]:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    client, own = _dask_client(scheduler, workers)
    futures = {}
    try:
        for task in tasks:
            futures[client.submit(_run_task, task, pure=False)] = task
        for fut in as_completed(list(futures)):
            task = futures.pop(fut)
            try:
                row = fut.result()
            except KilledWorker:
                row = _crash_row(task, "dask worker killed, the scheduler gave up")
            except Exception as err:  # noqa: BLE001 - cancelled or failed: a row, not a stop
                row = _failed_row(task, f"dask could not run the point: "
                                  f"{public_name(type(err))}: {one_line(err)}")
            yield row
    finally:
        if futures:
            client.cancel(list(futures))
        if own:
            client.close()


_EXECUTORS: Mapping[str, Callable[..., Iterator[dict[str, Any]]]] = {
    "serial": _iter_serial, "local": _iter_local, "dask": _iter_dask,
}


# --------------------------------------------------------------------------------------
# results on disk
# --------------------------------------------------------------------------------------
def _format_cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "True" if x else "False"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return "" if math.isnan(x) else repr(x)  # repr round-trips exactly; inf -> 'inf'
    return one_line(str(x))


def _parse_cell(column: str, text: str):
    if text == "":
        return None
    if column in _STR_COLUMNS:
        return text
    if column in _BOOL_COLUMNS:
        return {"True": True, "False": False}.get(text)
    if column in _INT_COLUMNS or column == "point":
        return int(text)
    return float(text)


def _columns(param_names: Sequence[str]) -> list[str]:
    return ["point", *param_names, *RESULT_COLUMNS]


class _CsvJournal:
    """Append-only CSV of result rows, written by one process; survives crashes.

    Each row is one line (text is collapsed to a single line), written with one ``write``,
    flushed and fsync'ed. A line cut short by a crash is dropped when the file is opened.
    """

    def __init__(self, path: Path, columns: Sequence[str]):
        self.path = path
        self.columns = list(columns)
        self._fh = None

    def read(self) -> list[dict[str, str]]:
        """Rows already in the file (after dropping a truncated last line)."""
        if not self.path.exists():
            return []
        raw = self.path.read_bytes()
        if raw and not raw.endswith(b"\n"):
            cut = raw.rfind(b"\n") + 1
            with open(self.path, "r+b") as fh:
                fh.truncate(cut)
            raw = raw[:cut]
        if not raw:
            return []
        reader = csv.reader(io.StringIO(raw.decode("utf-8"), newline=""))
        header = next(reader)
        if header != self.columns:
            raise OptionError(
                f"{self.path}: the file holds results with columns {header}, this sweep "
                f"writes {self.columns} (another sweep's parameters?); use another file")
        rows = []
        for line in reader:
            if len(line) != len(header):
                continue  # a damaged line: its point is simply computed again
            rows.append(dict(zip(header, line, strict=True)))
        return rows

    def append(self, row: Mapping[str, Any]) -> None:
        if self._fh is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            new = not self.path.exists() or self.path.stat().st_size == 0
            self._fh = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115
            if new:
                self._write_line(self.columns)
        self._write_line([_format_cell(row.get(c)) for c in self.columns])

    def _write_line(self, cells: Sequence[str]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(cells)
        self._fh.write(buf.getvalue())
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _parquet_engine() -> str:
    for name in ("pyarrow", "fastparquet"):
        try:
            import_module(name)
            return name
        except ImportError:
            continue
    raise OptionError("writing .parquet results needs pyarrow (pip install pyarrow) or "
                      "fastparquet; or give a .csv file")


def _out_paths(out) -> tuple[Path | None, Path | None]:
    """(journal CSV, parquet file or None)."""
    if out is None:
        return None, None
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return path, None
    if suffix in (".parquet", ".pq"):
        _parquet_engine()
        return path.with_name(path.name + ".partial.csv"), path
    raise OptionError(f"results file {str(path)!r}: use a .csv or .parquet file")


def _parquet_rows(path: Path, columns: Sequence[str]) -> list[dict[str, Any]]:
    import pandas as pd

    if not path.exists():
        return []
    try:
        df = pd.read_parquet(path, engine=_parquet_engine())
    except Exception as err:  # noqa: BLE001 - any reader failure is a bad results file
        raise OptionError(f"{path}: cannot read the results file: {err}") from err
    if list(df.columns) != list(columns):
        raise OptionError(f"{path}: the file holds results with columns {list(df.columns)}, "
                          f"this sweep writes {list(columns)}; use another file")
    return [{c: _from_pandas(v) for c, v in rec.items()} for rec in df.to_dict("records")]


def _from_pandas(v):
    import pandas as pd

    if v is None or v is pd.NA:
        return None
    if isinstance(v, float) and math.isnan(v):
        return None
    if isinstance(v, np.generic):
        return v.item()
    return v


def read_results(path, param_names: Sequence[str] | None = None):
    """Read a results file written by :func:`run_sweep` into a DataFrame (same dtypes).

    Rows are sorted by ``point`` and ``method`` (alphabetically: the file does not record
    the order of the methods); a row computed twice (``retry_failed``) appears once, the
    later one. ``param_names`` defaults to the columns between ``point`` and ``method``.
    """
    path = Path(path)
    if path.suffix.lower() == ".csv":
        if not path.exists():
            raise OptionError(f"{path}: no such results file")
        with open(path, newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh), None)
        if not header or "point" not in header or "method" not in header:
            raise OptionError(f"{path}: not a results file of run_sweep")
        names = header[header.index("point") + 1:header.index("method")]
        names = list(param_names or names)
        journal = _CsvJournal(path, _columns(names))
        rows = [{c: _parse_cell(c, v) for c, v in r.items()} for r in journal.read()]
    else:
        import pandas as pd

        cols = list(pd.read_parquet(path, engine=_parquet_engine()).columns)
        names = list(param_names or cols[cols.index("point") + 1:cols.index("method")])
        rows = _parquet_rows(path, cols)
    latest = {r["key"]: r for r in rows}
    df = _frame(list(latest.values()), names)
    return df.sort_values(["point", "method"], kind="stable").reset_index(drop=True)


def _frame(rows: Sequence[Mapping[str, Any]], param_names: Sequence[str]):
    """Rows of plain values -> DataFrame with the table's dtypes (one place, so fresh,
    resumed and read-back tables are identical)."""
    import pandas as pd

    columns = _columns(param_names)
    data: dict[str, Any] = {}
    for c in columns:
        values = [r.get(c) for r in rows]
        if c == "point":
            data[c] = pd.array(values, dtype="Int64")
        elif c in _STR_COLUMNS:
            data[c] = pd.array(values, dtype=object)
        elif c in _BOOL_COLUMNS:
            data[c] = pd.array(values, dtype="boolean")
        elif c in _INT_COLUMNS:
            data[c] = pd.array(values, dtype="Int64")
        else:
            data[c] = np.array([as_float(v) for v in values], dtype=float)
    return pd.DataFrame(data, columns=columns)


# --------------------------------------------------------------------------------------
# the sweep
# --------------------------------------------------------------------------------------
class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped :func:`run_sweep`; the worker processes are ended.

    ``table`` holds the rows finished before the interruption (the table ``run_sweep``
    returns, for those rows); with ``out=`` they are on disk too, and running the same sweep
    again computes only the missing rows. A :class:`KeyboardInterrupt`, so a script stops
    as on any Ctrl-C unless it catches this.
    """

    def __init__(self, table, out=None):
        self.table = table
        self.out = out
        where = f", kept in {out} (run again to resume)" if out is not None else ""
        super().__init__(f"sweep interrupted: {len(table)} rows finished{where}")


@dataclass(frozen=True)
class _Plan:
    """Every (point, method) of a sweep by key, in table order: the point index and
    parameters of each, the task of a valid point, the row of an invalid one."""

    names: tuple[str, ...]
    methods: tuple[str, ...]
    order: tuple[str, ...]
    slots: Mapping[str, tuple[int, Mapping[str, float]]]
    tasks: Mapping[str, _Task]
    invalid: Mapping[str, dict[str, Any]]


def _check_arguments(problem, executor: str, methods: Sequence[str],
                     options: Mapping[str, Mapping[str, Any]] | None, workers
                     ) -> tuple[tuple[str, ...], dict[str, dict[str, Any]], int]:
    """Validated ``(methods, options, workers)``; :class:`OptionError` otherwise."""
    if not isinstance(problem, Problem):
        raise OptionError(f"run_sweep needs a Problem, got {type(problem).__name__}")
    if executor not in EXECUTORS:
        raise OptionError(f"unknown executor {executor!r}; choose one of {list(EXECUTORS)}")
    methods = tuple(dict.fromkeys(methods))
    if not methods:
        raise OptionError("no method to run")
    for m in methods:
        synthesis_function(m)
    options = {m: dict(v) for m, v in (options or {}).items()}
    extra = sorted(set(options) - set(methods))
    if extra:
        raise OptionError(f"options given for method(s) {extra} that are not run")
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise OptionError(f"workers must be an integer >= 1, got {workers!r}")
    return methods, options, workers


def _plan(problem: Problem, axes, methods: tuple[str, ...],
          options: Mapping[str, Mapping[str, Any]], form: str | None, analyse: bool) -> _Plan:
    axes = _as_axes(problem.sweep if axes is None else axes)
    base = dataclasses.replace(problem, sweep=())
    base_data = base.to_dict()
    order: list[str] = []
    slots: dict[str, tuple[int, Mapping[str, float]]] = {}
    tasks: dict[str, _Task] = {}
    invalid: dict[str, dict[str, Any]] = {}
    for index, params in enumerate(sweep_points(problem, axes)):
        try:
            sub, error = base.with_params(params), None
            data = sub.to_dict()
        except ProblemError as err:
            sub, data, error = None, {**base_data, "invalid_point": True}, err
        for m in methods:
            opts = options.get(m, {})
            key = point_key(data, params, m, opts, form, analyse=analyse)
            if key in slots:
                continue  # the same computation twice in one sweep: keep the first
            order.append(key)
            slots[key] = (index, params)
            if sub is not None:
                tasks[key] = _Task(key, index, params, m, sub, form, opts, bool(analyse))
            else:
                row = _empty_row(key, index, params, m)
                row.update(status="failed", total_time=0.0,
                           reason=f"invalid problem at this point: {one_line(error)}")
                invalid[key] = row
    return _Plan(tuple(a.param for a in axes), methods, tuple(order), slots, tasks, invalid)


def _rows_on_disk(journal: _CsvJournal | None, parquet_path: Path | None,
                  columns: Sequence[str]) -> dict[str, dict[str, Any]]:
    """The rows of the results file by key (a later line wins: a retried point)."""
    rows: dict[str, dict[str, Any]] = {}
    if parquet_path is not None:
        rows.update((str(r["key"]), r) for r in _parquet_rows(parquet_path, columns))
    if journal is not None:
        rows.update((r["key"], {c: _parse_cell(c, v) for c, v in r.items()})
                    for r in journal.read())
    return rows


def _resume(plan: _Plan, on_disk: Mapping[str, dict[str, Any]], retry_failed: bool
            ) -> tuple[dict[str, dict[str, Any]], list[dict[str, Any]], list[_Task]]:
    """``(rows of the plan already on disk, rows of invalid points to record, tasks to
    run)``; with ``retry_failed`` a failed row on disk counts as not done."""
    done = {k: r for k, r in on_disk.items()
            if not (retry_failed and r.get("status") == "failed")}
    results = {k: done[k] for k in plan.order if k in done}
    invalid = [plan.invalid[k] for k in plan.order if k in plan.invalid and k not in results]
    todo = [plan.tasks[k] for k in plan.order if k in plan.tasks and k not in results]
    return results, invalid, todo


class _Sink:
    """Where finished rows go, in this order: the journal, the results, the progress
    bar and the caller's ``on_row``."""

    def __init__(self, journal: _CsvJournal | None, results: dict[str, dict[str, Any]],
                 total: int, progress: bool, on_row: Callable[[dict[str, Any]], None] | None):
        self.journal = journal
        self.results = results
        self.on_row = on_row
        self.computed = 0
        self.bar = _progress_bar(total, progress)

    def add(self, row: dict[str, Any]) -> None:
        if self.journal is not None:
            self.journal.append(row)
        self.results[row["key"]] = row
        self.computed += 1
        self.bar.update(1)
        if self.on_row is not None:
            self.on_row(dict(row))

    def run(self, rows: Iterator[dict[str, Any]]) -> None:
        try:
            for row in rows:
                self.add(row)
        finally:
            close = getattr(rows, "close", None)
            if close is not None:
                close()

    def close(self) -> None:
        self.bar.close()
        if self.journal is not None:
            self.journal.close()


def _table(plan: _Plan, results: Mapping[str, Mapping[str, Any]]):
    """The rows of ``results`` that belong to the plan, in its order; the point index and
    values are the plan's (a resumed row may come from a sweep that numbered its points
    differently)."""
    final = []
    for key in plan.order:
        if key in results:
            index, params = plan.slots[key]
            final.append({**results[key], "point": index, **params})
    df = _frame(final, plan.names)
    rank = {m: i for i, m in enumerate(plan.methods)}
    return (df.assign(_m=df["method"].map(rank))
              .sort_values(["point", "_m"], kind="stable").drop(columns="_m")
              .reset_index(drop=True))


def _progress_bar(total: int, enabled: bool):
    from tqdm import tqdm

    disable = not enabled or not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty())
    return tqdm(total=total, desc="sweep", unit="design", disable=disable, leave=False)


def run_sweep(problem: Problem, axes: Sequence[SweepAxis | str] | None = None,
              methods: Sequence[str] = ("lmi",), *, out=None, executor: str = "local",
              workers: int | None = None, scheduler=None, progress: bool = True,
              form: str | None = None,
              options: Mapping[str, Mapping[str, Any]] | None = None,
              retry_failed: bool = False, analyse: bool = True,
              on_row: Callable[[dict[str, Any]], None] | None = None):
    """Design every (point, method) of a sweep and return the results table.

    Parameters
    ----------
    problem : Problem
        The nominal problem; each point is ``problem.with_params(point)``, designed by
        :func:`lmi_gimc.design_problem` (its ``[design]`` table applies).
    axes : sequence of SweepAxis or ``"NAME=VALUES"`` strings, optional
        Default ``problem.sweep``. No axes: one point, the problem itself.
    methods : sequence of str
        Names from :data:`lmi_gimc.synthesis.METHODS`, or ``"package.module:function"``
        (:func:`lmi_gimc.gimc_design.synthesis_function`, importable in the workers).
    out : str or path, optional
        ``.csv`` (or ``.parquet``) results file, written as rows finish and read to resume.
    executor : {"local", "dask", "serial"}
    workers : int, optional
        Processes of the local executor (default ``os.cpu_count()``); workers of the Dask
        cluster created when ``scheduler`` is None.
    scheduler : str, distributed.Client or cluster, optional
        Dask scheduler address (``"tcp://host:8786"``), client or cluster object.
    progress : bool
        Show a progress bar (tqdm, on stderr, only when it is a terminal).
    form : {"open", "closed"} or None
        GIMC Q-design form (default from the problem, else ``"open"``).
    options : dict of method to dict, optional
        Keyword options of each method (plain data: they enter the row keys).
    retry_failed : bool
        Recompute rows of the file whose status is ``"failed"`` (default: keep them).
    analyse : bool
        ``False`` leaves the GIMC analysis columns NaN: a γ-only sweep.
    on_row : callable, optional
        Called with each newly computed row (a dict) once it is on disk; an exception it
        raises stops the sweep (the rows so far are kept).

    Returns
    -------
    pandas.DataFrame
        Columns ``point``, one per swept parameter, then :data:`RESULT_COLUMNS`; one row per
        (point, method), sorted by point and by the order of ``methods``; ``df.attrs``
        counts the rows ``"computed"`` now and ``"resumed"`` from ``out``.

    Raises
    ------
    ProblemError
        Bad axes (unknown parameter, repeated axis).
    OptionError
        Unknown method or executor, a results file of another sweep, an unreachable Dask
        scheduler. Failures of single points never raise: they are rows.
    SweepInterrupted
        Ctrl-C; it holds the rows finished so far.
    """
    methods, options, workers = _check_arguments(problem, executor, methods, options, workers)
    plan = _plan(problem, axes, methods, options, form, analyse)
    journal_path, parquet_path = _out_paths(out)
    journal = None if journal_path is None else _CsvJournal(journal_path, _columns(plan.names))
    on_disk = _rows_on_disk(journal, parquet_path, _columns(plan.names))
    results, invalid, todo = _resume(plan, on_disk, retry_failed)
    resumed = len(results)
    sink = _Sink(journal, results, len(invalid) + len(todo), progress, on_row)
    try:
        sink.run(iter(invalid))
        if todo:
            sink.run(_EXECUTORS[executor](todo, min(workers, len(todo)), scheduler))
    except KeyboardInterrupt:
        raise SweepInterrupted(_table(plan, results), out) from None
    finally:
        sink.close()
    df = _table(plan, results)
    df.attrs.update(computed=sink.computed, resumed=resumed)
    if parquet_path is not None:
        _write_parquet(parquet_path, journal_path, on_disk, results, plan.names)
    return df


def _write_parquet(path: Path, journal_path: Path, on_disk, results, names) -> None:
    """All rows of the file (earlier sweeps' too) to Parquet, atomically; then drop the
    journal."""
    rows = {**on_disk, **results}
    df = _frame(list(rows.values()), names)
    tmp = path.with_name(path.name + ".tmp")
    df.to_parquet(tmp, engine=_parquet_engine(), index=False)
    os.replace(tmp, path)
    journal_path.unlink(missing_ok=True)

