"""Problem definitions: the data of a GIMC / mixed-sensitivity design, read from TOML.

A *problem* holds the nominal plant ``G_N``, an optional outer controller ``K0`` (negative
feedback ``u = K0 (r - y)``), optional mixed-sensitivity weights ``W1`` (on S), ``W2`` (on
the control signal, KS or Q-related R) and ``W3`` (on T), an optional multiplicative
uncertainty description, a simulation scenario, parameter sweeps, the values reported by
the source (``[paper]``, kept apart from the inputs) and free design options (``[design]``).

The schema is documented in ``problems/SCHEMA.md``. This module is pure data and
validation: it prints nothing, never evaluates text (TOML is read with :mod:`tomllib`), and
every failure is a :class:`~lmi_gimc.errors.ProblemError` that names the file, the key
(a dotted path such as ``W1.den`` or ``sweep[0].values``) and the cause. The contract of
:func:`load_problem`, :func:`problem_from_dict` and :meth:`Problem.with_params` is: *a valid
Problem is returned or a ProblemError is raised, never another exception*.

Conventions
-----------
* Coefficient lists are highest power first, as in :func:`control.tf`.
* All systems of one problem share the plant's time base (``dt = 0``: continuous).
* Poles of a transfer-function matrix are taken entry by entry, as written (no pole-zero
  cancellation): a weight is stable when every entry's denominator has its roots in the
  open left half-plane (inside the unit circle for discrete time).
* The plant may be unstable: GIMC then measures the residual of a left coprime
  factorisation (:mod:`lmi_gimc.coprime`) and needs a K0 that stabilises the plant.
  ``require_stable_plant = true`` demands a stable ``G_N`` (the paper's GIMC, whose
  internal model ``f = y - G_N u`` runs open loop).
"""

from __future__ import annotations

import dataclasses
import datetime
import difflib
import itertools
import math
import numbers
import tomllib
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from .errors import LmiGimcError, ProblemError
from .systems import ss_matrices, tf_to_statespace

__all__ = [
    "PARAMETERS",
    "Problem",
    "Scenario",
    "SweepAxis",
    "UncertaintySpec",
    "load_problem",
    "problem_from_dict",
]

# --------------------------------------------------------------------------------------
# schema constants
# --------------------------------------------------------------------------------------

_TOP_KEYS = (
    "name", "description", "source", "require_stable_plant", "plant", "K0",
    "W1", "W2", "W3", "uncertainty", "scenario", "sweep", "paper", "design",
)
_TF_KEYS = ("num", "den", "zeros", "poles", "gain", "matrix", "diag", "dt")
_SCENARIO_KEYS = (
    "horizon", "reference_time", "reference_amplitude", "disturbance_time",
    "disturbance_amplitude", "disturbance_at", "n_points", "noise_std",
)
_UNCERTAINTY_KEYS = ("kind", "bound", "weight")
_SWEEP_KEYS = ("param", "values", "start", "stop", "num", "scale")
_UNCERTAINTY_KINDS = ("multiplicative", "output_multiplicative")
_DISTURBANCE_AT = ("output", "input")
_SWEEP_SCALES = ("linear", "log")
_DESIGN_FORMS = ("open", "closed")
_YOULA_PROGRAMS = ("kyp", "grid")
_K0_FACTORS = ("identity", "coprime")
_WEIGHTS = ("W1", "W2", "W3")

_WEIGHT_OPS = ("scale", "dc_gain", "hf_gain", "corner", "constant")
_K0_OPS = ("gain", "zero")

#: Names accepted by :meth:`Problem.with_params` and ``[[sweep]] param``.
PARAMETERS: tuple[str, ...] = (
    *(f"{w}.{op}" for w in _WEIGHTS for op in _WEIGHT_OPS),
    *(f"K0.{op}" for op in _K0_OPS),
    "uncertainty.bound",
    "design.control_bound",
    "design.pole_radius",
)

_MAX_DEPTH = 32  # nesting of plain-data tables ([paper], [design])
_MAX_COEFFS = 256  # coefficients of one polynomial
_MAX_DIM = 16  # rows/columns of a transfer-function matrix
_MAX_SWEEP = 100_000  # values of one sweep axis
_MAX_POINTS = 10_000_000  # scenario.n_points
# Largest magnitude of an entry of a system's state-space realisation: beyond it the
# product of two entries (Gramians, Riccati and LMI terms, γ²) overflows double precision.
_MAX_MAGNITUDE = 1e150
_CONJ_TOL = 1e-9
_ILL_POSED_TOL = 1e-12


# --------------------------------------------------------------------------------------
# public data classes
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class UncertaintySpec:
    """Unstructured multiplicative uncertainty ``||Δ||∞ < bound``.

    Parameters
    ----------
    kind : str
        ``"multiplicative"``: ``G = G_N (I + W Δ)`` (input multiplicative; for SISO plants
        the seed paper's ``G = G_N (1 + Δ)``); ``"output_multiplicative"``:
        ``G = (I + W Δ) G_N``.
    bound : float
        Bound on ``||Δ||∞`` (strict), default 1.
    weight : control.TransferFunction or None
        Frequency weight ``W`` (``None`` means ``W = I``). SISO, or ``nu × nu``
        (multiplicative) / ``ny × ny`` (output multiplicative).
    """

    kind: str = "multiplicative"
    bound: float = 1.0
    weight: ct.TransferFunction | None = None


@dataclass(frozen=True)
class Scenario:
    """Time-domain simulation scenario (steps on reference and disturbance).

    Parameters
    ----------
    horizon : float
        Final time of the simulation (> 0).
    reference_time, reference_amplitude : float, float or tuple of float
        Step time in ``[0, horizon)`` and amplitude of the reference step; a tuple gives one
        amplitude per output, a number the same amplitude on every output.
    disturbance_time : float or None
        Step time of the disturbance in ``[0, horizon)``; ``None``: no disturbance.
    disturbance_amplitude : float or tuple of float
        Disturbance amplitude (a tuple: one per output, or per input for
        ``disturbance_at = "input"``).
    disturbance_at : str
        ``"output"`` (the seed paper's d, added to y) or ``"input"`` (added to u).
    n_points : int or None
        Number of time samples (>= 2); ``None`` lets the simulator choose.
    noise_std : float
        Standard deviation of white measurement noise (>= 0, 0 = none).
    """

    horizon: float = 10.0
    reference_time: float = 0.0
    reference_amplitude: float | tuple[float, ...] = 1.0
    disturbance_time: float | None = None
    disturbance_amplitude: float | tuple[float, ...] = 1.0
    disturbance_at: str = "output"
    n_points: int | None = None
    noise_std: float = 0.0

    def reference_vector(self, ny: int) -> np.ndarray:
        """Reference amplitude as a vector of length ``ny``."""
        return _amplitude_vector(self.reference_amplitude, ny)

    def disturbance_vector(self, n: int) -> np.ndarray:
        """Disturbance amplitude as a vector of length ``n`` (zeros without disturbance)."""
        if self.disturbance_time is None:
            return np.zeros(n)
        return _amplitude_vector(self.disturbance_amplitude, n)


@dataclass(frozen=True)
class SweepAxis:
    """One axis of a parameter sweep.

    Parameters
    ----------
    param : str
        A name from :data:`PARAMETERS`, e.g. ``"W1.dc_gain"``.
    values : tuple of float
        The values taken along the axis.
    scale : str
        ``"linear"`` or ``"log"`` (how the axis is best plotted; for ``start/stop/num`` in
        TOML also how the values were spaced).
    """

    param: str
    values: tuple[float, ...]
    scale: str = "linear"


def _amplitude_vector(amplitude, n: int) -> np.ndarray:
    if isinstance(amplitude, tuple):
        return np.asarray(amplitude, dtype=float)
    return np.full(n, float(amplitude))


@dataclass(frozen=True, eq=False, repr=False)
class Problem:
    """A validated design problem.

    Construct it with :func:`load_problem` or :func:`problem_from_dict`; direct
    construction runs the same validation (``__post_init__``) and raises
    :class:`~lmi_gimc.errors.ProblemError` when the data are inconsistent.

    Parameters
    ----------
    name, description, source : str
        Identification and provenance of the problem.
    plant : control.TransferFunction
        Nominal plant ``G_N`` (``ny × nu``), proper.
    K0 : control.TransferFunction or None
        Outer controller (``nu × ny``), proper, with negative feedback ``u = K0 (r - y)``;
        it must stabilise ``G_N``.
    W1, W2, W3 : control.TransferFunction or None
        Weights on S (``ny × ny``), on the control signal (``nu × nu``) and on T
        (``ny × ny``); SISO weights stand for ``w·I``. Proper and stable.
    uncertainty : UncertaintySpec or None
        Multiplicative uncertainty description.
    scenario : Scenario
        Time-domain scenario.
    sweep : tuple of SweepAxis
        Parameter sweep axes (Cartesian product, see :meth:`sweep_points`).
    paper : dict
        Values reported by the source (plain data, not used as inputs).
    design : dict
        Free design options (plain data); known keys: ``form`` (``"open"`` or
        ``"closed"``: design Q with the outer loop open or closed), ``method`` (str).
    path : str or None
        File the problem was read from.
    require_stable_plant : bool or None
        Demand a stable ``G_N``; ``None`` (default) resolves to ``False``.

    Notes
    -----
    Problems compare by identity. They pickle through :meth:`to_dict` (so they can be
    sent to worker processes) and are rebuilt, and re-validated, on unpickling.
    """

    name: str
    description: str
    source: str
    plant: ct.TransferFunction
    K0: ct.TransferFunction | None = None
    W1: ct.TransferFunction | None = None
    W2: ct.TransferFunction | None = None
    W3: ct.TransferFunction | None = None
    uncertainty: UncertaintySpec | None = None
    scenario: Scenario = field(default_factory=Scenario)
    sweep: tuple[SweepAxis, ...] = ()
    paper: dict = field(default_factory=dict)
    design: dict = field(default_factory=dict)
    path: str | None = None
    require_stable_plant: bool | None = None

    def __post_init__(self) -> None:
        with _contract(self.path, None):
            _Checker(self.path).check(self)

    # -- shape -------------------------------------------------------------------------

    @property
    def ny(self) -> int:
        """Number of plant outputs."""
        return int(self.plant.noutputs)

    @property
    def nu(self) -> int:
        """Number of plant inputs."""
        return int(self.plant.ninputs)

    @property
    def is_siso(self) -> bool:
        """True for a single-input single-output plant."""
        return self.ny == 1 and self.nu == 1

    @property
    def dt(self) -> float:
        """Time base of the problem: 0 for continuous time, else the sampling time."""
        return _dt_number(self.plant)

    @property
    def k0_coprime(self) -> bool:
        """GIMC implements K0 from its coprime factors (``[design] k0_factors =
        "coprime"``; default ``"identity"``: ``Ṽ = I``, ``Ũ = K0``)."""
        return self.design.get("k0_factors", "identity") == "coprime"

    # -- parameters --------------------------------------------------------------------

    def with_params(self, params: Mapping[str, float]) -> Problem:
        """Return a new Problem with named parameters set.

        Parameters
        ----------
        params : mapping of str to float
            Names from :data:`PARAMETERS`, applied in the mapping's order:

            ``Wk.scale``
                multiply ``Wk`` by the value (nonzero);
            ``Wk.dc_gain``
                rescale ``Wk`` so that ``|Wk(0)|`` equals the value (> 0);
            ``Wk.hf_gain``
                rescale so that ``|Wk(j∞)|`` equals the value (> 0; ``Wk`` biproper);
            ``Wk.corner``
                frequency-scale ``Wk(s) -> Wk(s·ω_old/ω_new)`` so that its corner becomes
                the value (> 0); the *corner* is the geometric mean of the magnitudes of the
                nonzero poles and zeros, so all poles and zeros move by the same factor
                while the DC and high-frequency gains are kept (continuous time only);
            ``Wk.constant``
                replace ``Wk`` by the constant value (times I);
            ``K0.gain``
                multiply ``K0`` by the value (nonzero; a relative factor, nominal 1);
            ``K0.zero``
                for a PI ``K0 = k (s + z)/s`` set ``z``;
            ``uncertainty.bound``
                set the bound on ``||Δ||∞`` (> 0);
            ``design.control_bound``, ``design.pole_radius``
                set that robust-design constraint of ``[design]`` (> 0): the sweep axes
                of the robustness/effort trade-off.

            ``dc_gain``, ``hf_gain`` and ``corner`` apply to SISO weights, and entry by
            entry to diagonal weights.

        Returns
        -------
        Problem
            A new, re-validated problem: one point, so its ``sweep`` is empty (every other
            field, including ``paper`` and ``design``, is kept). To sweep around the new
            problem, ``dataclasses.replace(new, sweep=old.sweep)``.

        Raises
        ------
        ProblemError
            Unknown name (with a did-you-mean suggestion), a value out of range, a parameter
            that does not apply, or a resulting problem that is invalid (e.g. ``K0`` no
            longer stabilising the plant).
        """
        with _contract(self.path, None):
            if not isinstance(params, Mapping):
                raise ProblemError(
                    f"params must be a mapping of names to numbers, got {_describe(params)}",
                    file=self.path,
                )
            fields = _param_fields(self)
            for name, value in params.items():
                _apply_param(fields, name, value, key=str(name), file=self.path, dt=self.dt)
            try:
                return dataclasses.replace(self, sweep=(), **fields)
            except ProblemError as err:
                shown = ", ".join(f"{k}={v!r}" for k, v in params.items())
                raise ProblemError(
                    f"{err.cause} (after setting {shown})", file=self.path, key=err.key
                ) from err

    def param_value(self, name: str) -> float:
        """Current value of a named parameter (multipliers ``scale``/``gain`` give 1.0).

        Raises
        ------
        ProblemError
            Unknown name, a target that is absent, or a value that is not defined (e.g.
            ``Wk.constant`` of a dynamic weight, diagonal entries that differ).
        """
        with _contract(self.path, str(name)):
            return _param_value(self, name, self.path)

    def sweep_points(self) -> list[dict[str, float]]:
        """All points of the sweep (Cartesian product of the axes, first axis slowest)."""
        if not self.sweep:
            return []
        names = [axis.param for axis in self.sweep]
        return [dict(zip(names, combo, strict=True))
                for combo in itertools.product(*(axis.values for axis in self.sweep))]

    # -- serialisation -----------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form in the TOML schema (``problem_from_dict`` rebuilds the problem).

        Transfer functions are written as ``{num, den}`` coefficient lists (matrices for
        MIMO); ``path`` is not included (pass it as ``file=`` when rebuilding).
        """
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "require_stable_plant": bool(self.require_stable_plant),
            "plant": _tf_to_spec(self.plant),
        }
        for key in ("K0", "W1", "W2", "W3"):
            tf = getattr(self, key)
            if tf is not None:
                out[key] = _tf_to_spec(tf)
        if self.uncertainty is not None:
            unc: dict[str, Any] = {"kind": self.uncertainty.kind,
                                   "bound": float(self.uncertainty.bound)}
            if self.uncertainty.weight is not None:
                unc["weight"] = _tf_to_spec(self.uncertainty.weight)
            out["uncertainty"] = unc
        out["scenario"] = _scenario_to_dict(self.scenario)
        if self.sweep:
            out["sweep"] = [{"param": a.param, "values": [float(v) for v in a.values],
                             "scale": a.scale} for a in self.sweep]
        out["paper"] = _copy_plain(self.paper)
        out["design"] = _copy_plain(self.design)
        return out

    def __reduce__(self):
        return (_problem_from_state, (self.to_dict(), self.path))

    def __repr__(self) -> str:
        def shape(tf):
            return "None" if tf is None else f"{tf.noutputs}x{tf.ninputs}"

        return (
            f"Problem(name={self.name!r}, plant={shape(self.plant)}, K0={shape(self.K0)}, "
            f"W1={shape(self.W1)}, W2={shape(self.W2)}, W3={shape(self.W3)}, "
            f"uncertainty={'yes' if self.uncertainty else 'no'}, sweep={len(self.sweep)} "
            f"axes, path={self.path!r})"
        )


def _problem_from_state(data: dict, path: str | None) -> Problem:
    return problem_from_dict(data, file=path)


# --------------------------------------------------------------------------------------
# public loaders
# --------------------------------------------------------------------------------------


def load_problem(path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file following ``problems/SCHEMA.md``.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemError
        For an unreadable file, a TOML syntax error, or any invalid content; the message
        names the file, the key and the cause.
    """
    try:
        file = str(path)
        raw = Path(path).read_bytes()
    except (OSError, TypeError, ValueError) as err:
        raise ProblemError(f"cannot read problem file: {err}", file=_safe_str(path)) from err
    with _contract(file, None):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise ProblemError(f"file is not valid UTF-8: {err}", file=file) from err
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ProblemError(f"TOML syntax error: {err}", file=file) from err
        except RecursionError as err:
            raise ProblemError("TOML structure is nested too deeply", file=file) from err
        return _Parser(file).problem(data)


def problem_from_dict(data: Mapping[str, Any], *, file: str | None = None) -> Problem:
    """Validate plain data (as read from TOML) and build a :class:`Problem`.

    Parameters
    ----------
    data : mapping
        The problem in the TOML schema (see ``problems/SCHEMA.md``).
    file : str, optional
        Name used in error messages and stored as :attr:`Problem.path`.

    Raises
    ------
    ProblemError
        For any invalid content.
    """
    file = None if file is None else _safe_str(file)
    with _contract(file, None):
        return _Parser(file).problem(data)


# --------------------------------------------------------------------------------------
# error helpers
# --------------------------------------------------------------------------------------


def _safe_str(obj) -> str:
    try:
        return str(obj)
    except Exception:  # noqa: BLE001 - a str() that fails must not escape
        return "<unprintable>"


def _describe(value) -> str:
    """Short description of a value for messages: type and truncated repr."""
    kind = {bool: "a boolean", str: "a string", list: "a list", tuple: "a list",
            dict: "a table"}.get(type(value))
    if kind is None:
        tname = type(value).__name__
        article = "an" if tname[:1].lower() in "aeiou" else "a"
        kind = "a table" if isinstance(value, Mapping) else f"{article} {tname}"
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001
        text = "?"
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{kind} ({text})"


#: what bad data can raise inside numpy, scipy and python-control; anything else is a
#: defect of this module and propagates as itself
_DATA_ERRORS = (ValueError, TypeError, ArithmeticError, np.linalg.LinAlgError,
                LmiGimcError)


@contextmanager
def _contract(file: str | None, key: str | None) -> Iterator[None]:
    """Silence warnings and turn the errors bad data causes into a ProblemError."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            yield
    except ProblemError:
        raise
    except RecursionError as err:
        raise ProblemError("structure is nested too deeply", file=file, key=key) from err
    except _DATA_ERRORS as err:
        raise ProblemError(
            f"invalid value ({type(err).__name__}: {_safe_str(err)[:200]})", file=file, key=key
        ) from err


def _did_you_mean(word: str, choices: Sequence[str]) -> str:
    lower = {c.lower(): c for c in choices}
    if word.lower() in lower:
        return f"; did you mean '{lower[word.lower()]}'?"
    match = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{match[0]}'?" if match else ""


def _join(parent: str, child: str) -> str:
    return f"{parent}.{child}" if parent else child


# --------------------------------------------------------------------------------------
# polynomial / transfer-function helpers
# --------------------------------------------------------------------------------------


def _trim(p) -> np.ndarray:
    """Float coefficient array without leading zeros (the zero polynomial is ``[0.]``)."""
    p = np.trim_zeros(np.atleast_1d(np.asarray(p, dtype=float)), "f")
    return p if p.size else np.zeros(1)


def _deg(p: np.ndarray) -> int:
    """Degree of a trimmed polynomial (-1 for the zero polynomial)."""
    return -1 if (p.size == 1 and p[0] == 0) else p.size - 1


def _is_zero(p: np.ndarray) -> bool:
    return not np.any(p)


def _entries(tf: ct.TransferFunction) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    return [[(_trim(tf.num[i][j]), _trim(tf.den[i][j])) for j in range(tf.ninputs)]
            for i in range(tf.noutputs)]


def _make_tf(entries: list[list[tuple[np.ndarray, np.ndarray]]], dt) -> ct.TransferFunction:
    nums = [[_trim(n) for n, _ in row] for row in entries]
    dens = [[_trim(d) for _, d in row] for row in entries]
    for row in nums + dens:
        for p in row:
            if not np.all(np.isfinite(p)):
                raise ValueError("coefficients are not finite (overflow)")
    return ct.tf(nums, dens, 0 if dt is None else dt)


def _dt_number(tf) -> float:
    dt = tf.dt
    if dt is None or dt is False:
        return 0.0
    if dt is True:
        return True  # type: ignore[return-value]  # unspecified sampling time
    return float(dt)


def _continuous(dt) -> bool:
    return dt is None or (dt is not True and float(dt) == 0.0)


def _unstable(roots: np.ndarray, continuous: bool) -> np.ndarray:
    roots = np.asarray(roots, dtype=complex)
    if continuous:
        return roots[~(roots.real < 0)]
    return roots[~(np.abs(roots) < 1)]


def _fmt_roots(roots) -> str:
    parts = []
    for z in np.atleast_1d(roots)[:12]:
        z = complex(z)
        parts.append(f"{z.real:.4g}{z.imag:+.4g}j" if z.imag else f"{z.real:.4g}")
    more = ", ..." if np.size(roots) > 12 else ""
    return "[" + ", ".join(parts) + more + "]"


def _entry_label(tf, i: int, j: int) -> str:
    return "" if (tf.noutputs == 1 and tf.ninputs == 1) else f" entry ({i},{j})"


def _entry_poles(tf) -> Iterator[tuple[int, int, np.ndarray]]:
    """Roots of each entry's denominator (entries with a zero numerator are skipped)."""
    for i, row in enumerate(_entries(tf)):
        for j, (num, den) in enumerate(row):
            if not _is_zero(num) and den.size > 1:
                yield i, j, np.roots(den)


def _tf_to_spec(tf: ct.TransferFunction) -> dict[str, Any]:
    entries = _entries(tf)
    if tf.noutputs == 1 and tf.ninputs == 1:
        num, den = entries[0][0]
        spec: dict[str, Any] = {"num": num.tolist(), "den": den.tolist()}
    else:
        spec = {"num": [[n.tolist() for n, _ in row] for row in entries],
                "den": [[d.tolist() for _, d in row] for row in entries]}
    dt = _dt_number(tf)
    if dt is True or dt:
        spec["dt"] = float(dt) if dt is not True else 1.0
    return spec


def _scenario_to_dict(sc: Scenario) -> dict[str, Any]:
    def amp(a):
        return [float(x) for x in a] if isinstance(a, tuple) else float(a)

    out: dict[str, Any] = {
        "horizon": float(sc.horizon),
        "reference_time": float(sc.reference_time),
        "reference_amplitude": amp(sc.reference_amplitude),
        "disturbance_at": sc.disturbance_at,
        "noise_std": float(sc.noise_std),
    }
    if sc.disturbance_time is not None:
        out["disturbance_time"] = float(sc.disturbance_time)
        out["disturbance_amplitude"] = amp(sc.disturbance_amplitude)
    if sc.n_points is not None:
        out["n_points"] = int(sc.n_points)
    return out


_PLAIN_SCALARS = (str, bool, int, float, datetime.datetime, datetime.date, datetime.time)


def _copy_plain(value, depth: int = 0):
    """Deep copy of plain data (tables as dict, arrays as list)."""
    if depth > _MAX_DEPTH:
        raise ValueError("nested too deeply")
    if isinstance(value, Mapping):
        return {str(k): _copy_plain(v, depth + 1) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_copy_plain(v, depth + 1) for v in value]
    return value


# --------------------------------------------------------------------------------------
# realisation (MIMO stability check without slycot)
# --------------------------------------------------------------------------------------


def _closed_loop_poles(plant, K0) -> np.ndarray:
    """Poles of the loop ``u = K0 (r - y)``, ``y = G u`` (raises ValueError if ill-posed)."""
    if plant.noutputs == 1 and plant.ninputs == 1:
        (ng, dg), = _entries(plant)[0]
        (nk, dk), = _entries(K0)[0]
        full = np.polymul(dg, dk)
        char = np.polyadd(full, np.polymul(ng, nk))
        if char.size < full.size:  # pad to full length so the leading term can be read
            char = np.concatenate([np.zeros(full.size - char.size), char])
        scale = max(np.max(np.abs(full)), 1e-300)
        if abs(char[0]) <= _ILL_POSED_TOL * scale:
            raise _IllPosed("1 + G_N(∞) K0(∞) = 0")
        char = _trim(char)
        if not np.all(np.isfinite(char)):
            raise ValueError("closed-loop characteristic polynomial overflows")
        return np.roots(char) if char.size > 1 else np.zeros(0, dtype=complex)
    Ag, Bg, Cg, Dg = ss_matrices(tf_to_statespace(plant))
    Ak, Bk, Ck, Dk = ss_matrices(tf_to_statespace(K0))
    nu = plant.ninputs
    E = np.eye(nu) + Dk @ Dg
    if np.linalg.cond(E) > 1.0 / _ILL_POSED_TOL:
        raise _IllPosed("I + K0(∞) G_N(∞) is singular")
    Ei = np.linalg.inv(E)
    Ux = -Ei @ Dk @ Cg  # u = Ux xg + Uk xk   (r = 0)
    Uk = Ei @ Ck
    Yx = Cg + Dg @ Ux  # y = Yx xg + Yk xk
    Yk = Dg @ Uk
    A = np.block([[Ag + Bg @ Ux, Bg @ Uk], [-Bk @ Yx, Ak - Bk @ Yk]])
    return np.linalg.eigvals(A) if A.size else np.zeros(0, dtype=complex)


class _IllPosed(ValueError):
    pass


# --------------------------------------------------------------------------------------
# parser: plain data -> objects (types, coefficients, keys)
# --------------------------------------------------------------------------------------


class _Reporter:
    """Errors of one file: ``fail`` builds a ProblemError, ``guard`` keeps the contract
    (anything raised inside becomes a ProblemError naming the key)."""

    def __init__(self, file: str | None):
        self.file = file

    def fail(self, key: str | None, message: str) -> ProblemError:
        return ProblemError(message, file=self.file, key=key)

    @contextmanager
    def guard(self, key: str) -> Iterator[None]:
        with _contract(self.file, key):
            yield


class _Parser(_Reporter):
    """Converts the TOML data to objects, checking types and coefficients."""

    # -- generic values ----------------------------------------------------------------

    def table(self, value, key: str) -> Mapping:
        if not isinstance(value, Mapping):
            raise self.fail(key, f"expected a table, got {_describe(value)}")
        return value

    def check_keys(self, table: Mapping, allowed: Sequence[str], key: str) -> None:
        where = f"[{key}]" if key else "the top level"
        for k in table:
            if not isinstance(k, str):
                raise self.fail(key or None, f"keys must be strings, got {_describe(k)}")
            if k not in allowed:
                raise self.fail(
                    _join(key, k),
                    f"unknown key '{k}' in {where}{_did_you_mean(k, allowed)} "
                    f"(allowed: {', '.join(allowed)})",
                )

    def number(self, value, key: str, what: str = "a number", where: str = "") -> float:
        prefix = f"{where}: " if where else ""
        if isinstance(value, bool | np.bool_):
            raise self.fail(key, f"{prefix}expected {what}, got a boolean ({value!r}); "
                                 "booleans are not numbers")
        if not isinstance(value, numbers.Real):
            raise self.fail(key, f"{prefix}expected {what}, got {_describe(value)}")
        try:
            x = float(value)
        except (OverflowError, ValueError, TypeError) as err:
            raise self.fail(key, f"{prefix}not a finite number ({err})") from err
        if not math.isfinite(x):
            raise self.fail(key, f"{prefix}expected a finite number, got {x}")
        return x

    def integer(self, value, key: str) -> int:
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
            raise self.fail(key, f"expected an integer, got {_describe(value)}")
        return int(value)

    def string(self, value, key: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"expected a string, got {_describe(value)}")
        return value

    def choice(self, value, key: str, choices: Sequence[str]) -> str:
        text = self.string(value, key)
        if text not in choices:
            raise self.fail(key, f"must be one of {', '.join(map(repr, choices))}, got "
                                 f"{text!r}{_did_you_mean(text, choices)}")
        return text

    def boolean(self, value, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {_describe(value)}")
        return value

    def plain(self, value, key: str, depth: int = 0):
        """Check and copy plain TOML data (for [paper] and [design])."""
        if depth > _MAX_DEPTH:
            raise self.fail(key, f"nested more than {_MAX_DEPTH} levels deep")
        if isinstance(value, Mapping):
            out = {}
            for k, v in value.items():
                if not isinstance(k, str):
                    raise self.fail(key, f"keys must be strings, got {_describe(k)}")
                out[k] = self.plain(v, _join(key, k), depth + 1)
            return out
        if isinstance(value, list | tuple):
            return [self.plain(v, f"{key}[{i}]", depth + 1) for i, v in enumerate(value)]
        if isinstance(value, _PLAIN_SCALARS):
            return value
        raise self.fail(key, f"expected plain data (string, number, boolean, date, list or "
                             f"table), got {_describe(value)}")

    # -- polynomials -------------------------------------------------------------------

    def coeffs(self, value, key: str) -> np.ndarray:
        if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
            value = [value]
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if not isinstance(value, list | tuple):
            raise self.fail(key, f"expected a list of coefficients, got {_describe(value)}")
        if not value:
            raise self.fail(key, "coefficient list is empty")
        if len(value) > _MAX_COEFFS:
            raise self.fail(key, f"more than {_MAX_COEFFS} coefficients")
        out = np.array([self.number(v, key, "a number", where=f"coefficient {i}")
                        for i, v in enumerate(value)], dtype=float)
        return _trim(out)

    def roots(self, value, key: str) -> np.ndarray:
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if not isinstance(value, list | tuple):
            raise self.fail(key, f"expected a list of roots, got {_describe(value)}")
        if len(value) > _MAX_COEFFS:
            raise self.fail(key, f"more than {_MAX_COEFFS} roots")
        out = []
        for i, r in enumerate(value):
            where = f"root {i}"
            if isinstance(r, str):
                raise self.fail(key, f"{where}: complex roots must be [re, im] pairs of "
                                     f"numbers, not strings (got {r!r})")
            if isinstance(r, list | tuple):
                if len(r) != 2:
                    raise self.fail(key, f"{where}: a complex root is a pair [re, im], got "
                                         f"{len(r)} elements")
                re = self.number(r[0], key, where=f"{where} (real part)")
                im = self.number(r[1], key, where=f"{where} (imaginary part)")
                out.append(complex(re, im))
            else:
                out.append(complex(self.number(r, key, where=where), 0.0))
        roots = np.array(out, dtype=complex)
        self.check_conjugates(roots, key)
        return roots

    def check_conjugates(self, roots: np.ndarray, key: str) -> None:
        upper = [z for z in roots if z.imag > 0]
        lower = [z for z in roots if z.imag < 0]
        for z in upper:
            tol = _CONJ_TOL * max(1.0, abs(z))
            match = next((k for k, w in enumerate(lower) if abs(w - z.conjugate()) <= tol),
                         None)
            if match is None:
                raise self.fail(key, f"complex root [{z.real:g}, {z.imag:g}] has no conjugate "
                                     f"[{z.real:g}, {-z.imag:g}]; conjugates must be listed")
            lower.pop(match)
        if lower:
            z = lower[0]
            raise self.fail(key, f"complex root [{z.real:g}, {z.imag:g}] has no conjugate "
                                 f"[{z.real:g}, {-z.imag:g}]; conjugates must be listed")

    # -- transfer functions ------------------------------------------------------------

    def tf(self, value, key: str, dt: float | None) -> ct.TransferFunction:
        """Parse a transfer-function spec; ``dt`` is the problem's (None: take the spec's)."""
        entries, spec_dt = self.tf_entries(value, key, allow_mimo=True)
        dt = self.resolve_dt(spec_dt, dt, key)
        with self.guard(key):
            return _make_tf(entries, dt)

    def resolve_dt(self, spec_dt: float | None, dt: float | None, key: str) -> float:
        if spec_dt is None:
            return 0.0 if dt is None else dt
        if dt is not None and spec_dt != dt:
            raise self.fail(_join(key, "dt"), f"dt = {spec_dt:g} differs from the plant's "
                                              f"dt = {dt:g}; all systems share one time base")
        return spec_dt

    def tf_entries(self, value, key: str, *, allow_mimo: bool):
        """Return ``(entries, dt)``: a matrix of (num, den) pairs and the spec's dt."""
        if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
            return [[(np.array([self.number(value, key)]), np.ones(1))]], None
        if not isinstance(value, Mapping):
            hint = ("; for a matrix write matrix = [[...], [...]]"
                    if isinstance(value, list | tuple) else "")
            raise self.fail(key, "expected a transfer function (a number or a table with "
                                 f"num/den, zeros/poles/gain, matrix or diag), got "
                                 f"{_describe(value)}{hint}")
        self.check_keys(value, _TF_KEYS, key)
        spec_dt = None
        if "dt" in value:
            spec_dt = self.number(value["dt"], _join(key, "dt"), "a sampling time")
            if spec_dt < 0:
                raise self.fail(_join(key, "dt"), f"must be >= 0 (0: continuous), got "
                                                  f"{spec_dt:g}")
        forms = [name for name, keys in (("num/den", ("num", "den")),
                                         ("zeros/poles/gain", ("zeros", "poles", "gain")),
                                         ("matrix", ("matrix",)), ("diag", ("diag",)))
                 if any(k in value for k in keys)]
        if not forms:
            raise self.fail(key, "missing num/den (or zeros/poles/gain, matrix, diag)")
        if len(forms) > 1:
            raise self.fail(key, f"mixes the forms {' and '.join(forms)}; use one of them")
        form = forms[0]
        if form != "num/den" and form != "zeros/poles/gain" and not allow_mimo:
            raise self.fail(key, f"a matrix entry must be SISO, got a {form} spec")
        if form == "num/den":
            entries = self.numden(value, key, allow_mimo)
        elif form == "zeros/poles/gain":
            entries = [[self.zpk(value, key)]]
        else:
            entries, inner_dt = self.matrix(value[form], _join(key, form), form == "diag")
            if inner_dt is not None:
                spec_dt = self.resolve_dt(inner_dt, spec_dt, key)
        return entries, spec_dt

    def numden(self, table: Mapping, key: str, allow_mimo: bool):
        for k in ("num", "den"):
            if k not in table:
                raise self.fail(_join(key, k), f"missing required key '{k}' (both num and "
                                               "den are needed)")
        knum, kden = _join(key, "num"), _join(key, "den")
        num, den = table["num"], table["den"]
        if _is_matrix_of_lists(num):
            if not allow_mimo:
                raise self.fail(knum, "a matrix entry must be SISO (a coefficient list)")
            nums = self.poly_matrix(num, knum)
            rows, cols = len(nums), len(nums[0])
            if _is_matrix_of_lists(den):
                dens = self.poly_matrix(den, kden)
                if (len(dens), len(dens[0])) != (rows, cols):
                    raise self.fail(kden, f"is {len(dens)}x{len(dens[0])} but num is "
                                          f"{rows}x{cols}")
            else:
                common = self.coeffs(den, kden)
                dens = [[common] * cols for _ in range(rows)]
            for i in range(rows):
                for j in range(cols):
                    if _is_zero(dens[i][j]):
                        raise self.fail(kden, f"entry ({i},{j}): denominator is zero")
            return [[(nums[i][j], dens[i][j]) for j in range(cols)] for i in range(rows)]
        n = self.coeffs(num, knum)
        if _is_matrix_of_lists(den):
            raise self.fail(kden, "is a matrix but num is a single coefficient list")
        d = self.coeffs(den, kden)
        if _is_zero(d):
            raise self.fail(kden, "denominator is zero (all coefficients are 0)")
        return [[(n, d)]]

    def poly_matrix(self, value, key: str) -> list[list[np.ndarray]]:
        rows = self.matrix_shape(value, key)
        return [[self.coeffs(p, f"{key}[{i}][{j}]") for j, p in enumerate(row)]
                for i, row in enumerate(rows)]

    def matrix_shape(self, value, key: str) -> list[list]:
        if not isinstance(value, list | tuple) or not value:
            raise self.fail(key, f"expected a non-empty list of rows, got {_describe(value)}")
        if len(value) > _MAX_DIM:
            raise self.fail(key, f"more than {_MAX_DIM} rows")
        width = None
        for i, row in enumerate(value):
            if not isinstance(row, list | tuple) or not row:
                raise self.fail(f"{key}[{i}]", f"expected a non-empty row (list), got "
                                               f"{_describe(row)}")
            if len(row) > _MAX_DIM:
                raise self.fail(f"{key}[{i}]", f"more than {_MAX_DIM} columns")
            if width is None:
                width = len(row)
            elif len(row) != width:
                raise self.fail(f"{key}[{i}]", f"has {len(row)} entries but row 0 has {width}")
        return [list(row) for row in value]

    def zpk(self, table: Mapping, key: str) -> tuple[np.ndarray, np.ndarray]:
        zeros = self.roots(table.get("zeros", []), _join(key, "zeros"))
        poles = self.roots(table.get("poles", []), _join(key, "poles"))
        gain = self.number(table.get("gain", 1.0), _join(key, "gain"), "a gain")
        with self.guard(key):
            num = gain * np.real(np.poly(zeros)) if zeros.size else np.array([gain])
            den = np.real(np.poly(poles)) if poles.size else np.ones(1)
            if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
                raise self.fail(key, "polynomial coefficients overflow")
        return _trim(num), _trim(den)

    def matrix(self, value, key: str, diagonal: bool):
        if diagonal:
            if not isinstance(value, list | tuple) or not value:
                raise self.fail(key, f"expected a non-empty list of SISO specs, got "
                                     f"{_describe(value)}")
            if len(value) > _MAX_DIM:
                raise self.fail(key, f"more than {_MAX_DIM} entries")
            n = len(value)
            zero = (np.zeros(1), np.ones(1))
            entries = [[zero] * n for _ in range(n)]
            cells = [((i, i), value[i], f"{key}[{i}]") for i in range(n)]
        else:
            rows = self.matrix_shape(value, key)
            entries = [[None] * len(rows[0]) for _ in rows]
            cells = [((i, j), spec, f"{key}[{i}][{j}]")
                     for i, row in enumerate(rows) for j, spec in enumerate(row)]
        dt = None
        for (i, j), spec, k in cells:
            sub, sub_dt = self.tf_entries(spec, k, allow_mimo=False)
            if sub_dt is not None:
                dt = self.resolve_dt(sub_dt, dt, k)
            entries[i][j] = sub[0][0]
        return entries, dt

    # -- sections ----------------------------------------------------------------------

    def problem(self, data) -> Problem:
        if not isinstance(data, Mapping):
            raise self.fail(None, f"problem data must be a table, got {_describe(data)}")
        self.check_keys(data, _TOP_KEYS, "")
        default_name = Path(self.file).stem if self.file else "unnamed"
        name = self.string(data.get("name", default_name), "name")
        description = self.string(data.get("description", ""), "description")
        source = self.string(data.get("source", ""), "source")
        if "plant" not in data:
            raise self.fail("plant", "missing required key 'plant' (the nominal plant G_N)")
        plant = self.tf(data["plant"], "plant", None)
        dt = _dt_number(plant)
        systems = {k: self.tf(data[k], k, dt) if k in data else None
                   for k in ("K0", "W1", "W2", "W3")}
        require = None
        if "require_stable_plant" in data:
            require = self.boolean(data["require_stable_plant"], "require_stable_plant")
        uncertainty = (self.uncertainty(data["uncertainty"], dt)
                       if "uncertainty" in data else None)
        scenario = self.scenario(data.get("scenario", {}))
        sweep = self.sweep(data.get("sweep", []))
        paper = self.plain(self.table(data.get("paper", {}), "paper"), "paper")
        design = self.plain(self.table(data.get("design", {}), "design"), "design")
        return Problem(name=name, description=description, source=source, plant=plant,
                       uncertainty=uncertainty, scenario=scenario, sweep=sweep, paper=paper,
                       design=design, path=self.file, require_stable_plant=require, **systems)

    def uncertainty(self, value, dt: float) -> UncertaintySpec:
        table = self.table(value, "uncertainty")
        self.check_keys(table, _UNCERTAINTY_KEYS, "uncertainty")
        kind = self.choice(table.get("kind", "multiplicative"), "uncertainty.kind",
                           _UNCERTAINTY_KINDS)
        if "bound" not in table and "weight" not in table:
            raise self.fail("uncertainty", "give a bound (||Δ||∞ < bound) and/or a weight")
        bound = self.number(table.get("bound", 1.0), "uncertainty.bound", "a bound")
        weight = (self.tf(table["weight"], "uncertainty.weight", dt)
                  if "weight" in table else None)
        return UncertaintySpec(kind=kind, bound=bound, weight=weight)

    def amplitude(self, value, key: str) -> float | tuple[float, ...]:
        if isinstance(value, list | tuple):
            if not value:
                raise self.fail(key, "amplitude list is empty")
            if len(value) > _MAX_DIM:
                raise self.fail(key, f"more than {_MAX_DIM} amplitudes")
            return tuple(self.number(v, key, where=f"element {i}") for i, v in enumerate(value))
        return self.number(value, key, "a number or a list of numbers")

    def scenario(self, value) -> Scenario:
        table = self.table(value, "scenario")
        self.check_keys(table, _SCENARIO_KEYS, "scenario")
        kw: dict[str, Any] = {}
        for k in ("horizon", "reference_time", "disturbance_time", "noise_std"):
            if k in table:
                kw[k] = self.number(table[k], f"scenario.{k}")
        for k in ("reference_amplitude", "disturbance_amplitude"):
            if k in table:
                kw[k] = self.amplitude(table[k], f"scenario.{k}")
        if "disturbance_amplitude" in table and "disturbance_time" not in table:
            raise self.fail("scenario.disturbance_amplitude",
                            "disturbance_amplitude is given without disturbance_time")
        if "disturbance_at" in table:
            kw["disturbance_at"] = self.choice(table["disturbance_at"],
                                               "scenario.disturbance_at", _DISTURBANCE_AT)
        if "n_points" in table:
            kw["n_points"] = self.integer(table["n_points"], "scenario.n_points")
        return Scenario(**kw)

    def sweep(self, value) -> tuple[SweepAxis, ...]:
        if not isinstance(value, list | tuple):
            raise self.fail("sweep", f"expected an array of tables ([[sweep]]), got "
                                     f"{_describe(value)}")
        return tuple(self.sweep_axis(v, f"sweep[{i}]") for i, v in enumerate(value))

    def sweep_axis(self, value, key: str) -> SweepAxis:
        table = self.table(value, key)
        self.check_keys(table, _SWEEP_KEYS, key)
        if "param" not in table:
            raise self.fail(_join(key, "param"), "missing required key 'param'")
        param = self.string(table["param"], _join(key, "param"))
        scale = self.choice(table.get("scale", "linear"), _join(key, "scale"), _SWEEP_SCALES)
        ranged = [k for k in ("start", "stop", "num") if k in table]
        if "values" in table:
            if ranged:
                raise self.fail(key, f"give either values or start/stop/num, not both "
                                     f"(found values and {', '.join(ranged)})")
            raw = table["values"]
            kv = _join(key, "values")
            if not isinstance(raw, list | tuple) or not raw:
                raise self.fail(kv, f"expected a non-empty list of numbers, got "
                                    f"{_describe(raw)}")
            if len(raw) > _MAX_SWEEP:
                raise self.fail(kv, f"more than {_MAX_SWEEP} values")
            values = tuple(self.number(v, kv, where=f"element {i}") for i, v in enumerate(raw))
        else:
            for k in ("start", "stop", "num"):
                if k not in table:
                    raise self.fail(_join(key, k), f"missing required key '{k}' (give values, "
                                                   "or start, stop and num)")
            start = self.number(table["start"], _join(key, "start"))
            stop = self.number(table["stop"], _join(key, "stop"))
            num = self.integer(table["num"], _join(key, "num"))
            if not 1 <= num <= _MAX_SWEEP:
                raise self.fail(_join(key, "num"), f"must be between 1 and {_MAX_SWEEP}, "
                                                   f"got {num}")
            if scale == "log":
                if start <= 0 or stop <= 0:
                    raise self.fail(key, f"a log sweep needs start > 0 and stop > 0, got "
                                         f"start = {start:g}, stop = {stop:g}")
                values = tuple(float(v) for v in np.geomspace(start, stop, num))
            else:
                values = tuple(float(v) for v in np.linspace(start, stop, num))
        return SweepAxis(param=param, values=values, scale=scale)


def _is_matrix_of_lists(value) -> bool:
    """True if ``value`` looks like a matrix of coefficient lists (depth-3 nesting)."""
    return (isinstance(value, list | tuple) and len(value) > 0
            and all(isinstance(row, list | tuple) for row in value)
            and any(isinstance(cell, list | tuple) for row in value for cell in row))


# --------------------------------------------------------------------------------------
# checker: semantic validation of a Problem
# --------------------------------------------------------------------------------------


class _Checker(_Reporter):
    """Semantic checks (properness, stability, sizes, nominal stability, scenario...)."""

    def check(self, p: Problem) -> None:
        for k in ("name", "description", "source"):
            if not isinstance(getattr(p, k), str):
                raise self.fail(k, f"expected a string, got {_describe(getattr(p, k))}")
        if p.require_stable_plant is None:
            object.__setattr__(p, "require_stable_plant", False)
        elif not isinstance(p.require_stable_plant, bool):
            raise self.fail("require_stable_plant",
                            f"expected true or false, got {_describe(p.require_stable_plant)}")
        unc = p.uncertainty
        if unc is not None and not isinstance(unc, UncertaintySpec):
            raise self.fail("uncertainty", f"expected an UncertaintySpec, got {_describe(unc)}")
        systems = [("plant", p.plant, "the plant"), ("K0", p.K0, "the controller K0"),
                   *((w, getattr(p, w), "weights") for w in _WEIGHTS)]
        if unc is not None:
            systems.append(("uncertainty.weight", unc.weight, "weights"))
        if not isinstance(p.plant, ct.TransferFunction):
            raise self.fail("plant", f"expected a control.TransferFunction, got "
                                     f"{_describe(p.plant)}")
        dt = _dt_number(p.plant)
        for key, tf, role in systems:
            if tf is None:
                continue
            with self.guard(key):
                self.system(key, tf, role, dt)
        with self.guard("plant"):
            self.plant(p)
        self.sizes(p)
        if p.K0 is not None:
            with self.guard("K0"):
                self.nominal_stability(p)
        if unc is not None:
            self.uncertainty(unc)
        self.scenario(p)
        self.sweep(p)
        self.sweep_applicability(p)
        self.plain(p)

    def system(self, key: str, tf, role: str, dt) -> None:
        if not isinstance(tf, ct.TransferFunction):
            raise self.fail(key, f"expected a control.TransferFunction, got {_describe(tf)}")
        if tf.noutputs < 1 or tf.ninputs < 1:
            raise self.fail(key, f"has no inputs or outputs ({tf.noutputs}x{tf.ninputs})")
        if tf.noutputs > _MAX_DIM or tf.ninputs > _MAX_DIM:
            raise self.fail(key, f"is larger than {_MAX_DIM}x{_MAX_DIM}")
        own = _dt_number(tf)
        if tf.dt is not None and own != dt:
            raise self.fail(key, f"time base dt = {own} differs from the plant's dt = {dt}")
        weight = role == "weights"
        for i, row in enumerate(_entries(tf)):
            for j, (num, den) in enumerate(row):
                where = _entry_label(tf, i, j)
                if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
                    raise self.fail(key, f"coefficients{where} are not finite")
                if _is_zero(den):
                    raise self.fail(key, f"denominator{where} is zero")
                if _deg(num) > _deg(den):
                    raise self.fail(key, f"improper{where}: numerator degree {_deg(num)} > "
                                         f"denominator degree {_deg(den)}; {role} must be "
                                         "proper")
        if weight:
            if all(_is_zero(n) for row in _entries(tf) for n, _ in row):
                raise self.fail(key, "weight is identically zero; omit it instead")
            self.stable(key, tf, "weights must be stable")
        self.realisation(key, tf)

    def realisation(self, key: str, tf) -> None:
        """The state-space realisation every design starts from must be finite and within
        :data:`_MAX_MAGNITUDE`."""
        ss = tf_to_statespace(tf)
        largest = max((float(np.max(np.abs(M))) for M in ss_matrices(ss) if M.size),
                      default=0.0)
        coeff = max(float(np.max(np.abs(p))) for row in _entries(tf) for pair in row
                    for p in pair)
        fix = "rescale the system (e.g. change its units)"
        if not math.isfinite(largest):
            raise self.fail(key, f"its state-space realisation overflows (coefficients up to "
                                 f"{coeff:.3g}); {fix}")
        if largest > _MAX_MAGNITUDE:
            raise self.fail(key, f"numerically extreme: its state-space realisation has "
                                 f"entries up to {largest:.3g}, beyond {_MAX_MAGNITUDE:g} "
                                 "(the product of two such numbers overflows double "
                                 f"precision); {fix}")

    def stable(self, key: str, tf, why: str) -> None:
        continuous = _continuous(_dt_number(tf))
        region = "open left half-plane" if continuous else "open unit disc"
        for i, j, roots in _entry_poles(tf):
            bad = _unstable(roots, continuous)
            if bad.size:
                raise self.fail(key, f"unstable{_entry_label(tf, i, j)}: pole(s) "
                                     f"{_fmt_roots(bad)} not in the {region}; {why}")

    def plant(self, p: Problem) -> None:
        if all(_is_zero(n) for row in _entries(p.plant) for n, _ in row):
            raise self.fail("plant", "plant is identically zero")
        if p.require_stable_plant:
            why = ("require_stable_plant = true demands a stable nominal plant (the "
                   "internal model f = y - G_N u then runs open loop)")
            self.stable("plant", p.plant, why)

    def sizes(self, p: Problem) -> None:
        ny, nu = p.ny, p.nu
        expect = {"W1": (ny, ny, "ny x ny"), "W2": (nu, nu, "nu x nu"),
                  "W3": (ny, ny, "ny x ny")}
        for key, (r, c, text) in expect.items():
            tf = getattr(p, key)
            if tf is not None and (tf.noutputs, tf.ninputs) not in ((1, 1), (r, c)):
                raise self.fail(key, f"must be SISO or {text} = {r}x{c}, got "
                                     f"{tf.noutputs}x{tf.ninputs}")
        if p.K0 is not None and (p.K0.noutputs, p.K0.ninputs) != (nu, ny):
            raise self.fail("K0", f"must be nu x ny = {nu}x{ny}, got "
                                  f"{p.K0.noutputs}x{p.K0.ninputs}")
        unc = p.uncertainty
        if unc is not None and unc.weight is not None:
            n, text = (nu, "nu x nu") if unc.kind == "multiplicative" else (ny, "ny x ny")
            shape = (unc.weight.noutputs, unc.weight.ninputs)
            if shape not in ((1, 1), (n, n)):
                raise self.fail("uncertainty.weight", f"must be SISO or {text} = {n}x{n} for "
                                                      f"{unc.kind} uncertainty, got "
                                                      f"{shape[0]}x{shape[1]}")

    def nominal_stability(self, p: Problem) -> None:
        try:
            poles = _closed_loop_poles(p.plant, p.K0)
        except _IllPosed as err:
            raise self.fail("K0", f"the feedback loop with the plant is ill-posed ({err})") \
                from err
        continuous = _continuous(p.dt)
        bad = _unstable(poles, continuous)
        if bad.size:
            region = "open left half-plane" if continuous else "open unit disc"
            raise self.fail("K0", f"does not stabilise the plant: closed-loop poles "
                                  f"{_fmt_roots(bad)} are not in the {region} (negative "
                                  f"feedback u = K0 (r - y); all poles {_fmt_roots(poles)})")

    def uncertainty(self, unc: UncertaintySpec) -> None:
        if unc.kind not in _UNCERTAINTY_KINDS:
            raise self.fail("uncertainty.kind", f"must be one of {', '.join(_UNCERTAINTY_KINDS)}"
                                                f", got {unc.kind!r}")
        bound = self.number(unc.bound, "uncertainty.bound")
        if bound <= 0:
            raise self.fail("uncertainty.bound", f"must be > 0, got {bound:g}")

    def number(self, value, key: str) -> float:
        return _Parser(self.file).number(value, key)

    def scenario(self, p: Problem) -> None:
        sc = p.scenario
        if not isinstance(sc, Scenario):
            raise self.fail("scenario", f"expected a Scenario, got {_describe(sc)}")
        horizon = self.number(sc.horizon, "scenario.horizon")
        if horizon <= 0:
            raise self.fail("scenario.horizon", f"must be > 0, got {horizon:g}")
        for k in ("reference_time", "disturbance_time"):
            value = getattr(sc, k)
            if value is None and k == "disturbance_time":
                continue
            t = self.number(value, f"scenario.{k}")
            if not 0 <= t < horizon:
                what = "beyond the horizon" if t >= horizon else "negative"
                raise self.fail(f"scenario.{k}", f"{k} = {t:g} is {what}; it must lie in "
                                                 f"[0, horizon) = [0, {horizon:g})")
        n_dist = p.nu if sc.disturbance_at == "input" else p.ny
        for k, n in (("reference_amplitude", p.ny), ("disturbance_amplitude", n_dist)):
            amp = getattr(sc, k)
            if isinstance(amp, tuple):
                for v in amp:
                    self.number(v, f"scenario.{k}")
                if len(amp) != n:
                    raise self.fail(f"scenario.{k}", f"has {len(amp)} elements, expected {n} "
                                                     "(or a single number)")
            else:
                self.number(amp, f"scenario.{k}")
        if sc.disturbance_at not in _DISTURBANCE_AT:
            raise self.fail("scenario.disturbance_at", f"must be 'output' or 'input', got "
                                                       f"{sc.disturbance_at!r}")
        if sc.n_points is not None:
            if isinstance(sc.n_points, bool) or not isinstance(sc.n_points, numbers.Integral):
                raise self.fail("scenario.n_points", f"expected an integer, got "
                                                     f"{_describe(sc.n_points)}")
            if not 2 <= sc.n_points <= _MAX_POINTS:
                raise self.fail("scenario.n_points", f"must be between 2 and {_MAX_POINTS}, "
                                                     f"got {sc.n_points}")
        noise = self.number(sc.noise_std, "scenario.noise_std")
        if noise < 0:
            raise self.fail("scenario.noise_std", f"must be >= 0, got {noise:g}")

    def sweep(self, p: Problem) -> None:
        if not isinstance(p.sweep, tuple):
            if not isinstance(p.sweep, list):
                raise self.fail("sweep", f"expected a tuple of SweepAxis, got "
                                         f"{_describe(p.sweep)}")
            object.__setattr__(p, "sweep", tuple(p.sweep))
        seen: set[str] = set()
        for i, axis in enumerate(p.sweep):
            key = f"sweep[{i}]"
            if not isinstance(axis, SweepAxis):
                raise self.fail(key, f"expected a SweepAxis, got {_describe(axis)}")
            if axis.param not in PARAMETERS:
                raise self.fail(_join(key, "param"), _unknown_param(axis.param))
            if axis.param in seen:
                raise self.fail(_join(key, "param"), f"parameter {axis.param!r} is swept twice")
            seen.add(axis.param)
            if axis.scale not in _SWEEP_SCALES:
                raise self.fail(_join(key, "scale"), f"must be 'linear' or 'log', got "
                                                     f"{axis.scale!r}")
            kv = _join(key, "values")
            if not isinstance(axis.values, tuple) or not axis.values:
                raise self.fail(kv, "expected a non-empty tuple of numbers")
            for v in axis.values:
                self.number(v, kv)
            if axis.scale == "log" and min(axis.values) <= 0:
                raise self.fail(kv, "a log-scale axis needs positive values")

    def sweep_applicability(self, p: Problem) -> None:
        """Check that every sweep value applies to the problem's systems."""
        for i, axis in enumerate(p.sweep):
            kv = f"sweep[{i}].values"
            for v in axis.values:
                fields = _param_fields(p)
                with self.guard(kv):
                    _apply_param(fields, axis.param, v, key=kv, file=self.file, dt=p.dt)

    def plain(self, p: Problem) -> None:
        parser = _Parser(self.file)
        for k in ("paper", "design"):
            value = getattr(p, k)
            if not isinstance(value, dict):
                raise self.fail(k, f"expected a table (dict), got {_describe(value)}")
            parser.plain(value, k)
        if "form" in p.design:
            parser.choice(p.design["form"], "design.form", _DESIGN_FORMS)
        if "method" in p.design:
            parser.string(p.design["method"], "design.method")
        if "youla_program" in p.design:
            parser.choice(p.design["youla_program"], "design.youla_program", _YOULA_PROGRAMS)
        if "k0_factors" in p.design:
            parser.choice(p.design["k0_factors"], "design.k0_factors", _K0_FACTORS)
            _check_k0_factors(parser, p)
        if "robust_stability" in p.design:
            parser.boolean(p.design["robust_stability"], "design.robust_stability")
        if "laguerre" in p.design:
            _check_laguerre(parser, p.design["laguerre"])
        for key in ("control_bound", "pole_radius"):
            if key in p.design:
                value = parser.number(p.design[key], f"design.{key}", "a positive number")
                if not (math.isfinite(value) and value > 0):
                    raise parser.fail(f"design.{key}", f"must be positive and finite, got "
                                                       f"{value!r}")


def _check_k0_factors(parser: _Parser, p: Problem) -> None:
    """``k0_factors = "coprime"`` needs a K0, ``form = "closed"`` and no
    ``[design.youla]`` table (its specifications assume ``Ṽ = I``)."""
    if p.design["k0_factors"] != "coprime":
        return
    if p.K0 is None:
        raise parser.fail("design.k0_factors", "K0's coprime factors need a [K0]")
    if p.design.get("form", "open") != "closed":
        raise parser.fail("design.k0_factors", "K0 from its coprime factors needs "
                                               "form = \"closed\" in [design] (the open "
                                               "form designs Q without K0)")
    if p.design.get("youla"):
        raise parser.fail("design.youla", "the [design.youla] specifications assume "
                                          "Ṽ = I; drop them or k0_factors = \"coprime\"")


def _check_laguerre(parser: _Parser, value) -> None:
    """``[design.laguerre]``: ``pole`` (rad/s, positive) and ``order`` (integer ≥ 0)."""
    table = parser.table(value, "design.laguerre")
    parser.check_keys(table, ("pole", "order"), "design.laguerre")
    for k in ("pole", "order"):
        if k not in table:
            raise parser.fail("design.laguerre", f"missing key {k!r} (a table "
                                                 "{pole = rad/s, order = N})")
    pole = parser.number(table["pole"], "design.laguerre.pole", "a positive number")
    if not pole > 0:
        raise parser.fail("design.laguerre.pole", f"must be positive, got {pole!r}")
    if parser.integer(table["order"], "design.laguerre.order") < 0:
        raise parser.fail("design.laguerre.order", f"must be >= 0, got {table['order']!r}")


# --------------------------------------------------------------------------------------
# named parameters
# --------------------------------------------------------------------------------------


def _unknown_param(name) -> str:
    text = _safe_str(name)
    return (f"unknown parameter {text!r}{_did_you_mean(text, PARAMETERS)} "
            f"(known: {', '.join(PARAMETERS)})")


def _param_fields(p: Problem) -> dict[str, Any]:
    return {"K0": p.K0, "W1": p.W1, "W2": p.W2, "W3": p.W3, "uncertainty": p.uncertainty,
            "design": p.design}


def _apply_param(fields: dict[str, Any], name, value, *, key: str, file: str | None,
                 dt) -> None:
    """Apply one named parameter to ``fields`` (K0, W1..W3, uncertainty) in place."""
    def fail(message: str) -> ProblemError:
        return ProblemError(message, file=file, key=key)

    if not isinstance(name, str) or name not in PARAMETERS:
        raise fail(_unknown_param(name))
    target, _, op = name.partition(".")
    x = _Parser(file).number(value, key, f"a number for {name}")
    if target == "design":
        if not (math.isfinite(x) and x > 0):
            raise fail(f"{name} must be positive and finite, got {x!r}")
        fields["design"] = {**fields["design"], op: x}
        return
    if target == "uncertainty":
        unc = fields["uncertainty"]
        if unc is None:
            raise fail("this problem has no [uncertainty]")
        if x <= 0:
            raise fail(f"{name} must be > 0, got {x:g}")
        fields["uncertainty"] = dataclasses.replace(unc, bound=x)
        return
    tf = fields[target]
    if tf is None and op == "constant" and target.startswith("W"):
        # A constant weight may be added where the problem has none: this is how the
        # regular variants of a singular problem (W2 = ε) are made.
        if not math.isfinite(x):
            raise fail(f"{name} must be finite, got {x!r}")
        fields[target] = None if x == 0 else ct.tf([x], [1.0], dt if dt else 0)
        return
    if tf is None:
        raise fail(f"{name}: {target} is not given in this problem")
    with _contract(file, key):
        if target == "K0":
            fields["K0"] = _k0_op(tf, op, x, name, fail)
        else:
            fields[target] = _weight_op(tf, op, x, name, fail, dt)


def _k0_op(tf, op: str, x: float, name: str, fail: Callable[[str], ProblemError]):
    dt = tf.dt
    if op == "gain":
        if x == 0:
            raise fail(f"{name} must be nonzero")
        return _make_tf([[(n * x, d) for n, d in row] for row in _entries(tf)], dt)
    k, _ = _pi_form(tf, name, fail)
    return _make_tf([[(np.array([k, k * x]), np.array([1.0, 0.0]))]], dt)


def _pi_form(tf, name: str, fail: Callable[[str], ProblemError]) -> tuple[float, float]:
    """``(k, z)`` of a PI controller ``k (s + z)/s``; raises if K0 has another form."""
    if tf.noutputs == 1 and tf.ninputs == 1:
        (num, den), = _entries(tf)[0]
        if num.size == 2 and den.size == 2 and den[1] == 0 and num[0] != 0:
            k = num[0] / den[0]
            return float(k), float(num[1] / num[0])
    raise fail(f"{name} needs a SISO PI controller K0 = k (s + z)/s")


def _gain_at(num: np.ndarray, den: np.ndarray, point: complex) -> float:
    return float(abs(np.polyval(num, point) / np.polyval(den, point)))


def _hf_gain(num, den, continuous: bool) -> float:
    if continuous:
        if _deg(num) < _deg(den):
            return 0.0
        return float(abs(num[0] / den[0]))
    return _gain_at(num, den, -1.0)


def _corner(num, den) -> float:
    roots = np.concatenate([np.roots(num) if num.size > 1 else np.zeros(0),
                            np.roots(den) if den.size > 1 else np.zeros(0)])
    mags = np.abs(roots)
    mags = mags[mags > 0]
    if mags.size == 0:
        return math.nan
    return float(np.exp(np.mean(np.log(mags))))


def _frequency_scale(p: np.ndarray, a: float) -> np.ndarray:
    """Coefficients of ``p(a s)``."""
    n = p.size - 1
    return p * a ** np.arange(n, -1, -1, dtype=float)


def _diagonal_cells(tf, name: str, fail) -> list[tuple[int, int]]:
    entries = _entries(tf)
    n = tf.noutputs
    if tf.ninputs != n or any(not _is_zero(entries[i][j][0])
                              for i in range(n) for j in range(n) if i != j):
        raise fail(f"{name} applies only to SISO or diagonal weights")
    return [(i, i) for i in range(n)]


def _weight_op(tf, op: str, x: float, name: str, fail: Callable[[str], ProblemError], dt):
    entries = _entries(tf)
    continuous = _continuous(dt)
    if op == "scale":
        if x == 0:
            raise fail(f"{name} must be nonzero (to drop a weight, omit it)")
        return _make_tf([[(n * x, d) for n, d in row] for row in entries], tf.dt)
    if op == "constant":
        if x == 0:
            raise fail(f"{name} must be nonzero (to drop a weight, omit it)")
        if tf.noutputs != tf.ninputs:
            raise fail(f"{name} needs a square weight")
        n = tf.noutputs
        cells = [[(np.array([x if i == j else 0.0]), np.ones(1)) for j in range(n)]
                 for i in range(n)]
        return _make_tf(cells, tf.dt)
    if x <= 0:
        raise fail(f"{name} must be > 0, got {x:g}")
    for i, j in _diagonal_cells(tf, name, fail):
        num, den = entries[i][j]
        if _is_zero(num):
            raise fail(f"{name}: diagonal entry ({i},{j}) is zero")
        if op == "dc_gain":
            g = _gain_at(num, den, 0.0 if continuous else 1.0)
            if not g > 0 or not math.isfinite(g):
                raise fail(f"{name}: |W(0)| = {g:g} (zero at s = 0), cannot rescale")
            entries[i][j] = (num * (x / g), den)
        elif op == "hf_gain":
            g = _hf_gain(num, den, continuous)
            if not g > 0 or not math.isfinite(g):
                raise fail(f"{name}: the weight is strictly proper (|W(j∞)| = 0), cannot set "
                           "its high-frequency gain")
            entries[i][j] = (num * (x / g), den)
        else:  # corner
            if not continuous:
                raise fail(f"{name} is defined for continuous-time weights only")
            old = _corner(num, den)
            if not math.isfinite(old):
                raise fail(f"{name}: the weight has no nonzero poles or zeros, so no corner "
                           "frequency")
            a = old / x
            n2, d2 = _frequency_scale(num, a), _frequency_scale(den, a)
            lead = d2[0]
            entries[i][j] = (n2 / lead, d2 / lead)
    return _make_tf(entries, tf.dt)


def _param_value(p: Problem, name, file: str | None) -> float:
    def fail(message: str) -> ProblemError:
        return ProblemError(message, file=file, key=_safe_str(name))

    if not isinstance(name, str) or name not in PARAMETERS:
        raise fail(_unknown_param(name))
    target, _, op = name.partition(".")
    if target == "design":
        if op not in p.design:
            raise fail(f"{name}: [design] has no {op} in this problem")
        return float(p.design[op])
    if target == "uncertainty":
        if p.uncertainty is None:
            raise fail("this problem has no [uncertainty]")
        return float(p.uncertainty.bound)
    tf = getattr(p, target)
    if tf is None:
        raise fail(f"{name}: {target} is not given in this problem")
    if op in ("scale", "gain"):
        return 1.0
    if op == "zero":
        return _pi_form(tf, name, fail)[1]
    entries = _entries(tf)
    cells = _diagonal_cells(tf, name, fail)
    continuous = _continuous(p.dt)
    values = []
    for i, j in cells:
        num, den = entries[i][j]
        if op == "constant":
            if num.size != 1 or den.size != 1:
                raise fail(f"{name}: {target} is not a constant weight")
            values.append(float(num[0] / den[0]))
        elif op == "dc_gain":
            values.append(_gain_at(num, den, 0.0 if continuous else 1.0))
        elif op == "hf_gain":
            values.append(_hf_gain(num, den, continuous))
        else:
            values.append(_corner(num, den))
    if not np.allclose(values, values[0], rtol=1e-12, atol=0, equal_nan=True):
        raise fail(f"{name} differs between the diagonal entries of {target}: {values}")
    return float(values[0])
