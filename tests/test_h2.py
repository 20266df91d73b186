"""H2 synthesis (lmi_gimc.synthesis.h2) and the H2 norm.

Reference values
----------------
* ``control.h2syn`` (slycot SB10HD) on the problem files and on seeded population draws:
  the closed loops with its controller and with ours have the same exact H2 norm (both by
  :func:`lmi_gimc.h2_norm`) to ``H2_RTOL``; skipped when slycot is absent.
* Discrete time has no slycot routine: the design is checked to be stationary in its own
  Youla parameter (no FIR perturbation of ``Q`` lowers the norm to first order) and the
  Riccati value against the Gramian norm.
* Closed forms: ``‖1/(s + a)‖₂ = 1/√(2a)``, ``‖1/(z − a)‖₂ = 1/√(1 − a²)``.
"""

from __future__ import annotations

import importlib.util
import math

import control as ct
import numpy as np
import pytest

import lmi_gimc as lg
from lmi_gimc.population import draw_problem
from lmi_gimc.synthesis.h2 import h2_norm, h2syn
from lmi_gimc.systems import frequency_response, lft, partition, statespace

requires_slycot = pytest.mark.skipif(importlib.util.find_spec("slycot") is None,
                                     reason="slycot (control.h2syn) not installed")

# Two Riccati solvers (scipy's Schur method, SB10HD) and the Gramian norm agree to ~1e-11
# on these draws; 1e-8 relative is the accuracy claimed for h2syn.
H2_RTOL = 1e-8


def _continuous_regular_draws(count: int, start: int = 0):
    out, s = [], start
    while len(out) < count:
        p = draw_problem(s)
        s += 1
        if p.plant.dt in (0, None) and p.regular:
            out.append(p)
    return out


def _strictly_proper(P, nmeas, ncon):
    b = partition(P, nmeas, ncon)
    D = np.block([[np.zeros_like(b.D11), b.D12], [b.D21, b.D22]])
    return statespace(P.A, P.B, P.C, D, b.dt)


@requires_slycot
@pytest.mark.parametrize("p", _continuous_regular_draws(12), ids=lambda p: p.name)
def test_h2syn_matches_slycot_on_the_population(p):
    d = h2syn(p.plant, p.nmeas, p.ncon)
    K_ref = ct.h2syn(p.plant, p.nmeas, p.ncon)
    P0 = _strictly_proper(p.plant, p.nmeas, p.ncon)
    ours = h2_norm(lft(P0, d.controller, p.nmeas, p.ncon))
    ref = h2_norm(lft(P0, K_ref, p.nmeas, p.ncon))
    assert d.stable and d.verified
    assert ours == pytest.approx(ref, rel=H2_RTOL)
    assert d.h2_opt == pytest.approx(ref, rel=H2_RTOL)
    # a biproper W1 makes D11 != 0: the exact norm of the full loop is infinite
    assert d.info["d11_nonzero"] and d.h2_norm == math.inf
    assert d.info["h2_norm_strictly_proper"] == pytest.approx(ours, rel=1e-12)


@requires_slycot
@pytest.mark.parametrize("name", ["sp_example_2_11_siso", "sp_example_3_8_mimo",
                                  "hydraulic_actuator", "sp_distillation_lv"])
def test_h2syn_on_the_problem_files(name):
    P, nm, nc, _ = lg.problem_plant(lg.load_problem(f"problems/{name}.toml"))
    failed = lg.failed_assumptions(P, nm, nc, needed_by="riccati")
    if failed:  # singular (no W2): SB10HD refuses as well
        with pytest.raises(lg.AssumptionError, match="D12 full column rank"):
            h2syn(P, nm, nc)
        with pytest.raises(Exception):  # noqa: B017 - slycot's own arithmetic error
            ct.h2syn(P, nm, nc)
        return
    d = h2syn(P, nm, nc)
    P0 = _strictly_proper(P, nm, nc)
    ref = h2_norm(lft(P0, ct.h2syn(P, nm, nc), nm, nc))
    assert d.verified
    assert d.info["h2_norm_strictly_proper"] == pytest.approx(ref, rel=H2_RTOL)
    w = np.logspace(-3, 3, 200)
    Kd, Ks = (frequency_response(K, w) for K in (d.controller, ct.h2syn(P, nm, nc)))
    assert np.abs(Kd - Ks).max() <= 1e-6 * np.abs(Ks).max()


def test_h2_norm_closed_forms():
    assert h2_norm(ct.ss(ct.tf([1.0], [1.0, 3.0]))) == pytest.approx(1 / math.sqrt(6), 1e-13)
    assert h2_norm(ct.ss(ct.tf([1.0], [1.0, -0.6], 0.1))) == pytest.approx(
        1 / math.sqrt(1 - 0.36), rel=1e-13)
    assert h2_norm(ct.ss(ct.tf([1.0, 0.0], [1.0, -0.6], 0.1))) == pytest.approx(
        math.sqrt(1 + 0.36 / (1 - 0.36)), rel=1e-13)  # D = 1 counts in discrete time
    assert h2_norm(ct.ss(ct.tf([1.0, 0.0], [1.0, 3.0]))) == math.inf
    assert h2_norm(ct.ss(ct.tf([1.0], [1.0, -3.0]))) == math.inf


def _discrete_draws(count: int):
    out, s = [], 0
    while len(out) < count:
        p = draw_problem(s)
        s += 1
        if p.plant.dt not in (0, None) and not lg.failed_assumptions(
                p.plant, p.nmeas, p.ncon, needed_by="riccati"):
            out.append(p)
    return out


def _fir_gradient(P, nmeas, ncon, d, taps: int = 6) -> tuple[float, float]:
    """Largest first-order change of ‖T‖₂² along the FIR directions of Q, relative to the
    norm² (central difference on the exact Gramian norm), and the norm² itself."""
    g = d.certificate
    b = partition(P, nmeas, ncon)
    base = d.h2_norm ** 2
    worst = 0.0
    for k in range(taps):
        for i in range(ncon):
            for j in range(nmeas):
                vals = []
                for eps in (1e-4, -1e-4):
                    dq = np.zeros((taps + 1, ncon, nmeas))
                    dq[k, i, j] = eps
                    K = _observer_with_fir(b, g, dq)
                    vals.append(h2_norm(lft(P, K, nmeas, ncon)) ** 2)
                worst = max(worst, abs(vals[0] - vals[1]) / (2e-4) / base)
    return worst, base


def _observer_with_fir(b, g, dq):
    """Observer-based controller with Q = DK + Σ dq_k z^{-k} on the innovation."""
    taps = dq.shape[0] - 1
    dt = b.dt
    nu, ny = b.nu, b.ny
    Aq = np.kron(np.eye(taps, k=-1), np.eye(ny))
    Bq = np.zeros((taps * ny, ny))
    Bq[:ny] = np.eye(ny)
    Cq = np.hstack([dq[k + 1] for k in range(taps)])
    Q = statespace(Aq, Bq, Cq, g["DK"] + dq[0], dt)
    J = statespace(b.A + b.B2 @ g["F"] + g["L"] @ b.C2 + g["L"] @ b.D22 @ g["F"],
                   np.hstack([-g["L"], b.B2 + g["L"] @ b.D22]),
                   np.vstack([g["F"], -(b.C2 + b.D22 @ g["F"])]),
                   np.block([[np.zeros((nu, ny)), np.eye(nu)], [np.eye(ny), -b.D22]]), dt)
    return lft(J, Q, ny, nu)


@pytest.mark.parametrize("p", _discrete_draws(4), ids=lambda p: p.name)
def test_discrete_h2syn_is_stationary_in_its_youla_parameter(p):
    d = h2syn(p.plant, p.nmeas, p.ncon)
    assert d.stable and d.verified
    assert d.h2_norm == pytest.approx(d.h2_opt, rel=H2_RTOL)
    grad, _ = _fir_gradient(p.plant, p.nmeas, p.ncon, d)
    # a central difference of a quadratic is exact: the gradient is rounding (~1e-8 of
    # the norm² over a 1e-4 step), a non-optimal controller gives O(1)
    assert grad <= 1e-5


def test_a_non_optimal_discrete_controller_has_a_gradient():
    p = _discrete_draws(1)[0]
    d = h2syn(p.plant, p.nmeas, p.ncon)
    d.certificate = {**d.certificate, "DK": d.certificate["DK"] + 0.3}
    K = _observer_with_fir(partition(p.plant, p.nmeas, p.ncon), d.certificate,
                           np.zeros((7, p.ncon, p.nmeas)))
    d.h2_norm = h2_norm(lft(p.plant, K, p.nmeas, p.ncon))
    grad, _ = _fir_gradient(p.plant, p.nmeas, p.ncon, d)
    assert grad > 1e-3


def test_h2syn_refuses_a_singular_plant_clearly():
    draws = (draw_problem(s) for s in range(200))
    p = next(q for q in draws if q.features["W2"] == "none" and q.plant.dt in (0, None))
    with pytest.raises(lg.AssumptionError, match="D12 full column rank") as info:
        h2syn(p.plant, p.nmeas, p.ncon)
    assert info.value.assumptions
    with pytest.raises(lg.LmiGimcError, match="unknown H2 method"):
        h2syn(p.plant, p.nmeas, p.ncon, method="nope")
