"""The implementable controller: discrete-time versions and controller files.

Files hold one state-space system ``x' = A x + B y``, ``u = C x + D y``:

``.json``
    ``{"A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]], "dt": 0.0}``, rows of
    numbers (floats written with all their digits, so they read back exactly); ``dt = 0``
    for continuous time, the sample time in seconds otherwise.
``.npz``
    NumPy arrays ``A``, ``B``, ``C``, ``D`` and the scalar ``dt``.
``.mat``
    MATLAB (scipy.io) variables ``A``, ``B``, ``C``, ``D`` and ``Ts`` (0 for continuous
    time), so that ``load K.mat; K = ss(A, B, C, D, Ts)`` rebuilds it.

:func:`load_controller` reads any of them back to a :class:`control.StateSpace`.
:func:`discrete_implementation` samples the implemented system (Q of GIMC, K of a plain
design) by Tustin (with prewarping) or ZOH and verifies the sampled loop exactly.
:func:`export_design` writes every file of a design into a directory.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from .coprime import left_coprime
from .errors import LmiGimcError
from .gimc import connect_gimc, feedback_loop, gimc_blocks, sampled_residual_generator
from .norms import hinf_norm, largest_singular_values
from .systems import (
    analysis_grid,
    as_statespace,
    frequency_response,
    is_continuous,
    is_stable,
    lft,
    sample_time,
    ss_matrices,
    statespace,
)

__all__ = [
    "CONTROLLER_SUFFIXES",
    "DISCRETIZATION_METHODS",
    "DiscreteImplementation",
    "discrete_implementation",
    "statespace_to_dict",
    "statespace_from_dict",
    "save_controller",
    "load_controller",
    "export_design",
]

#: File types of :func:`save_controller` and :func:`load_controller`.
CONTROLLER_SUFFIXES = (".json", ".npz", ".mat")
#: Methods of :func:`discrete_implementation`.
DISCRETIZATION_METHODS = ("tustin", "zoh")

_MATRICES = ("A", "B", "C", "D")


# --------------------------------------------------------------------------------------
# plain data
# --------------------------------------------------------------------------------------
def statespace_to_dict(sys) -> dict[str, Any]:
    """``{"A", "B", "C", "D", "dt"}`` as lists of rows of floats (``dt = 0``: continuous).

    Raises :class:`LmiGimcError` for a system with non-finite entries (JSON has no NaN).
    """
    ss = as_statespace(sys)
    mats = ss_matrices(ss)
    if not all(np.all(np.isfinite(M)) for M in mats):
        raise LmiGimcError("the system has NaN or infinite entries: nothing to export")
    out: dict[str, Any] = {k: M.tolist() for k, M in zip(_MATRICES, mats, strict=True)}
    out["dt"] = sample_time(ss)
    return out


def _matrix(value, key: str, where: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    def fail(cause: str) -> LmiGimcError:
        return LmiGimcError(f"{where}: [{key}]: {cause}")

    rows, cols = shape
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list):
        raise fail(f"expected a list of rows, got {type(value).__name__}")
    if value == [] and (rows == 0 or cols == 0):
        return np.zeros((rows or 0, cols or 0))
    if not all(isinstance(r, list) for r in value):
        raise fail("expected a list of rows (lists of numbers)")
    for r in value:
        for x in r:
            if isinstance(x, bool) or not isinstance(x, numbers.Real):
                raise fail(f"entries must be numbers, got {x!r}")
    lengths = {len(r) for r in value}
    if len(lengths) > 1:
        raise fail(f"rows of different lengths {sorted(lengths)}")
    M = np.array(value, dtype=float).reshape(len(value), lengths.pop() if lengths else 0)
    if not np.all(np.isfinite(M)):
        raise fail("entries must be finite")
    if (rows is not None and M.shape[0] != rows) or (cols is not None and M.shape[1] != cols):
        want = f"{'?' if rows is None else rows}x{'?' if cols is None else cols}"
        raise fail(f"shape {M.shape[0]}x{M.shape[1]}, expected {want}")
    return M


def statespace_from_dict(data, *, where: str = "controller") -> ct.StateSpace:
    """Inverse of :func:`statespace_to_dict`; ``where`` names the source in errors.

    Raises :class:`LmiGimcError` naming the key for a missing key, a ragged or
    non-numeric matrix, inconsistent shapes or a bad ``dt``.
    """
    if not isinstance(data, dict):
        raise LmiGimcError(f"{where}: expected an object with keys A, B, C, D, dt")
    for k in (*_MATRICES, "dt"):
        if k not in data:
            raise LmiGimcError(f"{where}: [{k}]: missing")
    D = _matrix(data["D"], "D", where, (None, None))
    p, m = D.shape
    A = _matrix(data["A"], "A", where, (None, None))
    n = A.shape[0]
    A = _matrix(data["A"], "A", where, (n, n))
    B = _matrix(data["B"], "B", where, (n, m))
    C = _matrix(data["C"], "C", where, (p, n))
    dt = data["dt"]
    if isinstance(dt, np.ndarray):
        dt = dt.item() if dt.size == 1 else None
    if dt is True:
        return statespace(A, B, C, D, True)
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real) or not (
            math.isfinite(dt) and dt >= 0):
        raise LmiGimcError(f"{where}: [dt]: expected 0 (continuous) or a sample time > 0 "
                           f"in seconds, got {dt!r}")
    return statespace(A, B, C, D, float(dt))


# --------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------
def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in CONTROLLER_SUFFIXES:
        raise LmiGimcError(f"{path}: controller files are {', '.join(CONTROLLER_SUFFIXES)}, "
                           f"not {suffix or 'a file without suffix'!r}")
    return suffix


def save_controller(sys, path) -> Path:
    """Write ``sys`` to ``path`` (.json, .npz or .mat, see the module docstring)."""
    path = Path(path)
    suffix = _suffix(path)
    ss = as_statespace(sys)
    data = statespace_to_dict(ss)
    mats = dict(zip(_MATRICES, ss_matrices(ss), strict=True))
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".json":
        path.write_text(json.dumps(data) + "\n", encoding="utf-8")
    elif suffix == ".npz":
        with open(path, "wb") as fh:
            np.savez(fh, **mats, dt=np.float64(data["dt"]))
    else:
        import scipy.io

        ts = -1.0 if ss.dt is True else data["dt"]  # MATLAB's "unspecified"
        scipy.io.savemat(path, {**mats, "Ts": ts})
    return path


def load_controller(path) -> ct.StateSpace:
    """Read a controller file written by :func:`save_controller` (or by hand).

    Parameters
    ----------
    path : str or Path
        A ``.json``, ``.npz`` or ``.mat`` file with the matrices ``A, B, C, D`` and ``dt``
        (``Ts`` in a .mat file; MATLAB's ``Ts = -1`` reads as an unspecified sample time).

    Returns
    -------
    control.StateSpace
        Continuous (``dt = 0``) or discrete.

    Raises
    ------
    LmiGimcError
        Naming the file and the key: unreadable file, missing key, bad shapes or values.
    """
    path = Path(path)
    suffix = _suffix(path)
    if not path.is_file():
        raise LmiGimcError(f"{path}: no such file")
    try:
        if suffix == ".json":
            data = json.loads(path.read_text(encoding="utf-8"))
        elif suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        else:
            import scipy.io

            raw = scipy.io.loadmat(path)
            data = {k: v for k, v in raw.items() if not k.startswith("__")}
            if "Ts" not in data:
                raise LmiGimcError(f"{path}: [Ts]: missing (the sample time, 0 = continuous)")
            ts = float(np.asarray(data.pop("Ts")).squeeze())
            data["dt"] = True if ts == -1 else ts
    except LmiGimcError:
        raise
    except Exception as err:  # noqa: BLE001 - any reader failure is a bad controller file
        raise LmiGimcError(f"{path}: cannot read the controller file: "
                           f"{type(err).__name__}: {err}") from err
    if suffix == ".npz" and "dt" in data:
        data["dt"] = float(np.asarray(data["dt"]).squeeze())
    return statespace_from_dict(data, where=str(path))


# --------------------------------------------------------------------------------------
# discrete-time implementation
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DiscreteImplementation:
    """A sampled implementation of a continuous design, verified on the sampled loop.

    Attributes
    ----------
    name : str
        ``"Q"`` (GIMC) or ``"K"`` (plain design): what ``system`` is.
    system : control.StateSpace
        The discrete implemented system, sample time ``dt``.
    controller : control.StateSpace
        The discrete controller of the design plant (``K_d = −Q_d`` for GIMC).
    dt : float
        Sample time, seconds.
    method : {"tustin", "zoh"}
    prewarp : float or None
        Tustin's prewarping frequency (rad/s), where the sampled frequency response equals
        the continuous one; None for plain Tustin or ZOH.
    gamma_continuous : float
        Exact closed-loop norm of the continuous design.
    gamma_discrete : float
        Exact H∞ norm of the discrete closed loop ``lft(ZOH(P), K_d)`` (``inf`` if unstable):
        the design plant sampled by a zero-order hold, as the DAC's hold and the sampler
        see it at the sampling instants (inter-sample behaviour is not included).
    peak_frequency : float
        Where that peak is, rad/s.
    stable : bool
        Stability of the discrete closed loop.
    loop_controller : control.StateSpace or None
        GIMC: the whole digital controller, ``u = C_d [r; y]``: the residual generator
        of the ZOH-sampled G_N (its internal model, or for an unstable G_N the observer of
        its coprime factors), K0 and Q sampled by ``method``, connected
        (:func:`lmi_gimc.gimc.gimc_blocks`, :func:`lmi_gimc.gimc.connect_gimc`).
    loop_stable : bool or None
        GIMC: internal stability of ``loop_controller`` on the ZOH-sampled G_N.
    tracking_deviation : float or None
        GIMC: the largest σ̄ of ``T_yr − T_yr,PI`` on the analysis grid
        (:func:`lmi_gimc.systems.analysis_grid`; a grid value, not a norm) of the sampled
        loops, K0 alone sampled by ``method``; ``inf`` if the GIMC loop is unstable. The
        residual of the nominal sampled plant is zero, so this is rounding.
    loop_reason : str
        GIMC: why the sampled loop is not stable ("" when it is).
    """

    name: str
    system: ct.StateSpace
    controller: ct.StateSpace
    dt: float
    method: str
    prewarp: float | None
    gamma_continuous: float
    gamma_discrete: float
    peak_frequency: float
    stable: bool
    loop_controller: ct.StateSpace | None = None
    loop_stable: bool | None = None
    tracking_deviation: float | None = None
    loop_reason: str = ""

    @property
    def loss(self) -> float:
        """Relative loss ``gamma_discrete / gamma_continuous − 1`` (``inf`` if unstable)."""
        if not self.stable or not math.isfinite(self.gamma_discrete):
            return math.inf
        return self.gamma_discrete / self.gamma_continuous - 1.0

    def to_dict(self) -> dict[str, Any]:
        """Plain data (no matrices); infinities as ``"inf"``."""
        def clean(x):
            if isinstance(x, float) and not math.isfinite(x):
                return None if math.isnan(x) else "inf"
            return x
        return {"name": self.name, "dt": self.dt, "method": self.method,
                "prewarp": self.prewarp, "gamma_continuous": self.gamma_continuous,
                "gamma_discrete": clean(self.gamma_discrete), "loss": clean(self.loss),
                "peak_frequency": clean(self.peak_frequency), "stable": self.stable,
                "plant_model": "design plant sampled by zero-order hold",
                "loop_stable": self.loop_stable,
                "tracking_deviation": clean(self.tracking_deviation),
                "loop_reason": self.loop_reason}


def _prewarp(prewarp, design, dt: float) -> float | None:
    nyquist = math.pi / dt
    if prewarp == "peak":
        w = design.peak_frequency
        return float(w) if math.isfinite(w) and 0 < w < nyquist else None
    if prewarp is None:
        return None
    if isinstance(prewarp, bool) or not isinstance(prewarp, numbers.Real) or not (
            0 < prewarp < nyquist):
        raise LmiGimcError(f"prewarp must be a frequency in (0, π/dt) = (0, {nyquist:.4g}) "
                           f"rad/s, got {prewarp!r}")
    return float(prewarp)


def discrete_implementation(result, dt: float, *, method: str = "tustin",
                            prewarp: float | str | None = "peak") -> DiscreteImplementation:
    """Sample the implemented system of a continuous design and verify the sampled loop.

    Parameters
    ----------
    result : GimcDesign or MixedSensitivityDesign
        From :func:`lmi_gimc.pipeline.design_problem` (continuous time).
    dt : float
        Sample time, seconds (> 0).
    method : {"tustin", "zoh"}
        Tustin (bilinear) with optional prewarping, or zero-order hold.
    prewarp : float, "peak" or None
        Tustin only: prewarping frequency in rad/s; ``"peak"`` (default) the peak
        frequency of the continuous closed loop when it lies in ``(0, π/dt)``, else none.

    Returns
    -------
    DiscreteImplementation
        With the exact norm of the sampled closed loop and the loss against the design.
    """
    design = result.design
    if not is_continuous(design.plant):
        raise LmiGimcError("the design is already in discrete time (dt = "
                           f"{sample_time(design.plant):g} s): nothing to sample")
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real) or not (
            math.isfinite(dt) and dt > 0):
        raise LmiGimcError(f"dt must be a sample time > 0 in seconds, got {dt!r}")
    if method not in DISCRETIZATION_METHODS:
        raise LmiGimcError(f"method must be one of {DISCRETIZATION_METHODS}, got {method!r}")
    w0 = _prewarp(prewarp, design, float(dt)) if method == "tustin" else None
    Kd = _sample(design.controller, dt, method, w0)
    Pd = _sample(design.plant, dt, "zoh", None)
    CL = lft(Pd, Kd, design.nmeas, design.ncon)
    gamma, w = hinf_norm(CL, return_frequency=True)
    gimc = result.kind == "gimc"
    loop = _sampled_gimc_loop(result, dt, method, w0) if gimc else {}
    return DiscreteImplementation(
        name="Q" if gimc else "K", system=-Kd if gimc else Kd, controller=Kd, dt=float(dt),
        method=method, prewarp=w0, gamma_continuous=float(design.gamma),
        gamma_discrete=float(gamma), peak_frequency=float(w), stable=bool(is_stable(CL)),
        **loop)


def _sample(sys, dt: float, method: str, w0: float | None) -> ct.StateSpace:
    """``sys`` sampled by Tustin (prewarped at ``w0``) or ZOH, as a StateSpace."""
    sys = as_statespace(sys)
    with np.errstate(all="ignore"):
        out = ct.sample_system(sys, dt, method="bilinear", prewarp_frequency=w0) \
            if method == "tustin" else ct.sample_system(sys, dt, method="zoh")
    return statespace(*ss_matrices(out), float(dt))


def _sampled_gimc_loop(result, dt: float, method: str, w0: float | None) -> dict:
    """The GIMC controller's blocks sampled as an implementation samples them — the
    residual generator of the ZOH-sampled plant
    (:func:`lmi_gimc.gimc.sampled_residual_generator`), the K0 side and Q by ``method`` —
    and connected, on the ZOH-sampled G_N beside K0 alone (sampled by
    ``method``): ``loop_controller``, ``loop_stable`` and ``tracking_deviation`` (None
    when the sampled PI loop is unstable)."""
    p = result.problem
    _, K, Q = gimc_blocks(p.plant, p.K0, result.Q, k0_coprime=p.k0_coprime)
    try:
        R = sampled_residual_generator(p.plant, dt)
    except LmiGimcError as err:  # the observer gain is too fast for this sample time
        return {"loop_controller": None, "loop_stable": False,
                "tracking_deviation": math.inf, "loop_reason": str(err)}
    Cd = connect_gimc(R, _sample(K, dt, method, w0), _sample(Q, dt, method, w0))
    Gd = _sample(p.plant, dt, "zoh", None)
    K0d = _sample(p.K0, dt, method, w0)
    Cpi = statespace(K0d.A, np.hstack([K0d.B, -K0d.B]), K0d.C, np.hstack([K0d.D, -K0d.D]),
                     float(dt))
    loop = feedback_loop(Gd, Cd)
    if not is_stable(loop):
        return {"loop_controller": Cd, "loop_stable": False, "tracking_deviation": math.inf,
                "loop_reason": "the sampled GIMC loop has a pole on or outside |z| = 1"}
    # the PI loop's modes are among the GIMC loop's: it is stable too
    w = analysis_grid(float(dt))
    ny = Gd.noutputs
    diff = (frequency_response(loop, w)[:, :ny] - frequency_response(
        feedback_loop(Gd, Cpi), w)[:, :ny])
    dev = float(np.max(largest_singular_values(diff)))
    return {"loop_controller": Cd, "loop_stable": True, "tracking_deviation": dev}


# --------------------------------------------------------------------------------------
# a whole design
# --------------------------------------------------------------------------------------
_CONVENTIONS = {
    "gimc": "u = K0 (r − y) − Q f with the residual f = y − G_N u (K0 and G_N as in the "
            "problem file; for an unstable G_N, f = M y − N u with the coprime factors in "
            "M and N; with [design] k0_factors = 'coprime', V u = U (r − y) − Q f with "
            "K0's factors in V and U); K is the H∞ controller of the Q-design plant, v = K f, so "
            "Q = −K. controller_discrete (with --dt) is the whole digital controller, "
            "u = C [r; y], inputs r then y (the residual generator of the ZOH-sampled "
            "plant, K0 and Q sampled by the chosen method). Each file holds "
            "x' = A x + B in, out = C x + D in (x[k+1] in discrete time).",
    "mixed_sensitivity": "u = K (r − y): K is an ordinary negative-feedback controller. "
                         "The file holds x' = A x + B e, u = C x + D e (x[k+1] in discrete "
                         "time).",
}


def export_design(result, directory, *, discrete: DiscreteImplementation | None = None
                  ) -> list[Path]:
    """Write K (and Q for GIMC; and the discrete system if given) as .json, .npz and .mat
    into ``directory``, with ``manifest.json`` (conventions, norms, discretisation).

    Returns the paths written, the manifest last.
    """
    out = Path(directory)
    systems = {"K": result.design.controller}
    if result.kind == "gimc":
        systems["Q"] = result.Q
        factors = left_coprime(result.problem.plant)
        if factors.L.any():  # the residual of an unstable G_N
            systems.update(M=factors.M, N=factors.N)
        if result.problem.k0_coprime:  # K0 = V^{-1} U, implemented as V u = U e − Q f
            k0 = left_coprime(result.problem.K0)
            systems.update(V=k0.M, U=k0.N)
    if discrete is not None:
        systems[f"{discrete.name}_discrete"] = discrete.system
        if discrete.loop_controller is not None:  # u = C_d [r; y], the whole GIMC controller
            systems["controller_discrete"] = discrete.loop_controller
    written = [save_controller(sys, out / f"{name}{suffix}")
               for name, sys in systems.items() for suffix in CONTROLLER_SUFFIXES]
    d = result.design
    manifest = {
        "problem": result.problem.name, "problem_file": result.problem.path,
        "kind": result.kind, "method": result.method, "convention": _CONVENTIONS[result.kind],
        "gamma_exact": d.gamma if math.isfinite(d.gamma) else "inf",
        "gamma_target": d.gamma_target, "stable": d.stable, "verified": d.verified,
        "systems": {name: {"states": int(sys.nstates), "inputs": int(sys.ninputs),
                           "outputs": int(sys.noutputs), "dt": sample_time(sys),
                           "files": [f"{name}{s}" for s in CONTROLLER_SUFFIXES]}
                    for name, sys in systems.items()},
        "discrete": None if discrete is None else discrete.to_dict(),
    }
    path = out / "manifest.json"
    path.write_text(json.dumps(manifest, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    return [*written, path]
