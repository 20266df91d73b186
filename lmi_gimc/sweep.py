"""Parameter sweeps: a family of Problems × synthesis methods → one resumable results table.

A sweep is the Cartesian product of :class:`~lmi_gimc.problem.SweepAxis` axes (declared in
the problem file's ``[[sweep]]`` tables or given as ``"W1.dc_gain=10:1000:log7"`` specs,
:func:`parse_param_spec`). Every axis names a documented parameter of the weights, of K0 or
of the uncertainty (:data:`lmi_gimc.problem.PARAMETERS`); each point is the Problem
returned by :meth:`Problem.with_params` — a substitution into the data, never string
templating.

For every point and method, :func:`run_sweep` designs the controller (GIMC Youla parameter
Q when the problem has a K0, otherwise a plain mixed-sensitivity controller), verifies it
(exact closed-loop H∞ norm, stability) and, for GIMC, analyses the loop: disturbance
rejection improvement, small-gain robust-stability margin, tracking metrics.

Results
    A :class:`pandas.DataFrame`, one row per (point, method), sorted by point index and then
    by the order of ``methods`` — the same table whichever executor computed it. With
    ``out=`` each row is appended to a CSV file as soon as it is known (by the parent
    process alone, flushed and fsync'ed), so an interrupted or crashed sweep loses no
    finished row; run again with the same ``out`` and only the missing rows are computed.
    Each row carries a ``key``: a hash of the substituted problem's data, the point's
    parameter values, the method, its options and the form, so a changed problem or option
    is recomputed, never mistaken for a finished point. ``.parquet`` files are supported when
    pyarrow (or fastparquet) is installed: rows are journaled to ``<out>.partial.csv`` as
    they finish and the Parquet file is (re)written at the end.

Failures
    A point whose parameters make an invalid problem (e.g. a K0 that no longer stabilises
    the plant), a method that does not apply or fails, or an analysis that fails gives a row
    with ``status`` and ``reason``; the sweep goes on. A worker process that dies (killed,
    segfault) is detected: the points it may have been computing are re-run one at a time
    in a fresh process, and the one that kills its process again is recorded as
    ``"failed"`` with reason ``"worker process died ..."``.

Executors
    ``"local"`` (default): a :class:`concurrent.futures.ProcessPoolExecutor` on all cores
    (``spawn`` start method; BLAS/OpenMP threads limited to 1 per worker, since the cores
    are used by the processes). ``"dask"``: a Dask distributed cluster at ``scheduler``
    (an address, a ``distributed.Client`` or a cluster object). ``"serial"``: this process.
    Scripts using ``"local"`` (or a local Dask cluster) need the usual
    ``if __name__ == "__main__":`` guard.

Compiled once per structure
    Work is sent to the workers as plain data (``Problem.to_dict()``); inside each worker the
    LMI method keeps its compiled cvxpy problems in a module-level cache keyed by the LMI
    sizes (:mod:`lmi_gimc.synthesis.lmi`), so every point after the first one of a structure
    only substitutes new numbers and re-solves.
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
import sys
import time
import warnings
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np

from .compare import as_float, design_status, one_line
from .errors import AssumptionError, LmiGimcError, ProblemError
from .problem import PARAMETERS, Problem, SweepAxis, problem_from_dict
from .synthesis import METHODS

__all__ = [
    "parse_param_spec",
    "parse_param_specs",
    "sweep_points",
    "point_key",
    "run_sweep",
    "read_results",
    "RESULT_COLUMNS",
    "EXECUTORS",
]

#: Executors accepted by :func:`run_sweep`.
EXECUTORS = ("local", "dask", "serial")

#: Columns of a results table after ``point`` and the swept parameters (one column per
#: parameter, named like it, e.g. ``W1.dc_gain``):
#:
#: ``method, status, reason, kind`` — the method (label), ``"ok"``/``"unverified"``/
#: ``"not applicable"``/``"failed"`` (see :data:`lmi_gimc.compare.STATUSES`), why, and
#: ``"gimc"`` or ``"mixed_sensitivity"``;
#: ``gamma_claimed`` (``Design.gamma_opt``), ``gamma_opt_accuracy``, ``gamma_target``,
#: ``gamma_exact`` (verified exact norm; inf if unstable), ``stable``, ``verified``;
#: ``order`` (of Q for GIMC, of the controller otherwise), ``fastest_pole`` (rad/s);
#: GIMC only (NaN otherwise): ``rejection_max_db`` and ``rejection_max_freq`` (largest
#: disturbance-rejection improvement of the inner loop, dB, and where, rad/s),
#: ``rejection_dc_db``, ``rejection_1rad_db`` (at 0 and 1 rad/s), ``rs_margin`` (small-gain
#: robust-stability margin ``1/‖W_Δ T‖∞`` of the GIMC loop; ≥ 1 means robustly stable),
#: ``rs_peak``, ``rs_holds``, ``rs_margin_pi`` (the same margin with K0 alone), the GIMC
#: time-response metrics of the scenario ``overshoot_percent``, ``settling_time`` (s),
#: ``iae``, ``disturbance_peak``, ``disturbance_recovery_time`` (s), ``peak_control``;
#: timings in seconds ``compile_time``, ``solve_time``, ``verify_time`` (from the method),
#: ``synthesis_time`` (wall time of the method call, verification included),
#: ``analysis_time``, ``total_time``; ``key`` (see :func:`point_key`).
RESULT_COLUMNS: tuple[str, ...] = (
    "method", "status", "reason", "kind",
    "gamma_claimed", "gamma_opt_accuracy", "gamma_target", "gamma_exact", "stable", "verified",
    "order", "fastest_pole",
    "rejection_max_db", "rejection_max_freq", "rejection_dc_db", "rejection_1rad_db",
    "rs_margin", "rs_peak", "rs_holds", "rs_margin_pi",
    "overshoot_percent", "settling_time", "iae", "disturbance_peak",
    "disturbance_recovery_time", "peak_control",
    "compile_time", "solve_time", "verify_time", "synthesis_time", "analysis_time",
    "total_time",
    "key",
)

_STR_COLUMNS = ("method", "status", "reason", "kind", "key")
_BOOL_COLUMNS = ("stable", "verified", "rs_holds")
_INT_COLUMNS = ("order",)
_TRACKING = ("overshoot_percent", "settling_time", "iae", "disturbance_peak",
             "disturbance_recovery_time", "peak_control")
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS", "BLIS_NUM_THREADS")
_KEY_VERSION = 1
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
# the work of one (point, method): runs in the workers, plain data in and out
# --------------------------------------------------------------------------------------
def _resolve_method(method: str) -> Callable:
    """A registered method name, or ``"package.module:function"`` with hinfsyn's signature."""
    if method in METHODS:
        module_name, func_name = METHODS[method]
    elif isinstance(method, str) and ":" in method:
        module_name, _, func_name = method.partition(":")
    else:
        raise LmiGimcError(f"unknown method {method!r}; choose one of {sorted(METHODS)} or "
                           "give a synthesis function as 'package.module:function'")
    try:
        func = getattr(import_module(module_name), func_name)
    except (ImportError, AttributeError) as err:
        raise LmiGimcError(f"cannot import the synthesis function of method {method!r}: "
                           f"{err}") from err
    if not callable(func):
        raise LmiGimcError(f"method {method!r}: {func_name} is not callable")
    return func


def _empty_row(task: Mapping[str, Any]) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(RESULT_COLUMNS)
    row.update(point=task["point"], **task["params"], method=task["method"], key=task["key"])
    return row


def _error_reason(err: BaseException) -> tuple[str, str]:
    if isinstance(err, AssumptionError):
        return "not applicable", one_line(err)
    if isinstance(err, LmiGimcError):
        return "failed", f"{type(err).__name__}: {one_line(err)}"
    return "failed", f"unexpected {type(err).__name__}: {one_line(err)}"


def _run_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """Compute one (point, method) row. Never raises: failures become the row's status."""
    t0 = time.perf_counter()
    row = _empty_row(task)
    try:
        with warnings.catch_warnings():
            # solver and cvxpy warnings would flood a sweep's output; the row's status and
            # the verified norm say what matters
            warnings.simplefilter("ignore")
            _compute(task, row)
    except Exception as err:  # noqa: BLE001 - one failing point must not stop a sweep
        row["status"], row["reason"] = _error_reason(err)
    row["total_time"] = time.perf_counter() - t0
    return row


def _compute(task: Mapping[str, Any], row: dict[str, Any]) -> None:
    from .formulation import q_from_controller
    from .gimc_design import GimcDesign, problem_plant
    from .simulate import simulate

    problem = problem_from_dict(task["problem"], file=task.get("path"))
    func = _resolve_method(task["method"])
    P, nmeas, ncon, kind = problem_plant(problem, task.get("form"))
    row["kind"] = kind
    ts = time.perf_counter()
    design = func(P, nmeas, ncon, **task.get("options", {}))
    row["synthesis_time"] = time.perf_counter() - ts
    info = design.info
    row.update(
        gamma_claimed=float(design.gamma_opt),
        gamma_opt_accuracy=as_float(design.gamma_opt_accuracy),
        gamma_target=float(design.gamma_target),
        gamma_exact=float(design.gamma),
        stable=bool(design.stable),
        verified=bool(design.verified),
        order=int(design.order),
        fastest_pole=float(design.fastest_controller_pole),
        compile_time=as_float(info.get("compile_time")),
        solve_time=as_float(info.get("solve_time")),
        verify_time=as_float(info.get("verify_time")),
    )
    row["status"], row["reason"] = design_status(design)
    if kind != "gimc" or not task.get("analyse", True):
        return
    ta = time.perf_counter()
    try:
        form = task.get("form") or problem.design.get("form", "open")
        g = GimcDesign(problem=problem, method=task["method"], form=form, design=design,
                       Q=q_from_controller(design.controller))
        row["order"] = int(g.Q.nstates)
        row["fastest_pole"] = _fastest(g.Q)
        imp, w = g.max_rejection_improvement
        rej = g.rejection_improvement_db
        rs = g.robust_stability
        row.update(rejection_max_db=imp, rejection_max_freq=w, rejection_dc_db=rej[0.0],
                   rejection_1rad_db=rej[1.0], rs_margin=rs["GIMC"].margin,
                   rs_peak=rs["GIMC"].peak, rs_holds=bool(rs["GIMC"].holds),
                   rs_margin_pi=rs["PI"].margin)
        metrics = simulate(g.loop, problem.scenario).metrics  # the PI response is not a column
        row.update({k: as_float(metrics.get(k)) for k in _TRACKING})
    except Exception as err:  # noqa: BLE001 - keep the synthesis figures of the row
        _, reason = _error_reason(err)
        row["status"] = "failed"
        row["reason"] = f"analysis of the GIMC loop failed: {reason}"
    finally:
        row["analysis_time"] = time.perf_counter() - ta


def _fastest(sys) -> float:
    from .systems import poles

    p = poles(sys)
    return float(np.max(np.abs(p))) if p.size else 0.0


def _crash_row(task: Mapping[str, Any], how: str) -> dict[str, Any]:
    row = _empty_row(task)
    row["status"] = "failed"
    row["reason"] = (f"worker process died while computing this point ({how}); it died "
                     "again when the point was re-run alone")
    return row


# --------------------------------------------------------------------------------------
# executors: each yields rows as they finish
# --------------------------------------------------------------------------------------
@contextlib.contextmanager
def _single_thread_env() -> Iterator[None]:
    """Spawned workers inherit the environment: one BLAS/OpenMP thread each (set before
    they import numpy; the parent's own thread pools are already initialised)."""
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update(dict.fromkeys(_THREAD_VARS, "1"))
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _iter_serial(tasks: Sequence[Mapping[str, Any]], workers: int, scheduler
                 ) -> Iterator[dict[str, Any]]:
    for task in tasks:
        yield _run_task(task)


def _new_pool(n: int) -> ProcessPoolExecutor:
    with _single_thread_env():
        return ProcessPoolExecutor(max_workers=n,
                                   mp_context=multiprocessing.get_context("spawn"))


def _submit(pool: ProcessPoolExecutor, task: Mapping[str, Any]):
    # worker processes are started on submit (all at once, or on demand in Python >= 3.12)
    with _single_thread_env():
        return pool.submit(_run_task, task)


def _iter_local(tasks: Sequence[Mapping[str, Any]], workers: int, scheduler
                ) -> Iterator[dict[str, Any]]:
    queue = deque(tasks)
    suspects: list[Mapping[str, Any]] = []
    while queue or suspects:
        if suspects:
            yield from _run_isolated(suspects)
            suspects = []
            continue
        pool = _new_pool(min(workers, len(queue)))
        inflight: dict[Any, Mapping[str, Any]] = {}
        broken = False
        try:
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
                done, _ = wait(list(inflight), return_when=FIRST_COMPLETED)
                for fut in done:
                    task = inflight.pop(fut)
                    if isinstance(fut.exception(), BrokenProcessPool):
                        suspects.append(task)
                        broken = True
                        continue
                    yield _future_row(fut, task)
            if broken:
                # every unfinished future fails with the pool; some may have finished
                wait(list(inflight))
                for fut, task in inflight.items():
                    if isinstance(fut.exception(), BrokenProcessPool):
                        suspects.append(task)
                    else:
                        yield _future_row(fut, task)
                inflight.clear()
        finally:
            pool.shutdown(wait=not inflight, cancel_futures=True)


def _future_row(fut, task: Mapping[str, Any]) -> dict[str, Any]:
    """The row of a finished future; an error of the transport itself (e.g. an option that
    cannot be pickled) becomes a failed row."""
    err = fut.exception()
    if err is None:
        return fut.result()
    row = _empty_row(task)
    row["status"] = "failed"
    row["reason"] = f"could not run the point in a worker: {type(err).__name__}: " \
                    f"{one_line(err)}"
    return row


def _run_isolated(tasks: Sequence[Mapping[str, Any]]) -> Iterator[dict[str, Any]]:
    """Re-run points suspected of killing their worker, one at a time in one process."""
    pool = None
    try:
        for task in tasks:
            if pool is None:
                pool = _new_pool(1)
            fut = _submit(pool, task)
            wait([fut])
            if isinstance(fut.exception(), BrokenProcessPool):
                pool.shutdown(wait=True)
                pool = None
                row = _crash_row(task, "local process pool")
            else:
                row = _future_row(fut, task)
            yield row
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def _iter_dask(tasks: Sequence[Mapping[str, Any]], workers: int, scheduler
               ) -> Iterator[dict[str, Any]]:
    try:
        from distributed import Client, as_completed
        from distributed.client import FutureCancelledError
        from distributed.scheduler import KilledWorker
    except ImportError as err:  # pragma: no cover - depends on the installation
        raise LmiGimcError("executor='dask' needs dask.distributed: pip install "
                           "'dask[distributed]'") from err
    own = not isinstance(scheduler, Client)
    if own:
        try:
            client = Client(scheduler) if scheduler is not None else Client(
                n_workers=workers, threads_per_worker=1, dashboard_address=":0")
        except (OSError, TimeoutError, ValueError) as err:
            raise LmiGimcError(f"cannot connect to the Dask scheduler {scheduler!r}: "
                               f"{err}") from err
    else:
        client = scheduler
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
            except (FutureCancelledError, Exception) as err:  # noqa: BLE001 - a row, not a stop
                row = _empty_row(task)
                row["status"] = "failed"
                row["reason"] = f"dask could not run the point: {type(err).__name__}: " \
                                f"{one_line(err)}"
            yield row
    finally:
        if futures:
            client.cancel(list(futures))
        if own:
            client.close()


_EXECUTORS: dict[str, Callable[..., Iterator[dict[str, Any]]]] = {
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
            raise LmiGimcError(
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
    raise LmiGimcError("writing .parquet results needs pyarrow (pip install pyarrow) or "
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
    raise LmiGimcError(f"results file {str(path)!r}: use a .csv or .parquet file")


def _parquet_rows(path: Path, columns: Sequence[str]) -> list[dict[str, Any]]:
    import pandas as pd

    if not path.exists():
        return []
    try:
        df = pd.read_parquet(path, engine=_parquet_engine())
    except Exception as err:  # noqa: BLE001 - any reader failure is a bad results file
        raise LmiGimcError(f"{path}: cannot read the results file: {err}") from err
    if list(df.columns) != list(columns):
        raise LmiGimcError(f"{path}: the file holds results with columns {list(df.columns)}, "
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
            raise LmiGimcError(f"{path}: no such results file")
        with open(path, newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh), None)
        if not header or "point" not in header or "method" not in header:
            raise LmiGimcError(f"{path}: not a results file of run_sweep")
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
        The nominal problem; each point is ``problem.with_params(point)``.
    axes : sequence of SweepAxis or ``"NAME=VALUES"`` strings, optional
        Default ``problem.sweep``. No axes: one point, the problem itself.
    methods : sequence of str
        Names from :data:`lmi_gimc.synthesis.METHODS`, or ``"package.module:function"`` for
        a synthesis function with the signature of :func:`lmi_gimc.hinfsyn` returning a
        :class:`~lmi_gimc.synthesis.Design` (importable in the workers).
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
        Keyword options of each method (plain data: they enter the row keys), e.g.
        ``{"lmi": {"backoff": 0.02}}``.
    retry_failed : bool
        Recompute rows of the file whose status is ``"failed"`` (default: keep them).
    analyse : bool
        Analyse each GIMC loop (disturbance rejection, robust stability, time responses);
        ``False`` leaves those columns NaN: a γ-only sweep (synthesis and verification).
    on_row : callable, optional
        Called in this process with each newly computed row (a dict) once it is on disk;
        an exception it raises stops the sweep (the rows so far are kept).

    Returns
    -------
    pandas.DataFrame
        Columns ``point``, one per swept parameter, then :data:`RESULT_COLUMNS`; one row per
        (point, method), sorted by point and by the order of ``methods``.
        ``df.attrs["computed"]`` and ``df.attrs["resumed"]`` count the rows computed now
        and taken from ``out``.

    Raises
    ------
    ProblemError
        Bad axes (unknown parameter, repeated axis).
    LmiGimcError
        Unknown method or executor, a results file of another sweep, an unreachable Dask
        scheduler. Failures of single points never raise: they are rows.
    """
    if not isinstance(problem, Problem):
        raise LmiGimcError(f"run_sweep needs a Problem, got {type(problem).__name__}")
    if executor not in EXECUTORS:
        raise LmiGimcError(f"unknown executor {executor!r}; choose one of {list(EXECUTORS)}")
    methods = list(dict.fromkeys(methods))
    if not methods:
        raise LmiGimcError("no method to run")
    for m in methods:
        _resolve_method(m)
    options = {m: dict(v) for m, v in (options or {}).items()}
    extra = sorted(set(options) - set(methods))
    if extra:
        raise LmiGimcError(f"options given for method(s) {extra} that are not run")
    if workers is None:
        workers = os.cpu_count() or 1
    if not (isinstance(workers, int) and workers >= 1):
        raise LmiGimcError(f"workers must be an integer >= 1, got {workers!r}")
    axes = _as_axes(problem.sweep if axes is None else axes)
    names = [a.param for a in axes]
    points = sweep_points(problem, axes)
    journal_path, parquet_path = _out_paths(out)
    columns = _columns(names)

    # every (point, method): its key, and the task or the row of an invalid point
    base = dataclasses.replace(problem, sweep=())
    base_data = base.to_dict()
    order: list[str] = []
    task_of: dict[str, dict[str, Any]] = {}
    tasks: dict[str, dict[str, Any]] = {}
    invalid: dict[str, dict[str, Any]] = {}
    for index, params in enumerate(points):
        try:
            sub = base.with_params(params)
            data, error = sub.to_dict(), None
        except ProblemError as err:
            data, error = {**base_data, "invalid_point": True}, err
        for m in methods:
            opts = options.get(m, {})
            key = point_key(data, params, m, opts, form, analyse=analyse)
            if key in tasks or key in invalid:
                continue  # the same computation twice in one sweep: keep the first
            order.append(key)
            task = {"key": key, "point": index, "params": params, "method": m,
                    "problem": data, "path": problem.path, "form": form, "options": opts,
                    "analyse": bool(analyse)}
            task_of[key] = task
            if error is None:
                tasks[key] = task
            else:
                row = _empty_row(task)
                row["status"] = "failed"
                row["reason"] = f"invalid problem at this point: {one_line(error)}"
                row["total_time"] = 0.0
                invalid[key] = row

    # rows already on disk
    journal = None if journal_path is None else _CsvJournal(journal_path, columns)
    on_disk: dict[str, dict[str, Any]] = {}
    if parquet_path is not None:
        for r in _parquet_rows(parquet_path, columns):
            on_disk[str(r["key"])] = r
    if journal is not None:
        for r in journal.read():  # later lines win (a retried point)
            on_disk[r["key"]] = {c: _parse_cell(c, v) for c, v in r.items()}
    done = on_disk
    if retry_failed:
        done = {k: r for k, r in on_disk.items() if r.get("status") != "failed"}
    results: dict[str, dict[str, Any]] = {}
    resumed = 0
    for key in order:
        if key in done:
            results[key] = done[key]
            resumed += 1
    todo_invalid = [invalid[k] for k in order if k in invalid and k not in results]
    todo = [tasks[k] for k in order if k in tasks and k not in results]

    bar = _progress_bar(len(todo) + len(todo_invalid), progress)
    computed = 0

    def record(row: dict[str, Any]) -> None:
        nonlocal computed
        if journal is not None:
            journal.append(row)
        results[row["key"]] = row
        computed += 1
        bar.update(1)
        if on_row is not None:
            on_row(dict(row))

    try:
        for row in todo_invalid:
            record(row)
        if todo:
            run = _EXECUTORS[executor]
            rows = run(todo, min(workers, len(todo)), scheduler)
            try:
                for row in rows:
                    record(row)
            finally:
                rows.close()
    finally:
        bar.close()
        if journal is not None:
            journal.close()

    # the table of this sweep, in a fixed order; the point index and values are this
    # sweep's (a resumed row may come from a sweep that numbered its points differently)
    final = []
    for key in order:
        row = dict(results[key])
        task = task_of[key]
        row.update(point=task["point"], **task["params"])
        final.append(row)
    df = _frame(final, names)
    rank = {m: i for i, m in enumerate(methods)}
    df = (df.assign(_m=df["method"].map(rank))
            .sort_values(["point", "_m"], kind="stable").drop(columns="_m")
            .reset_index(drop=True))
    df.attrs["computed"] = computed
    df.attrs["resumed"] = resumed
    if parquet_path is not None:
        _write_parquet(parquet_path, journal_path, on_disk, results, names)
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
