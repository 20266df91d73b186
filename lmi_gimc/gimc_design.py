"""From a Problem to its generalized plant and a verified design; the GIMC design object.

:func:`problem_plant` builds the generalized plant a Problem asks for (the GIMC Q-design
plant when it has an outer controller K0, else the plain mixed-sensitivity plant);
:func:`synthesize_problem` designs it with a method, applying the problem file's
``[design.youla]`` specifications (:func:`youla_specs_from_problem`) for the Youla method;
:func:`design_gimc` turns the controller into the Youla parameter Q and returns a
:class:`GimcDesign`, whose analysis (robust stability, disturbance rejection, time
responses, implementability) is computed on first access. :func:`lmi_gimc.design_problem`
is the entry point for both kinds of problem. Numerics only: no printing, no files (see
:mod:`lmi_gimc.report` and :mod:`lmi_gimc.cli`).
"""

from __future__ import annotations

import difflib
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from importlib import import_module
from typing import Any, NamedTuple

import control as ct
import numpy as np

from .coprime import left_coprime
from .errors import OptionError, ProblemError
from .formulation import GIMC_FORMS, gimc_plant, mixed_sensitivity_plant, q_from_controller
from .gimc import (
    GimcLoop,
    Implementability,
    RobustStability,
    implementability,
    json_number,
    robust_stability,
)
from .gimc_robust import RobustSpec, design_robust, robust_spec
from .norms import hinf_norm, largest_singular_values
from .problem import Problem
from .simulate import TimeResponse, simulate
from .synthesis import METHODS, Design, hinfsyn
from .synthesis.multiobjective import MultiobjectiveDesign
from .synthesis.youla import (
    Channel,
    DCGain,
    HighFrequencyGain,
    IntegralAction,
    PeakControl,
    StepEnvelope,
)
from .systems import analysis_grid, as_statespace, frequency_response, poles

__all__ = ["design_gimc", "GimcDesign", "ProblemPlant", "problem_plant", "gimc_form",
           "synthesis_function", "synthesize_problem", "youla_specs_from_problem",
           "peak_control", "design_fields", "info_fields", "pole_list",
           "REJECTION_FREQUENCIES", "YOULA_SPEC_KEYS"]

#: Frequencies (rad/s) at which the disturbance-rejection improvement is reported
#: (0 is the DC value of the inner-loop factor, finite even where both loops reject fully).
REJECTION_FREQUENCIES = (0.0, 0.1, 1.0, 10.0)


# --------------------------------------------------------------------------------------
# the generalized plant of a problem
# --------------------------------------------------------------------------------------
class ProblemPlant(NamedTuple):
    """The generalized plant of a Problem (unpacks as ``P, nmeas, ncon, kind``).

    Attributes
    ----------
    P : control.StateSpace
        Inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    kind : str
        ``"gimc"`` (the Q-design plant) or ``"mixed_sensitivity"``.
    """

    P: ct.StateSpace
    nmeas: int
    ncon: int
    kind: str


def gimc_form(problem: Problem, form: str | None = None) -> str | None:
    """The Q-design form of ``problem``: ``form``, else ``problem.design["form"]``, else
    ``"open"``; None for a problem without K0.

    Raises :class:`ProblemError` (key ``design.form``) for an unknown form, or a ``form``
    given for a problem without K0.
    """
    if problem.K0 is None:
        if form is not None:
            raise ProblemError("the Q-design form applies to GIMC problems; this problem has "
                               "no [K0] (a plain mixed-sensitivity problem)",
                               file=problem.path, key="design.form")
        return None
    form = form or problem.design.get("form", "open")
    if form not in GIMC_FORMS:
        raise ProblemError(f"form must be one of {GIMC_FORMS}, got {form!r}",
                           file=problem.path, key="design.form")
    if problem.k0_coprime and form != "closed":
        raise ProblemError("K0 from its coprime factors needs form = 'closed' (the open "
                           "form designs Q without K0)", file=problem.path,
                           key="design.k0_factors")
    return form


def problem_plant(problem: Problem, form: str | None = None) -> ProblemPlant:
    """The generalized plant a Problem asks for.

    With a K0 the GIMC Q-design plant (``kind="gimc"``, form from :func:`gimc_form`);
    without one the plain mixed-sensitivity plant of the plant and weights
    (``kind="mixed_sensitivity"``).
    """
    form = gimc_form(problem, form)
    if form is not None:
        P = gimc_plant(problem.plant, problem.K0, problem.W1, problem.W2, problem.W3,
                       form=form, k0_coprime=problem.k0_coprime)
        return ProblemPlant(P, problem.ny, problem.nu, "gimc")
    P = mixed_sensitivity_plant(problem.plant, problem.W1, problem.W2, problem.W3)
    return ProblemPlant(P, problem.ny, problem.nu, "mixed_sensitivity")


# --------------------------------------------------------------------------------------
# the [design.youla] table
# --------------------------------------------------------------------------------------
def _did_you_mean(word: str, choices) -> str:
    close = difflib.get_close_matches(word, choices, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


@dataclass(frozen=True)
class _SpecReader:
    """Reads the entries of one problem's ``[design.youla]`` table; errors name the key."""

    problem: Problem

    def fail(self, key: str, message: str) -> ProblemError:
        return ProblemError(message, file=self.problem.path, key=f"design.youla.{key}")

    def number(self, key: str, value, positive: bool = True) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value) or (positive and value <= 0):
            raise self.fail(key, f"expected a finite {'positive ' if positive else ''}"
                            f"number, got {value!r}")
        return float(value)

    def table(self, key: str, value, allowed: tuple[str, ...],
              required: tuple[str, ...]) -> Mapping[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a table with keys {allowed}, got {value!r}")
        for k in value:
            if k not in allowed:
                raise self.fail(f"{key}.{k}", f"unknown key {k!r}{_did_you_mean(k, allowed)}; "
                                f"allowed {allowed}")
        for k in required:
            if k not in value:
                raise self.fail(key, f"missing key {k!r}")
        return value

    def times(self, key: str, value: Mapping[str, Any]) -> np.ndarray:
        horizon = self.number(f"{key}.horizon",
                              value.get("horizon", self.problem.scenario.horizon))
        n = value.get("n_points", 200)
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise self.fail(f"{key}.n_points", f"expected an integer >= 2, got {n!r}")
        return np.linspace(0.0, horizon, n)


def _integral_action(r: _SpecReader, key: str, value) -> IntegralAction | None:
    if not isinstance(value, bool):
        raise r.fail(key, f"expected true or false, got {value!r}")
    # the inner factor is M̃^{-1} (I − Ñ Q) M̃: zero at DC when Q(0) = Ñ(0)^{-1}
    return IntegralAction(left_coprime(r.problem.plant).N, name=key) if value else None


def _dc_gain(r: _SpecReader, key: str, value) -> DCGain:
    # Qy = −Q on the GIMC plant
    return DCGain(-r.number(key, value, positive=False), name=key)


def _high_frequency_gain(r: _SpecReader, key: str, value) -> HighFrequencyGain:
    v = r.table(key, value, ("bound", "omega_min"), ("bound", "omega_min"))
    return HighFrequencyGain(r.number(f"{key}.bound", v["bound"]),
                             r.number(f"{key}.omega_min", v["omega_min"]), name=key)


def _peak_control(r: _SpecReader, key: str, value) -> PeakControl:
    v = r.table(key, value, ("bound", "horizon", "n_points"), ("bound",))
    return PeakControl(r.number(f"{key}.bound", v["bound"]), r.times(key, v), name=key)


def _disturbance_envelope(r: _SpecReader, key: str, value) -> StepEnvelope:
    v = r.table(key, value, ("settling_time", "band", "undershoot", "horizon", "n_points"),
                ("settling_time", "band"))
    t = r.times(key, v)
    ts = r.number(f"{key}.settling_time", v["settling_time"])
    band = r.number(f"{key}.band", v["band"])
    under = r.number(f"{key}.undershoot", v["undershoot"]) if "undershoot" in v else math.inf
    G = as_statespace(r.problem.plant)
    one = ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1))
    S0 = ct.feedback(one, as_statespace(r.problem.K0) * G)
    # y = S0 (1 − G_N Q M̃) d = S0 (1 + G_N Qy M̃) d  with Qy = −Q; S0 G_N realised as
    # the closed loop (stable, also for an unstable G_N)
    S0G = ct.feedback(G, as_statespace(r.problem.K0))
    return StepEnvelope(t=t, lower=np.where(t >= ts, -band, -under),
                        upper=np.where(t >= ts, band, math.inf),
                        channel=Channel(T0=S0, T1=S0G, T2=left_coprime(G).M), name=key)


_SPEC_READERS: Mapping[str, Callable[[_SpecReader, str, Any], Any]] = {
    "integral_action": _integral_action,
    "dc_gain": _dc_gain,
    "high_frequency_gain": _high_frequency_gain,
    "peak_control": _peak_control,
    "disturbance_envelope": _disturbance_envelope,
}

#: Keys of the ``[design.youla]`` table of a problem file (convex specs of the Youla method).
YOULA_SPEC_KEYS = tuple(_SPEC_READERS)


def youla_specs_from_problem(problem: Problem) -> list:
    """Convex specifications for the Youla method from the ``[design.youla]`` table.

    ``integral_action = true``
        ``Q(0) = Ñ(0)⁻¹`` (``Ñ = G_N`` for a stable plant, :mod:`lmi_gimc.coprime`): the
        inner IMC loop alone rejects constant disturbances.
    ``dc_gain = q0``
        ``Q(0) = q0`` (SISO).
    ``high_frequency_gain = {bound = b, omega_min = w}``
        ``|Q(jω)| ≤ b`` for ω ≥ w (noise amplification).
    ``peak_control = {bound = b, horizon = T, n_points = N}``
        ``|v(t)| ≤ b`` for a unit output-disturbance step, ``v = −Q f`` the inner control.
    ``disturbance_envelope = {settling_time = ts, band = e, undershoot = m, horizon = T,
    n_points = N}``
        The nominal GIMC output after a unit output-disturbance step,
        ``S0 (1 − G_N Q M̃)``: ``|y(t)| ≤ e`` for ``t ≥ ts`` and ``y(t) ≥ −m`` throughout.

    Raises :class:`ProblemError` naming ``design.youla.<key>`` for unknown keys or bad values.
    """
    table = problem.design.get("youla", {})
    if not isinstance(table, dict):
        raise ProblemError("must be a table", file=problem.path, key="design.youla")
    reader = _SpecReader(problem)
    specs = []
    for key, value in table.items():
        read = _SPEC_READERS.get(key)
        if read is None:
            raise reader.fail(key, f"unknown Youla specification {key!r}"
                              f"{_did_you_mean(key, YOULA_SPEC_KEYS)}; known: "
                              f"{', '.join(YOULA_SPEC_KEYS)}")
        spec = read(reader, key, value)
        if spec is not None:
            specs.append(spec)
    return specs


# --------------------------------------------------------------------------------------
# the design of a problem
# --------------------------------------------------------------------------------------
def synthesis_function(method: str) -> Callable[..., Design]:
    """The synthesis function of ``method``, with the signature of :func:`lmi_gimc.hinfsyn`.

    ``method`` is a name of :data:`lmi_gimc.synthesis.METHODS` (the function is
    :func:`lmi_gimc.hinfsyn` with that method) or ``"package.module:function"`` for a
    function ``f(P, nmeas, ncon, **options)`` that returns a :class:`Design`.

    Raises :class:`OptionError` for an unknown name or a function that cannot be imported.
    """
    if method in METHODS:
        return functools.partial(hinfsyn, method=method)
    if not (isinstance(method, str) and ":" in method):
        raise OptionError(f"unknown method {method!r}; choose one of {sorted(METHODS)} or "
                          "give a synthesis function as 'package.module:function'")
    module_name, _, func_name = method.partition(":")
    try:
        func = getattr(import_module(module_name), func_name)
    except (ImportError, AttributeError) as err:
        raise OptionError(f"cannot import the synthesis function of method {method!r}: "
                          f"{err}") from err
    if not callable(func):
        raise OptionError(f"method {method!r}: {func_name} is not callable")
    return func


def _problem_options(problem: Problem, kind: str, method: str,
                     options: Mapping[str, Any]) -> dict[str, Any]:
    """The method's options with the problem file's ``[design.youla]`` specifications."""
    options = dict(options)
    if method != "youla" or "specs" in options:
        return options
    if kind != "gimc" or problem.k0_coprime:
        if problem.design.get("youla"):
            why = ("K0 is implemented from its coprime factors (the specifications assume "
                   "Ṽ = I)" if kind == "gimc" else "this problem has no [K0]")
            raise ProblemError(f"the Youla specifications are about the GIMC parameter Q; "
                               f"{why}", file=problem.path, key="design.youla")
        return options
    options["specs"] = youla_specs_from_problem(problem)
    return options


def synthesize_problem(problem: Problem, method: str = "lmi", *, form: str | None = None,
                       **options) -> Design:
    """The verified :class:`Design` of ``problem``'s generalized plant (:func:`problem_plant`).

    ``method`` as in :func:`synthesis_function`; ``options`` go to it. For
    ``method="youla"`` the ``[design.youla]`` specifications of a GIMC problem
    (:func:`youla_specs_from_problem`) are used unless ``specs=`` is given; on a problem
    without K0 such a table is refused (:class:`ProblemError`, key ``design.youla``).
    """
    synthesize = synthesis_function(method)
    P, nmeas, ncon, kind = problem_plant(problem, form)
    return synthesize(P, nmeas, ncon, **_problem_options(problem, kind, method, options))


def design_gimc(problem: Problem, method: str = "lmi", *, form: str | None = None,
                robust_stability: bool | None = None, control_bound: float | None = None,
                pole_radius: float | None = None, **options) -> GimcDesign:
    """Design the GIMC Youla parameter Q of ``problem`` with ``method``.

    Parameters
    ----------
    problem : Problem
        Must have a K0 (the outer controller) that stabilises the plant; an unstable
        plant gets the coprime residual of :mod:`lmi_gimc.coprime`.
    method : str
        ``"lmi"``, ``"riccati"``, ``"youla"`` (or ``"package.module:function"``, see
        :func:`synthesis_function`).
    form : {"open", "closed"} or None
        Q-design plant (see :func:`lmi_gimc.gimc_plant`); default from the problem's
        ``[design]`` table, else ``"open"`` (the paper's choice).
    robust_stability, control_bound, pole_radius
        Constraints of a robust design (:mod:`lmi_gimc.gimc_robust`): ``‖W_Δ T‖∞ ≤ 1``
        for the problem's uncertainty, ``‖T_ud‖∞ ≤ control_bound``, Q's poles in
        ``|s| ≤ pole_radius`` (rad/s); default from the ``[design]`` table. With any of
        them the cost is minimised by :func:`lmi_gimc.multiobjective` (``method`` "lmi":
        SGC LMIs; "youla": Q over a Laguerre basis, ``basis=`` to choose it).
    **options
        Passed to the synthesis method (e.g. ``backoff``, ``basis``, ``regularize``).
        For ``method="youla"`` the problem file's ``[design.youla]`` specifications
        (:func:`youla_specs_from_problem`) are used unless ``specs=`` is given.

    Returns
    -------
    GimcDesign
        ``.Q`` (with ``u = K0 (r − y) − Q f``), ``.design`` (the verified Design of the
        Q-design plant), the loops and their analysis; ``.multiobjective`` the verified
        constrained design (every channel's exact norm) when constrained.
    """
    if problem.K0 is None:
        raise ProblemError("GIMC needs an outer controller K0", file=problem.path, key="K0")
    spec = robust_spec(problem, robust_stability, control_bound, pole_radius)
    if spec.active:
        form = gimc_form(problem, form)
        mo = design_robust(problem, method, form, spec, **options)
        return GimcDesign(problem=problem, method=method, form=form, design=mo.design,
                          Q=q_from_controller(mo.controller), robust=spec,
                          multiobjective=mo)
    design = synthesize_problem(problem, method, form=form, **options)
    return GimcDesign(problem=problem, method=method, form=gimc_form(problem, form),
                      design=design, Q=q_from_controller(design.controller))


# --------------------------------------------------------------------------------------
# the GIMC design and its analysis
# --------------------------------------------------------------------------------------
def peak_control(response: TimeResponse) -> float:
    """``max |u(t)|`` over every control channel of a response (0 without samples)."""
    return float(np.max(np.abs(response.U))) if response.U.size else 0.0


def design_fields(design: Design) -> dict[str, Any]:
    """The figures of a verified design that every summary reports, JSON-ready."""
    return {
        "gamma_method": design.gamma_opt,
        "gamma_opt_accuracy": design.gamma_opt_accuracy,
        "gamma_target": design.gamma_target,
        "gamma_exact": json_number(design.gamma),
        "stable": design.stable,
        "verified": design.verified,
    }


def info_fields(design: Design) -> dict[str, Any]:
    """The plain scalar entries of ``design.info``, JSON-ready."""
    return {k: json_number(v) for k, v in design.info.items()
            if isinstance(v, (int, float, str, bool)) or v is None}


def pole_list(sys) -> list[list[float]]:
    """The poles of ``sys`` as ``[re, im]`` pairs, by magnitude, then imaginary part."""
    return [[float(z.real), float(z.imag)]
            for z in sorted(poles(sys), key=lambda z: (abs(z), z.imag))]


def _similar(M: np.ndarray, S: np.ndarray) -> np.ndarray:
    """``M^{-1} S M`` per frequency; NaN where ``M`` is singular (a pole of G_N there:
    the normalised M̃ has ``σ(M̃) ≤ 1``, so the test is absolute)."""
    out = np.full_like(S, np.nan)
    for k in range(S.shape[0]):
        if np.linalg.svd(M[k], compute_uv=False)[-1] > 1e-9:
            out[k] = np.linalg.solve(M[k], S[k] @ M[k])
    return out


def _ratio_sigma(S0: np.ndarray, T: np.ndarray) -> np.ndarray:
    """``σ̄(S0^{-1} T)`` per frequency. Where ``S0`` is singular against both sizes (K0's
    integrator at DC): ``inf`` if ``T`` is not (Q removed the integral action), NaN if
    both vanish."""
    out = np.empty(T.shape[0])
    for k in range(T.shape[0]):
        s = np.linalg.svd(S0[k], compute_uv=False)
        t = float(np.linalg.norm(T[k], 2))
        if s[-1] > 1e-12 * max(s[0], t, 1e-300):
            out[k] = np.linalg.svd(np.linalg.solve(S0[k], T[k]), compute_uv=False)[0]
        else:
            out[k] = np.inf if t > 1e-12 * max(s[0], 1.0) else np.nan
    return out


def _sigma_max(S: np.ndarray) -> np.ndarray:
    """Largest singular value per frequency; NaN where ``S`` has a NaN."""
    out = np.full(S.shape[0], np.nan)
    ok = np.all(np.isfinite(S), axis=(1, 2))
    if ok.any():
        out[ok] = largest_singular_values(S[ok])
    return out


@dataclass
class GimcDesign:
    """A GIMC design: the Youla parameter, its H∞ design and the analysis of the loop.

    Analysis results are computed on first access and cached on the object.
    """

    problem: Problem
    method: str
    form: str
    design: Design
    Q: ct.StateSpace
    #: analysis frequencies (rad/s); default :func:`lmi_gimc.systems.analysis_grid`
    omega: np.ndarray | None = None
    robust: RobustSpec | None = None
    multiobjective: MultiobjectiveDesign | None = None

    def __post_init__(self) -> None:
        if self.omega is None:
            self.omega = analysis_grid(self.problem.dt)

    # -- loops -----------------------------------------------------------------------------
    @cached_property
    def loop(self) -> GimcLoop:
        return GimcLoop(as_statespace(self.problem.plant), as_statespace(self.problem.K0),
                        self.Q, k0_coprime=self.problem.k0_coprime)

    @cached_property
    def pi_loop(self) -> GimcLoop:
        """The reference loop with K0 alone (the paper's 'simple PI')."""
        return GimcLoop(as_statespace(self.problem.plant), as_statespace(self.problem.K0), None,
                        k0_coprime=self.problem.k0_coprime)

    # -- analysis --------------------------------------------------------------------------
    def _rs(self, loop: GimcLoop) -> RobustStability:
        unc = self.problem.uncertainty
        if unc is None:
            return robust_stability(loop, bound=1.0)
        return robust_stability(loop, weight=unc.weight, bound=unc.bound)

    @cached_property
    def robust_stability(self) -> dict[str, RobustStability]:
        """Small-gain test for the problem's multiplicative uncertainty, PI and GIMC
        (a constant bound 1 when the problem has no uncertainty)."""
        return {"PI": self._rs(self.pi_loop), "GIMC": self._rs(self.loop)}

    @cached_property
    def control_gain(self) -> dict[str, float]:
        """Exact ``‖T_ud‖∞`` at the nominal plant, PI and GIMC: the gain from an output
        disturbance to the plant input (``T_ud = −S0 (K0 + Q M̃)``)."""
        return {"PI": float(hinf_norm(self.pi_loop.maps()["ud"])),
                "GIMC": float(hinf_norm(self.loop.maps()["ud"]))}

    def constraints_summary(self) -> dict[str, Any] | None:
        """The robust design's constraints and every channel's exact norm (None when
        unconstrained)."""
        if self.robust is None or self.multiobjective is None:
            return None
        mo = self.multiobjective
        return {**self.robust.to_dict(), "method": mo.method, "verified": mo.verified,
                "conservative": bool(mo.info.get("conservative", True)),
                "channels": [c.summary() for c in mo.channels],
                "region": None if mo.region is None else mo.region.summary()}

    @cached_property
    def rejection_improvement_db(self) -> dict[float, float]:
        """Improvement of disturbance rejection by the inner loop, in dB, at
        :data:`REJECTION_FREQUENCIES`.

        At the nominal plant ``T_yd,GIMC = S0 (I − G_N Q M̃)`` and ``T_yd,PI = S0``, so the
        improvement is ``−20 log10 σ̄(I − G_N Q M̃(jω))`` (``M̃ = I`` for a stable G_N, see
        :mod:`lmi_gimc.coprime`; for SISO exactly ``20 log10(|T_yd,PI| / |T_yd,GIMC|)``;
        defined at ω = 0 even though both loops reject a constant disturbance completely
        there).
        """
        w = np.asarray(REJECTION_FREQUENCIES, dtype=float)
        imp = self._improvement(w)
        if self.problem.dt:  # at or above the Nyquist frequency a response repeats itself
            imp = np.where(w < math.pi / self.problem.dt, imp, np.nan)
        return dict(zip(REJECTION_FREQUENCIES, imp.tolist(), strict=True))

    def _improvement(self, w):
        # I − G_N Q M̃ = M̃^{-1} (I − Ñ Q) M̃ from the responses of the factors (finite at
        # poles of G_N on the axis for SISO); the solves scale with the cube of each
        # factor's order rather than of their sum
        if self.problem.k0_coprime:  # Ṽ^{-1} enters: the ratio of the loops' responses
            with np.errstate(divide="ignore"):
                return -20 * np.log10(_ratio_sigma(
                    frequency_response(self.pi_loop.maps()["yd"], w),
                    frequency_response(self.loop.maps()["yd"], w)))
        M, N = left_coprime(self.loop.G_N)[:2]
        G = frequency_response(N, w)
        S = np.eye(G.shape[1])[None] - G @ frequency_response(self.Q, w)
        if M.nstates and S.shape[1] > 1:
            S = _similar(frequency_response(M, w), S)
        s = np.abs(S[:, 0, 0]) if S.shape[1:] == (1, 1) else _sigma_max(S)
        with np.errstate(divide="ignore"):
            return -20 * np.log10(s)

    @cached_property
    def max_rejection_improvement(self) -> tuple[float, float]:
        """Largest improvement on the analysis grid: ``(dB, frequency rad/s)``."""
        imp = self._improvement(self.omega)
        k = int(np.nanargmax(imp))
        return float(imp[k]), float(self.omega[k])

    @cached_property
    def tracking_deviation(self) -> float:
        """max_ω |T_yr,GIMC − T_yr,PI| at the nominal plant (0 up to rounding: Q does not
        touch the reference response)."""
        a = frequency_response(self.pi_loop.maps()["yr"], self.omega)
        b = frequency_response(self.loop.maps()["yr"], self.omega)
        return float(np.max(np.abs(a - b)))

    @cached_property
    def responses(self) -> dict[str, TimeResponse]:
        """Nominal time responses of the problem's scenario, PI and GIMC."""
        sc = self.problem.scenario
        return {"PI": simulate(self.pi_loop, sc), "GIMC": simulate(self.loop, sc)}

    @property
    def kind(self) -> str:
        """``"gimc"`` (a plain mixed-sensitivity design is ``"mixed_sensitivity"``)."""
        return "gimc"

    @cached_property
    def implementability(self) -> Implementability:
        """Peak control and |Q(j∞)| (against K0 alone), ‖Q‖∞, the fastest pole of Q and the
        sample time it needs, with warnings for extreme values
        (:func:`lmi_gimc.gimc.implementability`)."""
        return implementability(self.Q, self.design.plant,
                                peak_control=peak_control(self.responses["GIMC"]),
                                reference=self.loop.K0,
                                peak_control_reference=peak_control(self.responses["PI"]),
                                name="Q")

    def summary(self) -> dict[str, Any]:
        """Plain-data summary (JSON-serialisable) of the design and its analysis."""
        max_imp, max_w = self.max_rejection_improvement
        return {
            "problem": self.problem.name,
            "method": self.method,
            "form": self.form,
            "k0_factors": "coprime" if self.problem.k0_coprime else "identity",
            **design_fields(self.design),
            "Q_order": int(self.Q.nstates),
            "Q_poles": pole_list(self.Q),
            "fastest_Q_pole": self.design.fastest_controller_pole,
            "robust_stability": {k: v.to_dict() for k, v in self.robust_stability.items()},
            "control_gain": {k: json_number(v) for k, v in self.control_gain.items()},
            "constraints": self.constraints_summary(),
            "rejection_improvement_db": {str(k): json_number(v) for k, v in
                                         self.rejection_improvement_db.items()},
            "max_rejection_improvement_db": json_number(max_imp),
            "max_rejection_improvement_frequency": max_w,
            "tracking_deviation": self.tracking_deviation,
            "tracking": {k: {m: json_number(x) for m, x in r.metrics.items()}
                         for k, r in self.responses.items()},
            "implementability": self.implementability.to_dict(),
            "info": info_fields(self.design),
        }
