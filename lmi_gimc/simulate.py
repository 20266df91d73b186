"""Time responses of a GIMC loop and sampled perturbed plants.

Responses to the scenario's steps are computed exactly by superposition of step responses
(a step applied at ``t0`` with amplitude ``a`` contributes ``a·s(t − t0)``), so no
interpolation of a discontinuous input blurs the disturbance edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from .errors import OptionError, SystemError_
from .gimc import GimcLoop
from .norms import hinf_norm
from .problem import Scenario
from .systems import as_statespace, is_stable, ss_matrices, step_responses

__all__ = [
    "TimeResponse",
    "simulate",
    "response_metrics",
    "PerturbedPlant",
    "sample_perturbed_plants",
    "monte_carlo",
    "PERTURBATION_KINDS",
]


@dataclass
class TimeResponse:
    """Sampled signals of one simulation.

    ``y``, ``r``, ``d`` have shape ``(len(t),)`` for the first output channel (the
    figures and metrics are about it); ``Y``, ``U`` hold every channel, shape
    ``(len(t), ny)`` and ``(len(t), nu)``.
    """

    t: np.ndarray
    r: np.ndarray
    d: np.ndarray
    y: np.ndarray
    u: np.ndarray
    f: np.ndarray
    Y: np.ndarray
    U: np.ndarray
    metrics: dict = field(default_factory=dict)


def _step_matrix(sys: ct.StateSpace, t: np.ndarray) -> np.ndarray:
    """Step responses of every input→output pair: array (n_outputs, n_inputs, len(t))."""
    A, B, C, D = ss_matrices(sys)
    return np.moveaxis(step_responses(A, B, C, D, sys.dt or 0, t), 0, -1)


def _shifted(t: np.ndarray, s: np.ndarray, t0: float) -> np.ndarray:
    """s(t − t0) for t ≥ t0, 0 before (linear interpolation between samples)."""
    out = np.interp(t - t0, t, s, left=0.0)
    out[t < t0] = 0.0
    return out


DEFAULT_POINTS = 2001


def simulate(loop: GimcLoop, scenario: Scenario, G=None, *, seed: int = 0) -> TimeResponse:
    """Simulate a :class:`lmi_gimc.problem.Scenario` on plant ``G`` (default nominal).

    Steps of the reference (every output channel, ``scenario.reference_vector``) and of
    the disturbance (output or input, ``scenario.disturbance_at``) are superposed exactly.
    With ``noise_std > 0`` white measurement noise (seeded by ``seed``, held constant
    over each sample) is added to the measured output; the true output then responds as
    ``(T_yd − I)·n`` since the controller sees ``y + n``.
    """
    t = np.linspace(0.0, float(scenario.horizon), int(scenario.n_points or DEFAULT_POINTS))
    CL = loop.closed_loop(G)
    ny, nu = loop.G_N.noutputs, loop.G_N.ninputs
    steps = _step_matrix(CL, t)  # outputs [y; u; f], inputs [r; d; d_u]
    ar, tr = scenario.reference_vector(ny), float(scenario.reference_time)
    at_input = getattr(scenario, "disturbance_at", "output") == "input"
    ad = scenario.disturbance_vector(nu if at_input else ny)
    td = scenario.disturbance_time
    d_cols = range(2 * ny, 2 * ny + nu) if at_input else range(ny, 2 * ny)
    out = np.zeros((CL.noutputs, len(t)))
    for j in range(ny):
        if ar[j] != 0:
            out += ar[j] * np.array([_shifted(t, steps[i, j], tr) for i in range(CL.noutputs)])
    if td is not None:
        for k, j in enumerate(d_cols):
            if ad[k] != 0:
                out += ad[k] * np.array([_shifted(t, steps[i, j], float(td))
                                         for i in range(CL.noutputs)])
    if getattr(scenario, "noise_std", 0.0) > 0:
        rng = np.random.default_rng(seed)
        n = scenario.noise_std * rng.standard_normal((ny, len(t)))
        U = np.zeros((CL.ninputs, len(t)))
        U[ny:2 * ny] = n  # as an output disturbance on the measurement ...
        resp = ct.forced_response(CL, T=t, U=U, squeeze=False)
        noise_out = np.asarray(resp.outputs).reshape(CL.noutputs, len(t))
        noise_out[:ny] -= n  # ... that the true output does not contain
        out += noise_out
    Y, Uc, F = out[:ny].T, out[ny:ny + nu].T, out[ny + nu:].T
    r = np.where(t >= tr, ar[0], 0.0)
    if td is None:
        d = np.zeros_like(t)
    else:
        d = np.where(t >= td, ad[0], 0.0)
    resp = TimeResponse(t=t, r=r, d=d, y=Y[:, 0], u=Uc[:, 0], f=F[:, 0], Y=Y, U=Uc)
    resp.metrics = response_metrics(resp, scenario)
    return resp


def response_metrics(resp: TimeResponse, scenario: Scenario,
                     settle_band: float = 0.02) -> dict[str, float]:
    """Tracking and rejection figures of a :class:`TimeResponse`.

    * ``overshoot_percent`` — peak of y above the reference step before the disturbance;
    * ``settling_time`` — time after the reference step until y stays within
      ``settle_band`` (2 %) of the step (before the disturbance);
    * ``iae`` — ∫|r − y| dt over the horizon;
    * ``disturbance_peak`` — largest |y − y(t_d⁻)| after the disturbance step;
    * ``disturbance_recovery_time`` — time after the disturbance until y is back within
      the band of the reference;
    * ``steady_state_error`` — |r − y| at the end of the horizon;
    * ``peak_control`` — max |u|.
    """
    t, y, r = resp.t, resp.y, resp.r
    ar = float(scenario.reference_vector(1)[0])
    tr = float(scenario.reference_time)
    td = np.inf if scenario.disturbance_time is None else float(scenario.disturbance_time)
    before = (t >= tr) & (t < td)
    after = t >= td
    out: dict[str, float] = {}
    if np.any(before) and ar != 0:
        yb = y[before]
        out["overshoot_percent"] = float(max(0.0, (np.max(yb * np.sign(ar)) - abs(ar))
                                             / abs(ar) * 100.0))
        outside = np.abs(yb - ar) > settle_band * abs(ar)
        tb = t[before]
        if not outside.any():
            out["settling_time"] = 0.0
        elif outside[-1]:
            out["settling_time"] = float("nan")  # not settled before the disturbance
        else:
            out["settling_time"] = float(tb[np.nonzero(outside)[0][-1] + 1] - tr)
    out["iae"] = float(np.trapezoid(np.abs(r - y), t))
    if np.any(after):
        k = max(int(np.argmax(after)) - 1, 0)
        dev = np.abs(y[after] - y[k])
        out["disturbance_peak"] = float(np.max(dev))
        band = settle_band * max(abs(ar), abs(float(resp.d[-1])), 1e-12)
        outside = np.abs(y[after] - r[after]) > band
        ta = t[after]
        if not outside.any():
            out["disturbance_recovery_time"] = 0.0
        elif outside[-1]:
            out["disturbance_recovery_time"] = float("nan")
        else:
            out["disturbance_recovery_time"] = float(ta[np.nonzero(outside)[0][-1] + 1] - td)
    out["steady_state_error"] = float(abs(r[-1] - y[-1]))
    out["peak_control"] = float(np.max(np.abs(resp.u)))
    return out


@dataclass(frozen=True)
class PerturbedPlant:
    """A sampled plant ``G = G_N (1 + Δ)`` with its exact ``‖Δ‖∞`` (SISO)."""

    G: ct.StateSpace
    kind: str
    delta_norm: float


#: Kinds of perturbation :func:`sample_perturbed_plants` draws.
PERTURBATION_KINDS = ("gain", "lag", "poles")


def _check_sampling(n, bound, kinds) -> None:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise OptionError(f"n must be an integer >= 0, got {n!r}")
    if isinstance(bound, bool) or not isinstance(bound, (int, float)) or not (
            math.isfinite(bound) and bound > 0):
        raise OptionError(f"bound must be a finite number > 0, got {bound!r}")
    unknown = [k for k in kinds if k not in PERTURBATION_KINDS]
    if unknown or not kinds:
        raise OptionError(f"kinds must be a non-empty selection of {PERTURBATION_KINDS}, "
                          f"got {tuple(kinds)!r}")


def _pole_perturbation(roots: np.ndarray, draw: np.ndarray):
    """Δ that moves the stable roots of the plant's denominator by up to ±30 % (the
    unstable ones stay: Δ must be stable), keeping the DC gain; None when a moved root
    leaves the left half-plane."""
    stable = roots.real < 0
    old = roots[stable]
    f = 1 + 0.3 * draw[stable]
    new = old.real * f + 1j * old.imag * f
    if old.size == 0 or np.any(new.real >= 0):
        return None
    den_old, den_new = np.real(np.poly(old)), np.real(np.poly(new))
    scale = den_new[-1] / den_old[-1]
    return ct.tf(den_old * scale, den_new) - 1


def sample_perturbed_plants(G_N, n: int, bound: float = 1.0, *, seed: int = 0,
                            kinds=PERTURBATION_KINDS) -> list[PerturbedPlant]:
    """Random SISO plants ``G_N (1 + Δ)`` with stable Δ and ``‖Δ‖∞ < bound``.

    Kinds (cycled): ``gain`` (Δ = c, |c| < bound); ``lag`` (an unmodelled first-order lag,
    Δ = −c·τs/(τs + 1), τ log-uniform in [1e-3, 1] s, |c| < bound); ``poles`` (the
    stable roots of G_N's denominator moved by up to ±30 %, kept when ``‖Δ‖∞ < bound``).
    Each sample carries its exact ``‖Δ‖∞`` from :func:`lmi_gimc.hinf_norm`.

    Raises :class:`~lmi_gimc.LinearSystemError` for a plant that is not SISO and
    :class:`~lmi_gimc.errors.OptionError` for a bad ``n``, ``bound`` or ``kinds``.
    """
    Gs = as_statespace(G_N, name="G_N")
    if Gs.ninputs != 1 or Gs.noutputs != 1:
        raise SystemError_(f"sample_perturbed_plants handles SISO plants; G_N is "
                           f"{Gs.noutputs}x{Gs.ninputs}")
    _check_sampling(n, bound, kinds)
    Gt = ct.tf(Gs)
    num = np.atleast_1d(np.squeeze(Gt.num[0][0]))
    den = np.atleast_1d(np.squeeze(Gt.den[0][0]))
    roots = np.roots(den)
    if not np.any(roots.real < 0):  # no stable pole to move
        kinds = tuple(k for k in kinds if k != "poles")
        if not kinds:
            raise OptionError("kinds: 'poles' moves the stable poles of G_N, and it has none")
    rng = np.random.default_rng(seed)
    out: list[PerturbedPlant] = []
    attempts = 0
    while len(out) < n and attempts < 50 * n:
        kind = kinds[len(out) % len(kinds)]
        attempts += 1
        c = bound * rng.uniform(-0.98, 0.98)
        if kind == "gain":
            delta = ct.tf([c], [1.0])
        elif kind == "lag":
            tau = 10 ** rng.uniform(-3, 0)
            delta = ct.tf([-abs(c) * tau, 0.0], [tau, 1.0])
        else:  # "poles"
            delta = _pole_perturbation(roots, rng.uniform(-1, 1, size=len(roots)))
            if delta is None:
                continue
        dn = hinf_norm(ct.ss(delta))
        if not np.isfinite(dn) or dn >= bound:
            continue
        G = ct.ss(ct.tf(num, den) * (1 + delta))
        out.append(PerturbedPlant(G=G, kind=kind, delta_norm=float(dn)))
    return out


def monte_carlo(loop: GimcLoop, scenario: Scenario, plants: list[PerturbedPlant]):
    """Simulate every stable sampled plant; return (responses, n_unstable)."""
    responses = []
    unstable = 0
    for p in plants:
        if not is_stable(loop.closed_loop(p.G)):
            unstable += 1
            continue
        responses.append(simulate(loop, scenario, p.G))
    return responses, unstable
