"""Robust GIMC design: the mixed-sensitivity cost of Q under robust-stability,
control-gain and pole constraints.

The Q-design plant of :func:`lmi_gimc.gimc_plant` is stacked with the rows of the
closed-form plant that carry the constrained maps, all driven by the same ``[d; v]`` and
measuring the same residual ``f = d`` (``f = M̃ d`` for an unstable G_N: closed form only;
``P22 = 0``, so every map is affine in Q and the
closed-loop poles are the plant's and Q's):

* ``z_T = W_Δ T d``, ``T = S0 G_N (K0 + Q M̃)`` (``M̃ = I`` for a stable G_N,
  :mod:`lmi_gimc.coprime`; ``Ṽ^{-1} Q M̃`` with ``k0_factors = "coprime"``):
  ``‖W_Δ T‖∞ ≤ 1`` is the small-gain
  condition for the problem's multiplicative uncertainty (``W_Δ = bound · weight``);
* ``z_u = T_ud d``, ``T_ud = −S0 (K0 + Q M̃)``: ``‖T_ud‖∞ ≤ control_bound``, the gain from
  an output disturbance to the plant input at the nominal plant;
* Q's poles in ``|s| ≤ pole_radius``.

Then :func:`lmi_gimc.multiobjective` minimises the problem's weighted cost subject to
them: ``method="lmi"`` (state-space SGC LMIs, one common Lyapunov matrix, Q of the
plant's order) or ``method="youla"`` (Q over a Laguerre basis: one LMI per channel, or
with ``youla_program="grid"`` — also the ``[design]`` key — the gridded SOCP with every
channel a constraint, :mod:`lmi_gimc.synthesis.multiobjective.youla_grid`).
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

import control as ct
import numpy as np

from .bases import Laguerre
from .coprime import left_coprime
from .errors import AssumptionError, InfeasibleError, OptionError, ProblemError
from .formulation import gimc_plant
from .problem import Problem
from .synthesis.multiobjective import Hinf, MultiobjectiveDesign, Region, multiobjective
from .systems import as_statespace, poles, ss_matrices, statespace

__all__ = ["RobustSpec", "robust_spec", "robust_plant", "design_robust", "default_laguerre",
           "ROBUST_KEYS", "DEFAULT_LAGUERRE_ORDER"]

#: keys of a problem file's ``[design]`` table read here
ROBUST_KEYS = ("robust_stability", "control_bound", "pole_radius")
#: Order of the Laguerre basis of ``method="youla"`` unless given (its pole: see
#: :func:`default_laguerre`)
DEFAULT_LAGUERRE_ORDER = 12


@dataclass(frozen=True)
class RobustSpec:
    """The constraints of a robust GIMC design (all optional).

    ``robust_stability``: ``‖W_Δ T‖∞ ≤ 1``; ``control_bound``: ``‖T_ud‖∞`` bound (plant
    input units per unit of output disturbance); ``pole_radius``: Q's poles in
    ``|s| ≤ pole_radius`` (rad/s).
    """

    robust_stability: bool = False
    control_bound: float | None = None
    pole_radius: float | None = None

    @property
    def active(self) -> bool:
        return bool(self.robust_stability or self.control_bound is not None
                    or self.pole_radius is not None)

    def to_dict(self) -> dict:
        return {"robust_stability": self.robust_stability,
                "control_bound": self.control_bound, "pole_radius": self.pole_radius}


def _positive(value, name: str, fail) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and value > 0):
        raise fail(name, f"expected a positive finite number, got {value!r}")
    return float(value)


def robust_spec(problem: Problem, robust_stability=None, control_bound=None,
                pole_radius=None) -> RobustSpec:
    """The constraints from the arguments, else from ``problem.design``.

    Raises OptionError naming a bad argument, ProblemError naming ``design.<key>`` for a
    bad value in the problem file.
    """
    table = problem.design
    given = {"robust_stability": robust_stability, "control_bound": control_bound,
             "pole_radius": pole_radius}
    values = {}
    for key, arg in given.items():
        if arg is not None:
            values[key] = (arg, lambda k, m: OptionError(f"{k}: {m}"))
        elif key in table:
            values[key] = (table[key], lambda k, m: ProblemError(
                m, file=problem.path, key=f"design.{k}"))
    rs = values.get("robust_stability", (False, None))
    if not isinstance(rs[0], bool):
        raise rs[1]("robust_stability", f"expected true or false, got {rs[0]!r}")
    bounds = {k: _positive(values[k][0], k, values[k][1])
              for k in ("control_bound", "pole_radius") if k in values}
    return RobustSpec(rs[0], bounds.get("control_bound"), bounds.get("pole_radius"))


def uncertainty_weight(problem: Problem) -> ct.StateSpace:
    """``W_Δ`` (SISO): the uncertainty's weight times its bound; ``1`` without one."""
    unc = problem.uncertainty
    if unc is None:
        return as_statespace(ct.tf([1.0], [1.0]))
    if unc.weight is None:
        return as_statespace(ct.tf([float(unc.bound)], [1.0]))
    W = as_statespace(unc.weight)
    if (W.noutputs, W.ninputs) != (1, 1):
        raise OptionError("robust_stability: a matrix uncertainty weight is not supported "
                          "(give a SISO weight)")
    return W * float(unc.bound)


def _stack(Pa, Pb, rows_b: list[int], nmeas: int):
    """``Pa``'s outputs with the rows ``rows_b`` of ``Pb`` inserted before the
    measurement (same inputs; block-diagonal states)."""
    Aa, Ba, Ca, Da = ss_matrices(Pa)
    Ab, Bb, Cb, Db = ss_matrices(Pb)
    na, nb, za = Aa.shape[0], Ab.shape[0], Pa.noutputs - nmeas
    A = np.block([[Aa, np.zeros((na, nb))], [np.zeros((nb, na)), Ab]])
    C = np.block([[Ca[:za], np.zeros((za, nb))], [np.zeros((len(rows_b), na)), Cb[rows_b]],
                  [Ca[za:], np.zeros((nmeas, nb))]])
    D = np.vstack([Da[:za], Db[rows_b], Da[za:]])
    return statespace(A, np.vstack([Ba, Bb]), C, D, Pa.dt)


def robust_plant(problem: Problem, form: str, spec: RobustSpec):
    """The stacked Q-design plant and its row sets: ``(P, rows)`` with ``rows`` keys
    ``"objective"``, ``"robust_stability"``, ``"control"`` (present when constrained)."""
    G, K0 = problem.plant, problem.K0
    ny, nu = problem.ny, problem.nu
    if form == "open" and left_coprime(G).L.any():
        raise OptionError("form: robust constraints on an unstable plant need form "
                          "'closed' (the open form designs Q on the factor Ñ as if it acted "
                          "on d; the loop's maps have it act on the residual f = M̃ d)")
    if spec.robust_stability and ny * nu != 1 and problem.uncertainty is not None and \
            problem.uncertainty.kind == "multiplicative":
        raise OptionError("robust_stability: for a MIMO plant only output_multiplicative "
                          "uncertainty is supported (T is the output map)")
    P = gimc_plant(G, K0, problem.W1, problem.W2, problem.W3, form=form,
                   k0_coprime=problem.k0_coprime)
    rows = {"objective": list(range(P.noutputs - ny))}
    Pc = gimc_plant(G, K0, None, ct.tf([1.0], [1.0]),
                    uncertainty_weight(problem) if spec.robust_stability else None,
                    form="closed", k0_coprime=problem.k0_coprime)
    # closed-form rows: [z2 = T_ud d (nu); z3 = W_Δ T d (ny) if present; f]
    n0 = len(rows["objective"])
    extra: list[int] = []
    if spec.control_bound is not None:
        rows["control"] = list(range(n0, n0 + nu))
        extra += list(range(nu))
    if spec.robust_stability:
        start = n0 + len(extra)
        rows["robust_stability"] = list(range(start, start + ny))
        extra += list(range(nu, nu + ny))
    return (_stack(P, Pc, extra, ny) if extra else P), rows


def _constraints(spec: RobustSpec, rows: dict) -> list[tuple[str, Hinf]]:
    """``(key, channel)`` of each active constraint, in the order given to the design."""
    out = []
    if spec.robust_stability:
        out.append(("robust_stability", Hinf(z=rows["robust_stability"], bound=1.0)))
    if spec.control_bound is not None:
        out.append(("control_bound", Hinf(z=rows["control"], bound=spec.control_bound)))
    return out


#: the constrained map of each key, as the messages name it, and what relaxes it
_MAPS = {"robust_stability": ("W_Δ T", "a smaller [uncertainty] bound or weight"),
         "control_bound": ("T_ud", "a control_bound above that value")}


def _named(err, keys: list[str], bounds: list[float], method: str):
    """The structural refusal of :func:`lmi_gimc.multiobjective` in the problem's terms."""
    key, bound = keys[err.constraint], bounds[err.constraint]
    name, relax = _MAPS[key]
    what = (f"{key}: |{name}({err.point.split(' = ')[1]})| = {err.gain:.9g} for every Q, "
            f"so ‖{name}‖∞ ≥ {err.gain:.9g} (Q has no effect at {err.point}: K0's integral "
            "action or the plant's roll-off fix the gain there)")
    if isinstance(err, InfeasibleError):
        return InfeasibleError(f"{what}, above the bound {bound:g}", status="infeasible",
                               hint=relax)
    return AssumptionError(f"{what}: the bound {bound:g} can only be met with equality, "
                           f"which the strict LMIs of method {method!r} exclude; use method "
                           "'youla'")


def default_laguerre(problem: Problem, spec: RobustSpec) -> Laguerre:
    """The Laguerre basis of the Youla route: the problem's ``[design.laguerre]``
    (``pole``, ``order``), else the plant's time scale — the geometric mean of the
    magnitudes of G_N's nonzero poles (1 rad/s without any), capped at half the pole
    radius — and :data:`DEFAULT_LAGUERRE_ORDER` functions. A given pole outside the pole
    radius is refused by the design (the basis poles are Q's).
    """
    table = problem.design.get("laguerre")
    if table is not None:
        return Laguerre(float(table["pole"]), int(table["order"]))
    mags = np.abs(poles(as_statespace(problem.plant)))
    mags = mags[mags > 0]
    pole = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    if spec.pole_radius is not None:
        pole = min(pole, spec.pole_radius / 2)
    return Laguerre(pole, DEFAULT_LAGUERRE_ORDER)


def design_robust(problem: Problem, method: str, form: str, spec: RobustSpec,
                  **options) -> MultiobjectiveDesign:
    """Minimise the problem's cost subject to ``spec`` (:func:`lmi_gimc.multiobjective`).

    ``method``: ``"lmi"`` (SGC) or ``"youla"`` (``basis=`` an
    :class:`lmi_gimc.bases.Basis`, default :func:`default_laguerre`).
    Raises OptionError for another method or a plant pole outside ``pole_radius``.
    """
    if method not in ("lmi", "youla"):
        raise OptionError(f"method: robust constraints (robust_stability, control_bound, "
                          f"pole_radius) need method 'lmi' or 'youla', got {method!r}")
    accepted = set(inspect.signature(multiobjective).parameters) - {
        "P", "nmeas", "ncon", "minimize", "constraints", "region", "method"}
    unknown = sorted(set(options) - accepted)
    if unknown:
        raise OptionError(f"{unknown[0]}: not an option of the constrained design "
                          f"(lmi_gimc.multiobjective takes {sorted(accepted)})")
    P, rows = robust_plant(problem, form, spec)
    region = None
    if spec.pole_radius is not None:
        region = Region(radius=spec.pole_radius)
        fast = float(np.max(np.abs(poles(P)))) if P.nstates else 0.0
        if fast > spec.pole_radius:
            raise OptionError(f"pole_radius: the Q-design plant has a pole of magnitude "
                              f"{fast:.4g} rad/s > {spec.pole_radius:g} (the closed-loop "
                              "poles include the plant's)")
    if method == "youla" and "youla_program" in problem.design:
        options.setdefault("youla_program", problem.design["youla_program"])
    if method == "youla" and options.get("basis") is None:
        options["basis"] = default_laguerre(problem, spec)
    named = _constraints(spec, rows)
    try:
        return multiobjective(P, problem.ny, problem.nu, minimize=Hinf(z=rows["objective"]),
                              constraints=[c for _, c in named], region=region,
                              method=method, **options)
    except (AssumptionError, InfeasibleError) as err:
        if getattr(err, "constraint", None) is None:
            raise
        raise _named(err, [k for k, _ in named], [c.bound for _, c in named],
                     method) from err
