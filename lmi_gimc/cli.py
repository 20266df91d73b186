"""The ``lmi-gimc`` command line: parses, calls the library, prints. Nothing else.

Exit codes
    0    success (``design``/``report``: the controller is verified; ``check``: every
         assumption holds)
    1    ``design``/``report``: the delivered controller is not verified; ``check``: at least
         one assumption fails (the Riccati method needs them all; the LMI method only the
         first two)
    2    bad usage or bad input (problem file, option value, an option the method does not
         take), or a library error (solver failure, method not applicable): one line on
         stderr
    3    internal error (a bug): one line; ``LMI_GIMC_TRACEBACK=1`` shows the traceback
    130  interrupted (Ctrl-C); a sweep says how many rows its results file keeps
    141  the output pipe was closed (e.g. ``lmi-gimc design … | head -4``)
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import math
import os
import re
import signal
import sys
import traceback
import warnings
from collections.abc import Sequence
from importlib import import_module
from pathlib import Path

from .errors import AssumptionError, LmiGimcError, ProblemError, SolverError

METHODS = ("lmi", "riccati", "youla")
#: Options of the synthesis methods the CLI offers (keyword = option name without "--").
METHOD_OPTIONS = ("backoff", "regularize")

_EPILOG = """exit codes: 0 success; 1 controller not verified (design, report) or an
assumption fails (check); 2 bad usage, bad input or a library error; 3 internal error;
130 interrupted; 141 output pipe closed"""


class UsageError(Exception):
    """A command line that cannot be run as given (exit 2, one line)."""


class _Interrupted(Exception):
    """Ctrl-C, with what was kept."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message):  # noqa: D102 - argparse's hook
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# --------------------------------------------------------------------------------------
# option values
# --------------------------------------------------------------------------------------
def _number(text: str, what: str, low: float, strict: bool) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if not math.isfinite(x) or x < low or (strict and x == low):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return x


def _positive(text: str) -> float:
    return _number(text, "a finite number > 0", 0.0, True)


def _nonnegative(text: str) -> float:
    return _number(text, "a finite number >= 0", 0.0, False)


def _count(low: int):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") \
                from None
        if n < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
        return n
    return parse


def _param_pair(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE, e.g. "
                                         "W2.constant=0.1")
    try:
        x = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: {value!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r}: the value must be finite")
    return name.strip(), x


def _prewarp(text: str):
    if text in ("peak", "none"):
        return None if text == "none" else "peak"
    return _number(text, "'peak', 'none' or a frequency > 0 in rad/s", 0.0, True)


# --------------------------------------------------------------------------------------
# the parser
# --------------------------------------------------------------------------------------
def _problem_args(p, *, form: bool = True, param: bool = True) -> None:
    p.add_argument("problem", help="problem file (TOML), e.g. problems/hydraulic_actuator.toml")
    if form:
        p.add_argument("--form", choices=("open", "closed"), default=None,
                       help="GIMC Q-design plant: outer loop open (paper, default) or closed; "
                            "only for problems with a [K0]")
    if param:
        p.add_argument("--param", action="append", metavar="NAME=VALUE", type=_param_pair,
                       help="substitute a named parameter, e.g. W2.constant=0.1 (repeatable; "
                            "names in problems/SCHEMA.md)")


def _method_args(p, *, multi: bool) -> None:
    if multi:
        p.add_argument("--methods", nargs="+", choices=METHODS, default=None, metavar="METHOD",
                       help=f"synthesis methods, in the order of the rows ({', '.join(METHODS)})")
    else:
        p.add_argument("--method", choices=METHODS, default="lmi",
                       help="synthesis method: lmi (bounded-real LMIs, default), riccati "
                            "(Glover–Doyle reference, regular problems), youla (basis SOCP)")
    p.add_argument("--backoff", type=_nonnegative, default=None,
                   help="design at (1 + BACKOFF)·γ_opt (default 0.01); methods lmi, riccati")
    p.add_argument("--regularize", type=_positive, default=None, metavar="EPS",
                   help="Riccati on the openly regularised plant (ε·u added to z) where the "
                        "problem is singular; method riccati only")


def _export_args(p) -> None:
    p.add_argument("--dt", type=_positive, default=None, metavar="T",
                   help="also a discrete-time implementation of Q (K for a plain design) at "
                        "sample time T seconds, verified on the ZOH-sampled design plant")
    p.add_argument("--discretize", choices=("tustin", "zoh"), default=None,
                   help="with --dt: Tustin (default, prewarped) or zero-order hold")
    p.add_argument("--prewarp", type=_prewarp, default=None, metavar="W",
                   help="with --dt and Tustin: prewarping frequency in rad/s, 'peak' (default: "
                        "the closed-loop peak frequency) or 'none'")


def _add_design_commands(sub) -> None:
    p = sub.add_parser("design", help="design the controller and print the summary",
                       description="Design Q (GIMC problems) or K (plain mixed sensitivity), "
                                   "verify it and print its figures.", epilog=_EPILOG)
    _problem_args(p)
    _method_args(p, multi=False)
    _export_args(p)
    p.add_argument("--json", action="store_true",
                   help="machine-readable output, with the controller matrices")
    p.add_argument("--save", metavar="DIR", default=None,
                   help="write K (and Q) as .json, .npz and .mat, and manifest.json, into DIR")
    p.set_defaults(func=cmd_design, parser=p)

    p = sub.add_parser("report", help="write figures, controller files and report.md",
                       description="Design, analyse and write the report (GIMC: the paper's "
                                   "Figures 7–11 and Figures 12–14).", epilog=_EPILOG)
    _problem_args(p)
    _method_args(p, multi=False)
    _export_args(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--samples", type=_count(0), default=20,
                   help="Monte-Carlo perturbed plants for Figures 9–10 (default 20, SISO only)")
    p.set_defaults(func=cmd_report, parser=p)


def _add_analysis_commands(sub) -> None:
    p = sub.add_parser("check", help="validate a problem and check the H∞ assumptions",
                       description="Exit 1 when an assumption fails.", epilog=_EPILOG)
    _problem_args(p)
    p.set_defaults(func=cmd_check, parser=p)

    p = sub.add_parser("compare", help="compare synthesis methods side by side", epilog=_EPILOG)
    _problem_args(p)
    _method_args(p, multi=True)
    p.add_argument("--json", action="store_true", help="JSON instead of a markdown table")
    p.set_defaults(func=cmd_compare, parser=p)

    p = sub.add_parser("sweep", help="sweep weight/K0 parameters into a resumable table",
                       epilog=_EPILOG)
    p.add_argument("problem", help="problem file (TOML)")
    p.add_argument("--param", action="append", metavar="NAME=SPEC",
                   help="axis, e.g. W1.dc_gain=10:1000:log7 or W3.corner=20,50 (repeatable; "
                        "default: the file's [[sweep]] tables)")
    _method_args(p, multi=True)
    p.add_argument("--form", choices=("open", "closed"), default=None,
                   help="GIMC Q-design plant form; only for problems with a [K0]")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="results file (.csv or .parquet), written row by row; rerun the same "
                        "command to resume")
    p.add_argument("--executor", choices=("local", "dask", "serial"), default="local",
                   help="local processes (default), a Dask cluster, or this process")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://host:8786 (with --executor dask; "
                        "default: a local Dask cluster)")
    p.add_argument("--workers", type=_count(1), default=None,
                   help="worker processes (local and dask executors; default: all cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--figure", default=None, metavar="FILE",
                   help="also draw the sweep against its one axis into FILE (.png, .pdf, "
                        ".svg): for a GIMC problem rejection, ‖W_Δ T‖∞ and ‖T_ud‖∞, else γ")
    p.set_defaults(func=cmd_sweep, parser=p)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(prog="lmi-gimc", epilog=_EPILOG,
                     description="Robust GIMC controller design by convex optimisation (LMI, "
                                 "Youla SOCP, Riccati reference).")
    parser.add_argument("--version", action="version", version=f"lmi-gimc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_design_commands(sub)
    _add_analysis_commands(sub)
    return parser


# --------------------------------------------------------------------------------------
# options against methods
# --------------------------------------------------------------------------------------
def methods_taking(option: str) -> tuple[str, ...]:
    """The synthesis methods whose function has the keyword ``option``."""
    from .synthesis import METHODS as REGISTRY

    out = []
    for name, (module, func) in REGISTRY.items():
        if option in inspect.signature(getattr(import_module(module), func)).parameters:
            out.append(name)
    return tuple(out)


def _refusal(option: str, takers: Sequence[str], methods: Sequence[str]) -> UsageError:
    which = "--method " + methods[0] if len(methods) == 1 else "--methods " + " ".join(methods)
    return UsageError(f"--{option} is taken by method(s) {', '.join(takers)}, not by {which}")


def _method_options(args, methods: Sequence[str]) -> dict[str, dict]:
    """Per-method keyword options; refuses an option no chosen method takes."""
    options: dict[str, dict] = {m: {} for m in methods}
    for option in METHOD_OPTIONS:
        value = getattr(args, option, None)
        if value is None:
            continue
        takers = methods_taking(option)
        chosen = [m for m in methods if m in takers]
        if not chosen:
            raise _refusal(option, takers, methods)
        if len(chosen) < len(methods):
            others = ", ".join(m for m in methods if m not in chosen)
            warnings.warn(f"--{option} applies to {', '.join(chosen)} only, not to {others}",
                          UserWarning, stacklevel=2)
        for m in chosen:
            options[m][option] = value
    return options


def _check_export_args(args) -> None:
    if args.dt is None:
        for name in ("discretize", "prewarp"):
            if getattr(args, name) is not None:
                raise UsageError(f"--{name} needs --dt")
    elif args.discretize == "zoh" and args.prewarp is not None:
        raise UsageError("--prewarp applies to --discretize tustin, not zoh")


def _load(args):
    from .problem import load_problem

    problem = load_problem(args.problem)
    params = dict(getattr(args, "param", None) or ())
    if params:
        problem = problem.with_params(params)
    if getattr(args, "form", None) is not None and problem.K0 is None:
        raise UsageError(f"--form applies to GIMC problems; {args.problem} has no [K0] "
                         "(a plain mixed-sensitivity problem)")
    return problem


def _design(args):
    from .pipeline import design_problem

    _check_export_args(args)
    options = _method_options(args, [args.method])[args.method]
    problem = _load(args)
    result = design_problem(problem, args.method, form=args.form, **options)
    discrete = None
    if args.dt is not None:
        from .export import discrete_implementation

        prewarp = "peak" if args.prewarp is None else args.prewarp
        discrete = discrete_implementation(result, args.dt, method=args.discretize or "tustin",
                                           prewarp=prewarp)
    return result, discrete


# --------------------------------------------------------------------------------------
# commands
# --------------------------------------------------------------------------------------
def cmd_design(args) -> int:
    from .export import export_design, statespace_to_dict
    from .report import format_summary

    result, discrete = _design(args)
    files = export_design(result, args.save, discrete=discrete) if args.save else []
    if args.json:
        data = result.summary()
        data["state_space"] = {"K": statespace_to_dict(result.design.controller)}
        if result.kind == "gimc":
            data["state_space"]["Q"] = statespace_to_dict(result.Q)
        if discrete is not None:
            data["state_space"][f"{discrete.name}_discrete"] = statespace_to_dict(
                discrete.system)
        data["discrete"] = None if discrete is None else discrete.to_dict()
        data["files"] = [str(f) for f in files]
        print(json.dumps(data, indent=2, default=str, ensure_ascii=False))
    else:
        print(format_summary(result, discrete))
    if files:
        print(f"wrote {len(files)} files in {args.save}: "
              + ", ".join(f.name for f in files), file=sys.stderr if args.json else sys.stdout)
    return 0 if result.design.verified else 1


def cmd_report(args) -> int:
    from .report import write_report

    result, discrete = _design(args)
    path = write_report(result, args.out, n_monte_carlo=args.samples,
                        substituted=dict(args.param or ()), discrete=discrete)
    print(f"wrote {path}, its figures and the controller files in {path.parent}")
    return 0 if result.design.verified else 1


def cmd_check(args) -> int:
    from .assumptions import check_assumptions
    from .gimc_design import problem_plant

    problem = _load(args)
    P, nmeas, ncon, kind = problem_plant(problem, args.form)
    print(f"{problem.name}: {kind} plant, {P.nstates} states, nmeas={nmeas}, ncon={ncon}")
    results = check_assumptions(P, nmeas, ncon)
    for a in results:
        print(f"  {cli_text(str(a), one_line=False)}")
    failed = [a for a in results if not a.holds]
    if not failed:
        print("every assumption holds: all three methods apply")
        return 0
    needed = [a for a in failed if a.needed_by != "riccati"]
    print(f"{len(failed)} assumption(s) fail: " + (
        "no controller stabilises this plant" if needed else
        "the problem is singular; --method lmi (or youla) designs it, riccati needs "
        "--regularize EPS"))
    return 1


def _cli_reason(row, failed_names: list[str], problem_file: str) -> str | None:
    if row.status == "not applicable" and row.base_method == "riccati" and failed_names:
        return (f"riccati does not apply: {', '.join(failed_names)} fail(s) (lmi-gimc check "
                f"{problem_file} explains); --regularize EPS adds the openly regularised "
                "Riccati row")
    return None if row.reason is None else cli_text(row.reason)


def cmd_compare(args) -> int:
    from .assumptions import failed_assumptions
    from .compare import compare, rows_to_markdown
    from .gimc_design import problem_plant

    methods = list(args.methods or METHODS)
    if args.regularize is not None and "riccati" not in methods:  # compare's own option
        raise _refusal("regularize", ("riccati",), methods)
    options = _method_options(argparse.Namespace(backoff=args.backoff), methods)
    problem = _load(args)
    rows = compare(problem, methods=tuple(methods), form=args.form,
                   regularize=args.regularize, options=options)
    P, nmeas, ncon, _ = problem_plant(problem, args.form)
    failed = [a.name for a in failed_assumptions(P, nmeas, ncon, needed_by="riccati")]
    for r in rows:
        r.reason = _cli_reason(r, failed, args.problem)
    if args.json:
        print(json.dumps([r.to_dict() for r in rows], indent=2, default=str,
                         ensure_ascii=False))
    else:
        print(rows_to_markdown(rows), end="")
    return 0


def _rows_kept(out) -> str:
    from .sweep import read_results

    if out is None:
        return "no results file (--out), no row kept"
    path = Path(out)
    files = [path] if path.suffix.lower() == ".csv" else \
        [path, path.with_name(path.name + ".partial.csv")]
    keys: set[str] = set()
    for f in files:
        if f.exists() and f.stat().st_size > 0:
            try:
                keys.update(str(k) for k in read_results(f)["key"])
            except LmiGimcError:
                pass
    return f"{len(keys)} rows kept in {out}; rerun the same command to resume"


def _in_own_process_group(args) -> int | None:
    """Fork when this process is the command line itself: the child goes on (returns None)
    in a process group of its own, so the terminal's Ctrl-C reaches only the parent, which
    passes it on to the child alone; the parent returns the child's exit code.

    The sweep's worker processes belong to the child's group, so they never see Ctrl-C and
    never print a traceback of their own; the child stops them when it is interrupted.
    """
    if not getattr(args, "detach", False) or not hasattr(os, "fork"):
        return None
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        os.setpgid(0, 0)
        return None

    def relay(signum, frame):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGINT if signum == signal.SIGINT else signal.SIGTERM)

    previous = {s: signal.signal(s, relay) for s in (signal.SIGINT, signal.SIGTERM,
                                                     signal.SIGHUP)}
    try:
        _, status = os.waitpid(pid, 0)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    args.notes_printed = True  # by the child, which had a copy of them
    code = os.waitstatus_to_exitcode(status)
    return code if code >= 0 else 128 - code


def _stop_workers() -> None:
    """End the worker processes still running (their points are not recorded)."""
    import multiprocessing

    for child in multiprocessing.active_children():
        child.terminate()


def cmd_sweep(args) -> int:
    from .problem import load_problem
    from .sweep import parse_param_spec, run_sweep

    methods = list(args.methods or ["lmi"])
    if args.scheduler is not None and args.executor != "dask":
        raise UsageError("--scheduler needs --executor dask")
    if args.workers is not None and args.executor == "serial":
        raise UsageError("--workers is taken by the local and dask executors, not serial")
    options = {m: o for m, o in _method_options(args, methods).items() if o}
    problem = load_problem(args.problem)
    if args.form is not None and problem.K0 is None:
        raise UsageError(f"--form applies to GIMC problems; {args.problem} has no [K0]")
    axes = [parse_param_spec(s) for s in args.param] if args.param else None
    swept = [a.param for a in (axes or problem.sweep)]
    if args.figure is not None and len(swept) != 1:
        raise UsageError(f"--figure draws a sweep over one axis; this one has {len(swept)}")
    code = _in_own_process_group(args)
    if code is not None:
        return code
    try:
        table = run_sweep(problem, axes, methods=tuple(methods), out=args.out,
                          executor=args.executor, workers=args.workers,
                          scheduler=args.scheduler, progress=not args.no_progress,
                          form=args.form, options=options)
    except KeyboardInterrupt:
        _stop_workers()
        raise _Interrupted(_rows_kept(args.out)) from None
    cols = [c for c in ("method", "status", "gamma_exact") if c in table.columns]
    print(table[[*[a for a in table.columns if "." in a], *cols]].to_string(index=False))
    resumed, computed = table.attrs.get("resumed", 0), table.attrs.get("computed", 0)
    where = f" in {args.out}" if args.out else " (no --out: not kept)"
    print(f"{len(table)} rows{where}: {resumed} resumed, {computed} computed now")
    if args.figure is not None:
        _sweep_figure(table, swept[0], problem.K0 is not None, args.figure)
    return 0


def _sweep_figure(table, param: str, gimc: bool, path) -> None:
    import matplotlib.pyplot as plt

    from . import plotting

    fig = (plotting.plot_gimc_sweep(table, param) if gimc
           else plotting.plot_sweep_1d(table, param))
    try:
        fig.savefig(path, dpi=120)
    except (OSError, ValueError) as err:
        raise UsageError(f"--figure {path}: cannot write the figure ({err})") from err
    finally:
        plt.close(fig)
    print(f"figure written to {path}")


# --------------------------------------------------------------------------------------
# messages and the entry point
# --------------------------------------------------------------------------------------
_PYTHON_SPELLINGS = (
    (re.compile(r"method='(\w+)'"), r"--method \1"),
    (re.compile(r"regularize=(eps|ε)"), "--regularize EPS"),
    (re.compile(r"pass regularize="), "pass --regularize "),
    (re.compile(r" ?\(see info\['backoff_achieved'\]\)"), ""),
    (re.compile(r"a larger backoff"), "a larger --backoff"),
)


def cli_text(text: str, *, one_line: bool = True) -> str:
    """A library message with its Python spellings as command-line options (on one line
    unless ``one_line=False``)."""
    text = " ".join(str(text).split()) if one_line else str(text)
    for pattern, repl in _PYTHON_SPELLINGS:
        text = pattern.sub(repl, text)
    return text


def _error_text(err: LmiGimcError, args) -> str:
    if isinstance(err, AssumptionError) and err.assumptions:
        names = ", ".join(a.name for a in err.assumptions)
        return (f"--method {getattr(args, 'method', '?')} does not apply to {args.problem}: "
                f"{names} fail(s) (lmi-gimc check {args.problem} explains); use --method lmi, "
                "add a W2 weight, or --regularize EPS with --method riccati")
    text = " ".join(str(err).split())
    if isinstance(err, SolverError):
        if err.hint:
            text = text.replace(f". Try: {' '.join(str(err.hint).split())}", "")
        text = re.sub(r" \(solver report: \{[^}]*\}\)", "", text)
        return (f"{text}; try a larger --backoff, another --method, or data of a smaller "
                "numerical range")
    return cli_text(text)


def _notes(caught) -> list[str]:
    package = str(Path(__file__).resolve().parent)
    seen: list[str] = []
    for w in caught:
        ours = str(Path(w.filename).resolve()).startswith(package) or issubclass(
            w.category, UserWarning)
        if not ours or issubclass(w.category, (DeprecationWarning, FutureWarning)):
            continue
        text = cli_text(str(w.message).strip())
        if text not in seen:
            seen.append(text)
    return seen


def _run(args) -> int:
    prog = f"lmi-gimc {args.command}"
    try:
        return int(args.func(args))
    except UsageError as err:
        print(f"{prog}: error: {err} (see {prog} --help)", file=sys.stderr)
        return 2
    except ProblemError as err:
        print(f"lmi-gimc: error: {cli_text(str(err))}", file=sys.stderr)
        return 2
    except LmiGimcError as err:
        print(f"lmi-gimc: error: {_error_text(err, args)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise
    except OSError as err:  # an output file or directory that cannot be written
        where = f"{err.filename}: " if err.filename else ""
        print(f"lmi-gimc: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2


def _closed_pipe() -> int:
    """Point stdout at /dev/null so that the interpreter's final flush stays quiet."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    return 141


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring).

    ``argv=None`` (the program itself, arguments from ``sys.argv``) runs a sweep in a
    process group of its own (see :func:`_in_own_process_group`); given ``argv`` (a
    caller in Python) everything runs in this process.
    """
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as stop:  # usage errors, --help, --version
            return int(stop.code or 0) if not isinstance(stop.code, str) else 2
        args.detach = argv is None
        # Library and solver warnings are collected and printed once, as notes after the
        # output, instead of as tracebacks-with-source-lines in the middle of it.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = _run(args)
        sys.stdout.flush()
        for text in [] if getattr(args, "notes_printed", False) else _notes(caught):
            print(f"lmi-gimc: note: {text}", file=sys.stderr)
        return code
    except BrokenPipeError:
        return _closed_pipe()
    except (KeyboardInterrupt, _Interrupted) as err:
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # a second Ctrl-C ends the clean-up
        detail = f": {err}" if isinstance(err, _Interrupted) else ""
        print(f"lmi-gimc: interrupted{detail}", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - the CLI never shows a traceback unasked
        if os.environ.get("LMI_GIMC_TRACEBACK"):
            traceback.print_exc()
        print(f"lmi-gimc: internal error: {type(err).__name__}: {' '.join(str(err).split())} "
              "(a bug; LMI_GIMC_TRACEBACK=1 shows the traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
