"""Run several H∞ synthesis methods on one generalized plant and put them side by side.

``compare(problem_or_plant, methods=("lmi", "youla", "riccati"))`` returns one
:class:`CompareRow` per method: the γ the method claims (``Design.gamma_opt``), the level
the delivered controller was designed for (``gamma_target``), the **exact** closed-loop
norm verified independently of the method (``Design.gamma``), stability, controller order,
fastest controller pole, the method's condition figures and its timings. A method that
cannot be applied (e.g. the Riccati formulas on a singular problem, ``D12`` rank
deficient) or that fails gives a row too, whose ``status`` and ``reason`` say why; with
``regularize=eps`` a Riccati row that does not apply is followed by the answer for the
openly regularised plant (``hinfsyn(..., method="riccati", regularize=eps)``). The
warnings a method emits are kept on its row (:attr:`CompareRow.warnings`), not printed.

Everything here is numerics and formatting: :func:`rows_to_markdown` returns a string, the
CLI prints it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import OptionError
from .gimc import json_number
from .gimc_design import problem_plant
from .outcome import STATUSES, Outcome, attempt, design_status, one_line
from .pipeline import design_problem
from .problem import Problem
from .synthesis import METHODS, Design, hinfsyn

__all__ = [
    "CompareRow",
    "compare",
    "compare_table",
    "lower_bound",
    "GAP_FLAG",
    "rows_to_markdown",
    "STATUSES",
    "design_status",
    "design_figures",
    "as_float",
]

_TIMES = ("compile_time", "solve_time", "verify_time")


@dataclass
class CompareRow:
    """One method's result in a comparison.

    Attributes
    ----------
    method : str
        Label of the row: the method name, or e.g. ``"riccati (regularized ε=0.001)"``.
    base_method : str
        The synthesis method called (``"lmi"``, ``"riccati"``, ``"youla"``).
    status : str
        One of :data:`STATUSES`.
    reason : str or None
        Why the status is not ``"ok"`` (the exception message, or the failed check); for
        a regularised row, what was regularised.
    gamma_claimed : float
        ``Design.gamma_opt``: the method's value of the optimal γ (NaN without a design).
    gamma_opt_accuracy : float or None
        The accuracy the method states for ``gamma_claimed``.
    gamma_target : float
        The level the delivered controller was designed for.
    gamma_exact : float
        Exact H∞ norm of the closed loop, verified by :func:`lmi_gimc.hinf_norm`
        (``inf`` when the closed loop is unstable, NaN without a design).
    stable : bool or None
        Closed-loop internal stability (``None`` without a design).
    order : int or None
        Number of controller states.
    fastest_pole : float
        Largest controller pole magnitude, rad/s (NaN without a design).
    conditions : dict of str to float
        Every numeric ``Design.info`` entry whose key starts with ``"cond"`` (e.g.
        ``cond_R``, ``cond_S``, ``cond_lyapunov`` for the LMI method, ``cond_Z``,
        ``cond_D12``, ``cond_D21`` for Riccati): what each means is documented by the method.
    compile_time, solve_time, verify_time : float
        From ``Design.info``, seconds (NaN where the method does not report one).
    total_time : float
        Wall time of the whole call (synthesis and verification), seconds.
    regularized : float or None
        The ε of a regularised row.
    warnings : list of str
        Warnings the method emitted (e.g. inaccurate solver solutions).
    gap : float
        ``gamma_exact / lower_bound − 1``: how far the verified norm lies above the best
        sound lower bound of the optimum among the rows (:func:`lower_bound`; NaN without
        one). Every controller's norm is at least that bound.
    design : Design or None
        The full result (not part of :meth:`to_dict`).
    """

    method: str
    base_method: str
    status: str
    reason: str | None = None
    gamma_claimed: float = math.nan
    gamma_opt_accuracy: float | None = None
    gamma_target: float = math.nan
    gamma_exact: float = math.nan
    stable: bool | None = None
    order: int | None = None
    fastest_pole: float = math.nan
    conditions: dict[str, float] = field(default_factory=dict)
    compile_time: float = math.nan
    solve_time: float = math.nan
    verify_time: float = math.nan
    total_time: float = math.nan
    regularized: float | None = None
    warnings: list[str] = field(default_factory=list)
    gap: float = math.nan
    design: Design | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready plain data: NaN becomes ``None``, ±inf the strings ``"inf"``/``"-inf"``;
        the :class:`Design` is left out."""
        out: dict[str, Any] = {}
        for key in ("method", "base_method", "status", "reason", "gamma_claimed",
                    "gamma_opt_accuracy", "gamma_target", "gamma_exact", "stable", "order",
                    "fastest_pole", "gap"):
            out[key] = _json_value(getattr(self, key))
        out["conditions"] = {k: _json_value(v) for k, v in self.conditions.items()}
        for key in (*_TIMES, "total_time", "regularized"):
            out[key] = _json_value(getattr(self, key))
        out["warnings"] = list(self.warnings)
        return out


def _json_value(x):
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return json_number(float(x))
    return x


def as_float(x) -> float:
    """``float(x)``, NaN for None or a value that is not a number."""
    try:
        return math.nan if x is None else float(x)
    except (TypeError, ValueError):
        return math.nan


def _conditions(info: Mapping[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in info.items()
            if k.startswith("cond") and isinstance(v, (int, float, np.number))
            and not isinstance(v, bool)}


def design_figures(design: Design) -> dict[str, Any]:
    """The figures of a design that a comparison row and a sweep row share, by column name:
    ``gamma_claimed, gamma_opt_accuracy, gamma_target, gamma_exact, stable, order,
    fastest_pole, compile_time, solve_time, verify_time``."""
    info = design.info
    return {
        "gamma_claimed": float(design.gamma_opt),
        "gamma_opt_accuracy": design.gamma_opt_accuracy,
        "gamma_target": float(design.gamma_target),
        "gamma_exact": float(design.gamma),
        "stable": bool(design.stable),
        "order": int(design.order),
        "fastest_pole": float(design.fastest_controller_pole),
        **{k: as_float(info.get(k)) for k in _TIMES},
    }


def _row(label: str, method: str, outcome: Outcome) -> CompareRow:
    design: Design | None = outcome.value
    row = CompareRow(method=label, base_method=method, status=outcome.status,
                     reason=outcome.reason, total_time=outcome.seconds,
                     warnings=list(outcome.warnings), design=design)
    if design is None:
        return row
    info = design.info
    return dataclasses.replace(
        row, **design_figures(design), conditions=_conditions(info),
        regularized=None if info.get("regularized") is None else as_float(info["regularized"]))


def _designer(problem_or_plant, form: str | None) -> Callable[[str, dict], Design]:
    """``design(method, options) -> Design`` for a Problem or a ``(P, nmeas, ncon)`` tuple."""
    if isinstance(problem_or_plant, Problem):
        problem = problem_or_plant
        problem_plant(problem, form)  # a malformed problem is an error, not a row
        return lambda method, opts: design_problem(problem, method, form=form, **opts).design
    if isinstance(problem_or_plant, Sequence) and len(problem_or_plant) in (3, 4):
        P, nmeas, ncon = problem_or_plant[:3]
        return lambda method, opts: hinfsyn(P, int(nmeas), int(ncon), method=method, **opts)
    raise OptionError(
        "compare needs a Problem or a tuple (P, nmeas, ncon) (optionally with the kind "
        f"from problem_plant as a fourth entry), got {type(problem_or_plant).__name__}")


def _check_arguments(methods: list[str], regularize, options: Mapping[str, Any]) -> None:
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise OptionError(f"unknown method(s) {unknown}; choose from {sorted(METHODS)}")
    if not methods:
        raise OptionError("no method to compare")
    if regularize is not None and not (isinstance(regularize, (int, float))
                                       and math.isfinite(regularize) and regularize > 0):
        raise OptionError(f"regularize must be a number > 0, got {regularize!r}")
    extra = sorted(set(options) - set(METHODS))
    if extra:
        raise OptionError(f"options given for unknown method(s) {extra}")


def _regularized_row(design, opts: dict, eps: float, strict: bool) -> CompareRow:
    label = f"riccati (regularized ε={eps:g})"
    opts = {**opts, "regularize": eps}
    row = _row(label, "riccati", attempt(lambda: design("riccati", opts), strict=strict))
    note = None if row.design is None else row.design.info.get("note")
    note = one_line(note) if note else (
        f"design for the regularised plant (ε={eps:g}): γ claimed is that of the perturbed "
        "problem, an upper bound on the singular infimum")
    return dataclasses.replace(row, regularized=eps,
                               reason=note if row.reason is None else f"{note}; {row.reason}")


#: methods whose γ_opt (less its stated accuracy) bounds every controller's norm from below
_LOWER_BOUND_METHODS = ("lmi", "riccati")
#: default ``gap_flag`` of :func:`compare`: above the 1 % default backoff of the LMI and
#: Riccati designs and the 1 % the Youla method aims for
GAP_FLAG = 0.02


def lower_bound(rows: Sequence[CompareRow]) -> tuple[float, str | None]:
    """The best sound lower bound of the H∞ optimum among ``rows`` and the method that
    gives it: ``γ_opt − accuracy`` of the verified, unregularised LMI and Riccati rows, or
    a Youla design's pointwise bound (``info["lower_bound"]``, a bound over every
    controller, often loose); ``(nan, None)`` without one."""
    best: tuple[float, str | None] = (math.nan, None)
    for r in rows:
        if r.design is None or r.regularized is not None or r.status not in ("ok", "far"):
            continue
        found = []
        if r.base_method in _LOWER_BOUND_METHODS and r.gamma_opt_accuracy is not None:
            found.append(r.gamma_claimed - r.gamma_opt_accuracy)
        pointwise = r.design.info.get("lower_bound")
        if isinstance(pointwise, (int, float)):
            found.append(float(pointwise))
        for b in found:
            if math.isfinite(b) and not b <= best[0]:
                best = (b, r.base_method)
    return best


def _with_gaps(rows: list[CompareRow], gap_flag: float) -> list[CompareRow]:
    """Each row's gap to :func:`lower_bound`; a verified row beyond ``gap_flag`` of a γ_opt
    bound (LMI or Riccati) is ``"far"`` (a pointwise bound alone flags nothing)."""
    bound, source = lower_bound(rows)
    if not (math.isfinite(bound) and bound > 0):
        return rows
    out = []
    for r in rows:
        gap = r.gamma_exact / bound - 1 if math.isfinite(r.gamma_exact) else math.nan
        r = dataclasses.replace(r, gap=gap)
        if (r.status == "ok" and r.regularized is None and gap > gap_flag
                and source in _LOWER_BOUND_METHODS):
            r = dataclasses.replace(r, status="far", reason=(
                f"exact norm {r.gamma_exact:.6g} is {100 * gap:.3g} % above the lower bound "
                f"{bound:.6g} of the optimum from {source} (flagged beyond "
                f"{100 * gap_flag:g} %)"))
        out.append(r)
    return out


def compare(problem_or_plant, methods: Sequence[str] = ("lmi", "youla", "riccati"), *,
            form: str | None = None, regularize: float | None = None,
            options: Mapping[str, Mapping[str, Any]] | None = None,
            strict: bool = False, gap_flag: float = GAP_FLAG) -> list[CompareRow]:
    """Design with each method and collect the comparable figures.

    Parameters
    ----------
    problem_or_plant : Problem or tuple
        A :class:`~lmi_gimc.problem.Problem`, designed by :func:`lmi_gimc.design_problem`
        (the GIMC Q-design plant when it has a K0, else the mixed-sensitivity plant; its
        ``[design]`` table applies), or ``(P, nmeas, ncon)``, designed by
        :func:`lmi_gimc.hinfsyn`.
    methods : sequence of str
        Names from :data:`lmi_gimc.synthesis.METHODS`, in the order of the rows.
    form : {"open", "closed"} or None
        GIMC Q-design form for a Problem (default from the problem, else ``"open"``).
    regularize : float or None
        ε > 0: when the Riccati method does not apply (a singular problem), add a row
        ``"riccati (regularized ε=…)"`` with the Riccati design of the regularised plant
        (see :func:`lmi_gimc.synthesis.riccati.hinfsyn_riccati`), right after the row that
        says why it does not apply. Its γ is that of the perturbed plant, an upper estimate
        of the singular infimum (it tends to it as ε → 0).
    options : dict of method to dict, optional
        Keyword options for each method, e.g. ``{"lmi": {"backoff": 0.02}}``.
    strict : bool
        Let unexpected (non-:class:`~lmi_gimc.errors.LmiGimcError`) exceptions of a method
        propagate instead of becoming a ``"failed"`` row.
    gap_flag : float
        A verified row whose exact norm lies more than this fraction above the best sound
        lower bound of the optimum (:func:`lower_bound`) gets status ``"far"``.

    Returns
    -------
    list of CompareRow
        One per method (plus the regularised Riccati row when asked for and relevant),
        each with its ``gap``.

    Raises
    ------
    OptionError
        An unknown method name, a bad ``regularize`` or ``gap_flag``, or a bad
        ``problem_or_plant``.
    ProblemError
        From building the generalized plant of a Problem.
    """
    methods = list(methods)
    options = dict(options or {})
    _check_arguments(methods, regularize, options)
    if not (isinstance(gap_flag, (int, float)) and gap_flag >= 0):
        raise OptionError(f"gap_flag must be a number >= 0, got {gap_flag!r}")
    design = _designer(problem_or_plant, form)
    rows: list[CompareRow] = []
    for method in methods:
        opts = dict(options.get(method, {}))
        row = _row(method, method, attempt(functools.partial(design, method, opts),
                                           strict=strict))
        rows.append(row)
        if method == "riccati" and regularize is not None and row.status == "not applicable":
            rows.append(_regularized_row(design, opts, float(regularize), strict))
    return _with_gaps(rows, gap_flag)


# --------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------
_COLUMNS = ("method", "status", "reason", "gamma_claimed", "gamma_opt_accuracy",
            "gamma_target", "gamma_exact", "gap", "stable", "order", "fastest_pole")


def compare_table(rows: Sequence[CompareRow]):
    """The rows as a :class:`pandas.DataFrame`, one row per method.

    Columns: ``method, status, reason, gamma_claimed, gamma_opt_accuracy, gamma_target,
    gamma_exact, stable, order, fastest_pole``, one column per condition figure that any
    row reports (NaN elsewhere), ``compile_time, solve_time, verify_time, total_time``
    (seconds), ``regularized``.
    """
    import pandas as pd

    cond_keys: list[str] = []
    for r in rows:
        for k in r.conditions:
            if k not in cond_keys:
                cond_keys.append(k)
    records = []
    for r in rows:
        rec: dict[str, Any] = {k: getattr(r, k) for k in _COLUMNS}
        for k in cond_keys:
            rec[k] = r.conditions.get(k, math.nan)
        for k in (*_TIMES, "total_time", "regularized"):
            rec[k] = getattr(r, k)
        records.append(rec)
    columns = [*_COLUMNS, *cond_keys, *_TIMES, "total_time", "regularized"]
    df = pd.DataFrame.from_records(records, columns=columns)
    df["stable"] = df["stable"].astype("boolean")
    df["order"] = df["order"].astype("Int64")
    for k in ("gamma_claimed", "gamma_opt_accuracy", "gamma_target", "gamma_exact",
              "fastest_pole", *cond_keys, *_TIMES, "total_time", "regularized"):
        df[k] = pd.to_numeric(df[k], errors="coerce").astype(float)
    return df


def _fmt(x, spec: str = ".6g") -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        if math.isnan(x):
            return "—"
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
    return format(x, spec)


def _gap_cell(gap: float) -> str:
    return f"{100 * gap:.2g} %" if math.isfinite(gap) else "—"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def rows_to_markdown(rows: Sequence[CompareRow]) -> str:
    """A markdown table of the rows, the reasons as a numbered list below it.

    γ values with 6 significant digits, times in milliseconds; ``—`` where a method gives
    no value.
    """
    head = ["method", "status", "γ claimed", "γ target", "γ exact (verified)", "gap", "stable",
            "order", "fastest pole [rad/s]", "conditioning", "compile [ms]", "solve [ms]",
            "verify [ms]", "total [ms]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    notes: list[str] = []

    def ms(x):
        return _fmt(x * 1e3 if isinstance(x, float) and math.isfinite(x) else x, ".1f")

    for r in rows:
        status = r.status
        if r.reason:
            notes.append(r.reason)
            status = f"{status} [{len(notes)}]"
        cond = ", ".join(f"{k}={_fmt(v, '.3g')}" for k, v in r.conditions.items()) or "—"
        cells = [r.method, status, _fmt(r.gamma_claimed), _fmt(r.gamma_target),
                 _fmt(r.gamma_exact), _gap_cell(r.gap), _fmt(r.stable), _fmt(r.order, "d"),
                 _fmt(r.fastest_pole, ".4g"), cond, ms(r.compile_time), ms(r.solve_time),
                 ms(r.verify_time), ms(r.total_time)]
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    if notes:
        lines.append("")
        lines.extend(f"{i}. {one_line(n)}" for i, n in enumerate(notes, 1))
    return "\n".join(lines) + "\n"
