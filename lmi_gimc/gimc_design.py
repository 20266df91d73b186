"""From a Problem to a verified, analysed GIMC design (or a plain mixed-sensitivity one).

``design_gimc(problem, method=...)`` builds the Q-design plant (:func:`gimc_plant`),
synthesises it with the chosen method (:func:`lmi_gimc.hinfsyn`), turns the controller
into the Youla parameter Q and assembles the GIMC loop for analysis. Everything here is
numerics: no printing, no files (see :mod:`lmi_gimc.report` and :mod:`lmi_gimc.cli`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import control as ct
import numpy as np

from .errors import ProblemError
from .formulation import GIMC_FORMS, gimc_plant, mixed_sensitivity_plant, q_from_controller
from .gimc import (
    GimcLoop,
    Implementability,
    RobustStability,
    implementability,
    robust_stability,
)
from .gimc_robust import RobustSpec, design_robust, robust_spec
from .norms import hinf_norm
from .problem import Problem
from .simulate import TimeResponse, simulate
from .synthesis import Design, hinfsyn
from .synthesis.multiobjective import MultiobjectiveDesign
from .systems import as_statespace, frequency_response, poles

__all__ = ["design_gimc", "GimcDesign", "problem_plant", "youla_specs_from_problem",
           "REJECTION_FREQUENCIES", "YOULA_SPEC_KEYS"]

#: Frequencies (rad/s) at which the disturbance-rejection improvement is reported
#: (0 is the DC value of the inner-loop factor, finite even where both loops reject fully).
REJECTION_FREQUENCIES = (0.0, 0.1, 1.0, 10.0)


def problem_plant(problem: Problem, form: str | None = None):
    """The generalized plant a Problem asks for: ``(P, nmeas, ncon, kind)``.

    With a K0 the GIMC Q-design plant (``kind="gimc"``, form from the argument, else
    ``problem.design["form"]``, else ``"open"``); without one the plain
    mixed-sensitivity plant of the plant and weights (``kind="mixed_sensitivity"``).
    """
    if problem.K0 is not None:
        form = form or problem.design.get("form", "open")
        if form not in GIMC_FORMS:
            raise ProblemError(f"form must be one of {GIMC_FORMS}, got {form!r}",
                               file=problem.path, key="design.form")
        P = gimc_plant(problem.plant, problem.K0, problem.W1, problem.W2, problem.W3, form=form)
        return P, problem.ny, problem.nu, "gimc"
    P = mixed_sensitivity_plant(problem.plant, problem.W1, problem.W2, problem.W3)
    return P, problem.ny, problem.nu, "mixed_sensitivity"


#: Keys of the ``[design.youla]`` table of a problem file (convex specs of the Youla method).
YOULA_SPEC_KEYS = ("integral_action", "dc_gain", "high_frequency_gain", "peak_control",
                   "disturbance_envelope")


def youla_specs_from_problem(problem: Problem) -> list:
    """Convex specifications for the Youla method from the ``[design.youla]`` table.

    ``integral_action = true``
        ``Q(0) = G_N(0)⁻¹``: the inner IMC loop alone rejects constant disturbances.
    ``dc_gain = q0``
        ``Q(0) = q0`` (SISO).
    ``high_frequency_gain = {bound = b, omega_min = w}``
        ``|Q(jω)| ≤ b`` for ω ≥ w (noise amplification).
    ``peak_control = {bound = b, horizon = T, n_points = N}``
        ``|v(t)| ≤ b`` for a unit output-disturbance step, ``v = −Q f`` the inner control.
    ``disturbance_envelope = {settling_time = ts, band = e, undershoot = m, horizon = T,
    n_points = N}``
        The nominal GIMC output after a unit output-disturbance step,
        ``S0 (1 − G_N Q)``: ``|y(t)| ≤ e`` for ``t ≥ ts`` and ``y(t) ≥ −m`` throughout.

    Raises :class:`ProblemError` naming ``design.youla.<key>`` for unknown keys or bad values.
    """
    from .synthesis.youla import (
        Channel,
        DCGain,
        HighFrequencyGain,
        IntegralAction,
        PeakControl,
        StepEnvelope,
    )

    table = problem.design.get("youla", {})
    file = problem.path
    if not isinstance(table, dict):
        raise ProblemError("must be a table", file=file, key="design.youla")
    import difflib

    def fail(key, msg):
        return ProblemError(msg, file=file, key=f"design.youla.{key}")

    def num(key, sub, value, positive=True):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value) or (positive and value <= 0):
            raise fail(f"{key}.{sub}" if sub else key,
                       f"expected a finite {'positive ' if positive else ''}number, got {value!r}")
        return float(value)

    def sub_table(key, value, allowed, required):
        if not isinstance(value, dict):
            raise fail(key, f"expected a table with keys {allowed}, got {value!r}")
        for k in value:
            if k not in allowed:
                close = difflib.get_close_matches(k, allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise fail(f"{key}.{k}", f"unknown key {k!r}{hint}; allowed {allowed}")
        for k in required:
            if k not in value:
                raise fail(key, f"missing key {k!r}")
        return value

    def times(key, value):
        horizon = num(key, "horizon", value.get("horizon", problem.scenario.horizon))
        n = value.get("n_points", 200)
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise fail(f"{key}.n_points", f"expected an integer >= 2, got {n!r}")
        return np.linspace(0.0, horizon, n)

    specs = []
    for key, value in table.items():
        if key not in YOULA_SPEC_KEYS:
            close = difflib.get_close_matches(key, YOULA_SPEC_KEYS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise fail(key, f"unknown Youla specification {key!r}{hint}; known: "
                       f"{', '.join(YOULA_SPEC_KEYS)}")
        if key == "integral_action":
            if not isinstance(value, bool):
                raise fail(key, f"expected true or false, got {value!r}")
            if value:
                specs.append(IntegralAction(problem.plant, name="integral_action"))
        elif key == "dc_gain":
            # Qy = −Q on the GIMC plant
            specs.append(DCGain(-num(key, "", value, positive=False), name="dc_gain"))
        elif key == "high_frequency_gain":
            v = sub_table(key, value, ("bound", "omega_min"), ("bound", "omega_min"))
            specs.append(HighFrequencyGain(num(key, "bound", v["bound"]),
                                           num(key, "omega_min", v["omega_min"]),
                                           name="high_frequency_gain"))
        elif key == "peak_control":
            v = sub_table(key, value, ("bound", "horizon", "n_points"), ("bound",))
            specs.append(PeakControl(num(key, "bound", v["bound"]), times(key, v),
                                     name="peak_control"))
        elif key == "disturbance_envelope":
            v = sub_table(key, value, ("settling_time", "band", "undershoot", "horizon",
                                       "n_points"), ("settling_time", "band"))
            t = times(key, v)
            ts = num(key, "settling_time", v["settling_time"])
            band = num(key, "band", v["band"])
            under = num(key, "undershoot", v.get("undershoot", math.inf)) \
                if "undershoot" in v else math.inf
            upper = np.where(t >= ts, band, math.inf)
            lower = np.where(t >= ts, -band, -under)
            G = as_statespace(problem.plant)
            S0 = ct.feedback(ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                   np.eye(1)), as_statespace(problem.K0) * G)
            # y = S0 (1 − G_N Q) d = S0 (1 + G_N Qy) d  with Qy = −Q
            specs.append(StepEnvelope(t=t, lower=lower, upper=upper,
                                      channel=Channel(T0=S0, T1=S0 * G, T2=1.0),
                                      name="disturbance_envelope"))
    return specs


def design_gimc(problem: Problem, method: str = "lmi", *, form: str | None = None,
                robust_stability: bool | None = None, control_bound: float | None = None,
                pole_radius: float | None = None, **options) -> GimcDesign:
    """Design the GIMC Youla parameter Q of ``problem`` with ``method``.

    Parameters
    ----------
    problem : Problem
        Must have a K0 (the outer controller) and a stable plant.
    method : {"lmi", "riccati", "youla"}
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
    form = form or problem.design.get("form", "open")
    if spec.active:
        problem_plant(problem, form)  # checks the form
        mo = design_robust(problem, method, form, spec, **options)
        return GimcDesign(problem=problem, method=method, form=form, design=mo.design,
                          Q=q_from_controller(mo.controller), robust=spec,
                          multiobjective=mo)
    P, nmeas, ncon, _ = problem_plant(problem, form)
    if method == "youla" and "specs" not in options:
        options["specs"] = youla_specs_from_problem(problem)
    design = hinfsyn(P, nmeas, ncon, method=method, **options)
    Q = q_from_controller(design.controller)
    return GimcDesign(problem=problem, method=method, form=form, design=design, Q=Q)


_PI_RS: dict[tuple, RobustStability] = {}


def _pi_key(loop: GimcLoop, unc) -> tuple:
    """Exact identity of (G_N, K0, uncertainty): their realisations' bytes."""
    def ss_bytes(sys):
        return tuple(np.ascontiguousarray(M, dtype=float).tobytes() + bytes(str(np.shape(M)),
                                                                            "ascii")
                     for M in (sys.A, sys.B, sys.C, sys.D)) + (str(sys.dt),)
    if unc is None:
        u: tuple = ("bound", 1.0)
    elif unc.weight is not None:
        u = ("weight",) + ss_bytes(as_statespace(unc.weight)) + (unc.bound,)
    else:
        u = ("bound", float(unc.bound))
    return ss_bytes(loop.G_N) + ss_bytes(loop.K0) + u


@dataclass
class GimcDesign:
    """A GIMC design: the Youla parameter, its H∞ design and the analysis of the loop.

    Analysis results are computed on first access and cached.
    """

    problem: Problem
    method: str
    form: str
    design: Design
    Q: ct.StateSpace
    omega: np.ndarray = field(default_factory=lambda: np.logspace(-3, 4, 1400))
    robust: RobustSpec | None = None
    multiobjective: MultiobjectiveDesign | None = None

    # -- loops -----------------------------------------------------------------------------
    @cached_property
    def loop(self) -> GimcLoop:
        return GimcLoop(as_statespace(self.problem.plant), as_statespace(self.problem.K0),
                        self.Q)

    @cached_property
    def pi_loop(self) -> GimcLoop:
        """The reference loop with K0 alone (the paper's 'simple PI')."""
        return GimcLoop(as_statespace(self.problem.plant), as_statespace(self.problem.K0), None)

    # -- analysis --------------------------------------------------------------------------
    def _rs(self, loop: GimcLoop) -> RobustStability:
        unc = self.problem.uncertainty
        if unc is None:
            return robust_stability(loop, bound=1.0)
        return robust_stability(loop, weight=unc.weight, bound=unc.bound) if unc.weight \
            is not None else robust_stability(loop, bound=unc.bound)

    @cached_property
    def robust_stability(self) -> dict[str, RobustStability]:
        """Small-gain test for the problem's multiplicative uncertainty, PI and GIMC.

        The PI figure depends on G_N, K0 and the uncertainty only; it is kept per process
        for the last few of them (a sweep over the weights computes it once).
        """
        key = _pi_key(self.pi_loop, self.problem.uncertainty)
        pi = _PI_RS.get(key)
        if pi is None:
            pi = _PI_RS[key] = self._rs(self.pi_loop)
            while len(_PI_RS) > 16:
                _PI_RS.pop(next(iter(_PI_RS)))
        return {"PI": pi, "GIMC": self._rs(self.loop)}

    @cached_property
    def control_gain(self) -> dict[str, float]:
        """Exact ``‖T_ud‖∞`` at the nominal plant, PI and GIMC: the gain from an output
        disturbance to the plant input (``T_ud = −S0 (K0 + Q)``)."""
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

        At the nominal plant ``T_yd,GIMC = S0 (I − G_N Q)`` and ``T_yd,PI = S0``, so the
        improvement is ``−20 log10 σ̄(I − G_N Q(jω))`` (for SISO exactly
        ``20 log10(|T_yd,PI| / |T_yd,GIMC|)``; defined at ω = 0 even though both loops
        reject a constant disturbance completely there).
        """
        w = np.asarray(REJECTION_FREQUENCIES, dtype=float)
        return dict(zip(REJECTION_FREQUENCIES, self._improvement(w).tolist(), strict=True))

    def _improvement(self, w):
        # I − G_N(jω) Q(jω) from the two factors' responses: the same values as the
        # response of the product's realisation, at a fraction of the cost (the solves
        # scale with the cube of each factor's order, not of their sum)
        G = frequency_response(self.loop.G_N, w)
        S = np.eye(G.shape[1])[None] - G @ frequency_response(self.Q, w)
        s = np.abs(S[:, 0, 0]) if S.shape[1:] == (1, 1) else \
            np.linalg.svd(S, compute_uv=False)[:, 0]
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
        def peak(r: TimeResponse) -> float:
            return float(np.max(np.abs(r.U))) if r.U.size else 0.0

        return implementability(self.Q, self.design.plant,
                                peak_control=peak(self.responses["GIMC"]),
                                reference=self.loop.K0,
                                peak_control_reference=peak(self.responses["PI"]), name="Q")

    def summary(self) -> dict[str, Any]:
        """Plain-data summary (JSON-serialisable) of the design and its analysis."""
        d = self.design
        q_poles = poles(self.Q)
        rs = self.robust_stability
        max_imp, max_w = self.max_rejection_improvement

        def clean(x):
            if isinstance(x, float) and (math.isnan(x) or math.isinf(x)):
                return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
            return x

        return {
            "problem": self.problem.name,
            "method": self.method,
            "form": self.form,
            "gamma_method": d.gamma_opt,
            "gamma_opt_accuracy": d.gamma_opt_accuracy,
            "gamma_target": d.gamma_target,
            "gamma_exact": clean(d.gamma),
            "stable": d.stable,
            "verified": d.verified,
            "Q_order": int(self.Q.nstates),
            "Q_poles": [[float(p.real), float(p.imag)] for p in
                        sorted(q_poles, key=lambda z: (abs(z), z.imag))],
            "fastest_Q_pole": float(np.max(np.abs(q_poles))) if q_poles.size else 0.0,
            "robust_stability": {k: {"peak": clean(v.peak), "margin": clean(v.margin),
                                     "holds": v.holds, "peak_frequency": clean(v.peak_frequency)}
                                 for k, v in rs.items()},
            "control_gain": self.control_gain,
            "constraints": self.constraints_summary(),
            "rejection_improvement_db": {str(k): clean(v) for k, v in
                                         self.rejection_improvement_db.items()},
            "max_rejection_improvement_db": clean(max_imp),
            "max_rejection_improvement_frequency": max_w,
            "tracking_deviation": self.tracking_deviation,
            "tracking": {k: {m: clean(x) for m, x in r.metrics.items()}
                         for k, r in self.responses.items()},
            "implementability": self.implementability.to_dict(),
            "info": {k: clean(v) for k, v in d.info.items()
                     if isinstance(v, (int, float, str, bool)) or v is None},
        }
