"""Youla-parameter design (lmi_gimc.synthesis.youla) and its bases (lmi_gimc.bases).

Reference values
----------------
* ``control.hinfsyn`` (slycot SB10AD, γ-iteration to ~sqrt(eps)) on the regular seed plant
  (W2 = 0.1) gives the optimum over *all* stabilising controllers, a lower bound on any
  Youla design: computed in the fixture below, not hard-coded.
* The singular seed plant (W2 empty) has no slycot solution; its infimum is at most
  ``control.hinfsyn`` of the regularised plant W2 = 1e-3 (adding the row 1e-3·Q can only
  raise the norm). A Youla design converging to the singular infimum from above must
  therefore end up *near or below* that value; the valid lower bound used for it is the
  design's own grid bound.
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from conftest import G_N, seed_plant

import lmi_gimc as lg
from lmi_gimc.bases import FIR, DiscreteLaguerre, Kautz, Laguerre, OrthonormalBasis
from lmi_gimc.errors import InfeasibleError, LmiGimcError, ProblemError, SystemError_
from lmi_gimc.synthesis.youla import (
    Channel,
    DCGain,
    HighFrequencyGain,
    IntegralAction,
    PeakControl,
    StepEnvelope,
    hinfsyn_youla,
)
from lmi_gimc.systems import frequency_response, lft

# Refinement tolerance used in these tests (relative); tighter than the default 1e-3 so
# that monotonicity in the basis order can be checked to it.
TOL = 1e-4
# Clarabel's default feasibility/gap tolerances are 1e-8; 1e-6 relative covers them with
# room for the conditioning of the seed problem.
SOLVER_RTOL = 1e-6


@pytest.fixture(scope="module")
def regular_reference() -> float:
    """control.hinfsyn optimum of the regular seed plant (W2 = 0.1)."""
    _, _, gam, _ = ct.hinfsyn(seed_plant(0.1), 1, 1)
    return float(gam)


@pytest.fixture(scope="module")
def regularised_reference() -> float:
    """control.hinfsyn of the seed with W2 = 1e-3: an upper bound on the singular infimum."""
    _, _, gam, _ = ct.hinfsyn(seed_plant(1e-3), 1, 1)
    return float(gam)


@pytest.fixture(scope="module")
def base_design():
    """Unconstrained design on the regular seed plant, the baseline for the spec tests."""
    return hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12))


# ---------------------------------------------------------------------------------------
# bases
# ---------------------------------------------------------------------------------------
BASES = [
    Laguerre(3.0, 5),
    Kautz(10.0, 0.3, 3),
    OrthonormalBasis([-1.0, -2 + 3j, -2 - 3j, -5.0], repeat=2),
    FIR(6, 0.1),
    DiscreteLaguerre(0.5, 4, 0.1),
    OrthonormalBasis([0.3 + 0.4j, 0.3 - 0.4j, 0.2], dt=0.1),
]


@pytest.mark.parametrize("basis", BASES, ids=repr)
def test_basis_response_matches_its_realisation_and_is_orthonormal(basis):
    w = np.logspace(-2, 2, 50)
    if basis.dt:
        w = w[w < math.pi / basis.dt]
    # the product formula of frequency_response against an independent batched solve of
    # the state-space realisation; 1e-12 is rounding for these small, well-scaled chains
    direct = frequency_response(basis.system(), w)[:, :, 0]
    assert np.allclose(basis.frequency_response(w), direct, rtol=0, atol=1e-12)
    A, B, _, _ = basis.statespace()
    if basis.dt:
        Wc = sla.solve_discrete_lyapunov(A, B @ B.T)
    else:
        Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    # controllability Gramian = the H2 inner products of the functions: orthonormal
    assert np.allclose(Wc, np.eye(basis.n_states), atol=1e-10)
    assert basis.n_functions == basis.n_states + 1
    # realize(θ) is exactly Σ θ_k φ_k
    theta = np.random.default_rng(0).normal(size=basis.n_functions)
    Q = basis.realize(theta)
    assert np.allclose(frequency_response(Q, w)[:, 0, 0], basis.frequency_response(w) @ theta,
                       rtol=1e-12, atol=1e-12)


def test_laguerre_closed_form():
    a, N = 4.0, 6
    w = np.logspace(-1, 2, 30)
    s = 1j * w
    expected = np.stack([np.ones_like(s)] + [
        math.sqrt(2 * a) / (s + a) * ((s - a) / (s + a)) ** (k - 1) for k in range(1, N + 1)
    ], axis=1)
    assert np.allclose(Laguerre(a, N).frequency_response(w), expected, atol=1e-13)


def test_fir_is_delays():
    dt, N = 0.05, 4
    w = np.linspace(0.1, math.pi / dt, 20)
    z = np.exp(1j * w * dt)
    expected = np.stack([z ** (-k) for k in range(N + 1)], axis=1)
    assert np.allclose(FIR(N, dt).frequency_response(w), expected, atol=1e-13)


@pytest.mark.parametrize("make", [
    lambda: Laguerre(-5.0, 3),
    lambda: Laguerre(float("nan"), 3),
    lambda: OrthonormalBasis([-1.0, 2.0]),
    lambda: OrthonormalBasis([-1 + 1j]),           # no conjugate partner
    lambda: Kautz(10.0, 1.2, 2),
    lambda: DiscreteLaguerre(1.2, 3, 0.1),
    lambda: OrthonormalBasis([0.5, 1.5], dt=0.1),
    lambda: FIR(3, 0.0),
    lambda: Laguerre(2.0, 0),
], ids=["laguerre-neg", "laguerre-nan", "gobf-unstable", "gobf-no-conj", "kautz-zeta",
        "dlaguerre-unstable", "gobf-discrete-unstable", "fir-no-dt", "order-0"])
def test_bad_basis_fails_clearly(make):
    with pytest.raises(SystemError_) as info:
        make()
    assert isinstance(info.value, LmiGimcError)
    assert isinstance(info.value, lg.LinearSystemError)


def test_unstable_basis_pole_message():
    with pytest.raises(lg.LinearSystemError, match="not stable"):
        OrthonormalBasis([-1.0, 0.5])


# ---------------------------------------------------------------------------------------
# convergence on the seed problems
# ---------------------------------------------------------------------------------------
def _sweep(P, orders, pole):
    # around K = 0 (central="zero"): the classical parametrisation, Q = R = K here
    return [hinfsyn_youla(P, 1, 1, basis=Laguerre(pole, N), tol=TOL, central="zero")
            for N in orders]


@pytest.mark.slycot
def test_regular_seed_tends_to_the_optimum_from_above(regular_reference):
    designs = _sweep(seed_plant(0.1), (2, 4, 8, 16), 50.0)
    gammas = [d.gamma for d in designs]
    for d in designs:
        assert d.stable
        assert d.info["converged"]
        # exact norm >= grid bound (a maximum over finitely many frequencies)
        assert d.gamma >= d.gamma_opt * (1 - SOLVER_RTOL)
        # no Youla design beats the optimum over all stabilising controllers
        assert d.gamma >= regular_reference * (1 - SOLVER_RTOL)
        assert d.info["q_order"] == d.certificate["basis"].n_states
    # nested bases (same pole): the basis optimum is non-increasing, and each exact norm is
    # within TOL of it, so the exact norms are non-increasing within TOL
    for g0, g1 in zip(gammas, gammas[1:], strict=False):
        assert g1 <= g0 * (1 + TOL + SOLVER_RTOL)
    assert gammas[0] > 1.2 * regular_reference  # order 2 is far from optimal ...
    assert gammas[-1] <= 1.002 * regular_reference  # ... order 16 within 0.2 %


@pytest.mark.slycot
def test_singular_seed_decreases_towards_the_infimum(regularised_reference):
    designs = _sweep(seed_plant(None), (4, 8, 16, 30), 50.0)
    gammas = [d.gamma for d in designs]
    for d in designs:
        assert d.stable
        assert d.gamma >= d.gamma_opt * (1 - SOLVER_RTOL)
    for g0, g1 in zip(gammas, gammas[1:], strict=False):
        assert g1 <= g0 * (1 + TOL + SOLVER_RTOL)
    # the singular infimum is <= hinfsyn(W2 = 1e-3); a large basis gets within 1 % of that
    # bound (here it is even below it: the singular problem needs no W2 penalty)
    assert gammas[-1] <= 1.01 * regularised_reference
    assert gammas[0] > 1.1 * regularised_reference


# ---------------------------------------------------------------------------------------
# what is reported
# ---------------------------------------------------------------------------------------
def test_reported_gamma_is_the_exact_norm_of_the_delivered_loop(base_design):
    d = base_design
    P = d.plant
    CL = lft(P, d.controller, 1, 1)
    # hinf_norm's certified relative accuracy is 2e-10 (tol=1e-10)
    assert d.gamma == pytest.approx(lg.hinf_norm(CL), rel=1e-9)
    assert d.gamma == pytest.approx(lg.hinf_norm(d.closed_loop), rel=1e-9)
    assert d.gamma_opt == d.info["grid_bound"]
    assert d.gamma >= d.gamma_opt * (1 - SOLVER_RTOL)
    assert d.verified
    # GIMC plant: P22 = 0, so R = K (I − P22 K)^{-1} is the controller itself, and the
    # closed loop is P11 + P12 R P21 (checked on a grid with an independent evaluation)
    w = np.logspace(-2, 4, 300)
    Rw = frequency_response(d.certificate["R"], w)
    assert np.allclose(frequency_response(d.controller, w), Rw, rtol=1e-8, atol=1e-10)
    b = lg.partition(P, 1, 1)
    Pw = frequency_response(P, w)
    affine = Pw[:, :b.nz, :b.nw] + Pw[:, :b.nz, b.nw:] @ Rw @ Pw[:, b.nz:, :b.nw]
    assert np.allclose(frequency_response(d.closed_loop, w), affine, rtol=1e-8, atol=1e-10)
    # ... and T1 + T2 Q T3 in the Youla parameter of the central (H2) controller
    param = d.certificate["parametrization"]
    assert param.central == "h2"
    affine_q = frequency_response(param.closed_loop.realize(d.certificate["Q"]), w)
    assert np.allclose(frequency_response(d.closed_loop, w), affine_q, rtol=1e-8,
                       atol=1e-10)
    # the GIMC parameter Q = -K
    assert np.allclose(frequency_response(lg.q_from_controller(d.controller), w), -Rw,
                       rtol=1e-8, atol=1e-10)


def test_refinement_from_a_coarse_grid_reaches_the_exact_norm():
    P = seed_plant(0.1)
    d = hinfsyn_youla(P, 1, 1, basis=Laguerre(50, 8), grid=np.logspace(-1, 3, 6), tol=1e-3)
    hist = d.info["history"]
    assert d.info["iterations"] == len(hist) > 1
    assert d.info["converged"]
    assert d.gamma <= d.gamma_opt * (1 + 1e-3)
    assert d.gamma >= d.gamma_opt * (1 - SOLVER_RTOL)
    sizes = [h["grid_size"] for h in hist]
    assert sizes == sorted(sizes) and sizes[-1] > sizes[0]
    # more grid points = more constraints: the grid bound cannot decrease
    bounds = [h["grid_bound"] for h in hist]
    for b0, b1 in zip(bounds, bounds[1:], strict=False):
        assert b1 >= b0 * (1 - SOLVER_RTOL)
    # the first, coarse-grid design was visibly above its bound (on the dense grid, where
    # it was checked before any exact verification)
    assert hist[0]["dense_max"] > hist[0]["grid_bound"] * (1 + 1e-3)
    assert d.info["grid_size"] == len(d.certificate["grid"])


def test_dispatch_through_hinfsyn():
    d = lg.hinfsyn(seed_plant(0.1), 1, 1, method="youla", basis=Laguerre(50, 4))
    assert d.method == "youla" and d.stable
    # K = lft(J, Q): the observer's states and Q's (at most the basis's 4)
    assert d.info["q_order"] <= 4
    assert d.order == seed_plant(0.1).nstates + d.info["q_order"]


# ---------------------------------------------------------------------------------------
# specifications, each checked in simulation with python-control
# ---------------------------------------------------------------------------------------
T = np.linspace(0.0, 5.0, 251)


def _step(sys, t=T):
    """Unit-step response by control.forced_response (independent of the library)."""
    return np.asarray(ct.forced_response(sys, T=t, U=np.ones_like(t)).outputs).ravel()


def test_high_frequency_gain_bound(base_design):
    w = np.logspace(1, 6, 5000)
    q0 = np.abs(frequency_response(base_design.certificate["R"], w)[:, 0, 0]).max()
    bound = 0.5 * q0
    d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12),
                      specs=[HighFrequencyGain(bound, omega_min=10.0)])
    R = d.certificate["R"]
    q = np.abs(frequency_response(R, w)[:, 0, 0])
    # met on a fine grid above omega_min to the refinement tolerance (1e-3) ...
    assert q.max() <= bound * (1 + 1e-3)
    # ... and at infinity exactly (ω = ∞ is a grid point), to solver accuracy
    assert abs(float(np.asarray(R.D).item())) <= bound * (1 + SOLVER_RTOL)
    assert d.gamma > base_design.gamma  # the bound is active: it costs performance


def test_peak_control_bound(base_design):
    # u = R P21 d; for the GIMC plant P21 = 1 (f = d at the nominal plant)
    u0 = _step(base_design.certificate["R"])
    bound = 0.5 * np.abs(u0).max()
    d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12),
                      specs=[PeakControl(bound, T)])
    P = d.plant
    P21 = P[P.noutputs - 1, 0]  # the measurement row, exogenous column
    u = _step(d.certificate["R"] * P21)
    # enforced at the samples T; 1e-6 absolute: Clarabel's feasibility tolerance
    assert np.abs(u).max() <= bound + 1e-6
    assert np.abs(u0).max() > bound * 1.5


def test_dc_gain_and_integral_action(base_design):
    # unconstrained: the inner IMC loop leaves a steady-state error 1 + G_N(0) R(0) != 0
    q_dc0 = ct.dcgain(base_design.certificate["R"])
    assert abs(1 + 9.0 * q_dc0) > 1e-3  # G_N(0) = 9000/1000 = 9
    d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12),
                      specs=[IntegralAction(G_N)])
    R = d.certificate["R"]
    # R(0) = -G_N(0)^{-1}, i.e. the GIMC Q(0) = +1/9 (equality to solver accuracy)
    assert ct.dcgain(R) == pytest.approx(-1 / 9, rel=1e-7)
    # in simulation: the weighted disturbance response z1 = W1 (1 + G_N R) d settles to 0
    # (W1(0) = 100 would otherwise leave 100·(1 + 9 R(0)) > 0.1)
    t = np.linspace(0, 60, 3001)
    z1 = _step(d.closed_loop[0, 0], t)
    z1_0 = _step(base_design.closed_loop[0, 0], t)
    assert abs(z1[-1]) < 1e-5  # slowest closed-loop poles at s = -1: e^{-60} is nil
    assert abs(z1_0[-1]) > 0.1
    d2 = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12), specs=[DCGain(-0.05)])
    assert ct.dcgain(d2.certificate["R"]) == pytest.approx(-0.05, rel=1e-7)


def test_step_envelope_on_the_inner_disturbance_response(base_design):
    # nominal inner response 1 − G_N Q = 1 + G_N R (Q = −R for the GIMC plant)
    channel = Channel(T0=1.0, T1=G_N, T2=1.0)
    one, G = lg.systems.as_statespace(1.0), lg.systems.as_statespace(G_N)
    y0 = _step(one + G * base_design.certificate["R"])
    upper = np.where(T > 1.0, 0.05, 1.0)
    lower = np.full_like(T, -0.05)
    assert y0.min() < -0.1  # the unconstrained design undershoots past the envelope
    env = StepEnvelope(T, lower=lower, upper=upper, channel=channel, name="inner-envelope")
    d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12), specs=[env])
    y = _step(one + G * d.certificate["R"])
    assert np.all(y <= upper + 1e-6) and np.all(y >= lower - 1e-6)  # 1e-6: solver tol


def test_overshoot_settling_envelope_with_integral_action(base_design):
    # the inner complementary map G_N Q = −G_N R tracks a step to 1 with integral action
    channel = Channel(T0=0.0, T1=-G_N, T2=1.0)
    G = lg.systems.as_statespace(G_N)
    y0 = _step(-G * base_design.certificate["R"])
    assert y0.max() > 1.1  # unconstrained overshoot > 10 %
    env = StepEnvelope.overshoot_settling(T, final=1.0, overshoot=0.05, settling_time=2.0,
                                          band=0.02, channel=channel)
    d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 12),
                      specs=[env, IntegralAction(G_N)])
    y = _step(-G * d.certificate["R"])
    assert y.max() <= 1.05 + 1e-6
    assert np.all(np.abs(y[T >= 2.0] - 1.0) <= 0.02 + 1e-6)


# ---------------------------------------------------------------------------------------
# bad input fails clearly
# ---------------------------------------------------------------------------------------
def test_empty_grid():
    with pytest.raises(ProblemError, match="grid is empty"):
        hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 4), grid=[])


def test_unstable_plant_needs_an_observer_based_central_controller():
    G = ct.tf([1.0], [1.0, -1.0])
    P = lg.mixed_sensitivity_plant(G, ct.tf([1.0], [1.0, 1.0]), ct.tf([0.1], [1.0]))
    with pytest.raises(lg.LinearSystemError, match="stable generalized plant"):
        hinfsyn_youla(P, 1, 1, basis=Laguerre(5, 4), central="zero")
    d = hinfsyn_youla(P, 1, 1, basis=Laguerre(5, 4))
    assert d.stable and d.verified


def test_basis_time_base_must_match():
    with pytest.raises(lg.LinearSystemError, match="time base"):
        hinfsyn_youla(seed_plant(0.1), 1, 1, basis=FIR(5, 0.01))


def test_infeasible_spec_alone_is_named():
    # 1 − G_N Q starts at 1 whatever Q is (G_N strictly proper): an upper bound 0.5 at
    # t = 0 cannot be met
    env = StepEnvelope(T, upper=0.5, channel=Channel(1.0, G_N, 1.0), name="impossible-start")
    with pytest.raises(InfeasibleError, match="impossible-start") as info:
        hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 4),
                      specs=[DCGain(-0.1), env])
    assert info.value.details["infeasible_specs"] == ["impossible-start"]
    assert "on its own" in str(info.value)


def test_conflicting_specs_are_named():
    # |R(0)| = 1/9 against |R(jω)| <= 0.01 for all ω >= 0; around K = 0 (central="zero")
    # each alone is feasible (R = 0 is in the span there)
    specs = [IntegralAction(G_N, name="integral"),
             HighFrequencyGain(0.01, omega_min=0.0, name="gain-cap")]
    with pytest.raises(InfeasibleError) as info:
        hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 4), specs=specs,
                      central="zero")
    assert set(info.value.details["infeasible_specs"]) == {"integral", "gain-cap"}


def test_bad_spec_arguments():
    with pytest.raises(ProblemError):
        hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 4),
                      specs=[PeakControl(1.0, T, input=3)])
    with pytest.raises(ProblemError):
        hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 4),
                      specs=[StepEnvelope(T, lower=1.0, upper=0.0)])


# ---------------------------------------------------------------------------------------
# MIMO and discrete time
# ---------------------------------------------------------------------------------------
@pytest.mark.slycot
def test_mimo_stable_plant_with_lmi_constraints():
    G = lg.systems.tf_to_statespace(ct.tf([[[1.0], [0.5]], [[0.3], [2.0]]],
                                          [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0], [1.0, 1.0]]]))
    P = lg.mixed_sensitivity_plant(G, ct.tf([0.5, 5.0], [1.0, 0.05]), ct.tf([0.1], [1.0]),
                                   ct.tf([1.0, 2.0], [0.01, 20.0]))
    d = hinfsyn_youla(P, 2, 2, basis=Laguerre(3.0, 4), grid=np.logspace(-2, 3, 120))
    assert d.stable and d.info["converged"]
    assert d.gamma >= d.gamma_opt * (1 - SOLVER_RTOL)
    assert d.gamma <= d.gamma_opt * (1 + 1e-3)
    assert d.certificate["theta"].shape == (5, 2, 2)
    # not better than the optimum over all stabilising controllers (slycot)
    _, _, gam, _ = ct.hinfsyn(P, 2, 2)
    assert d.gamma >= gam * (1 - SOLVER_RTOL)
    # P22 = −G != 0: R = K (I − P22 K)^{-1}, and the closed loop is P11 + P12 R P21
    w = np.logspace(-2, 3, 50)
    Pw = frequency_response(P, w)
    Rw = frequency_response(d.certificate["R"], w)
    Kw = frequency_response(d.controller, w)
    assert np.allclose(Rw, Kw @ np.linalg.inv(np.eye(2) - Pw[:, 6:, 2:] @ Kw), rtol=1e-8,
                       atol=1e-10)
    affine = Pw[:, :6, :2] + Pw[:, :6, 2:] @ Rw @ Pw[:, 6:, :2]
    assert np.allclose(frequency_response(d.closed_loop, w), affine, rtol=1e-8, atol=1e-10)


def test_discrete_fir_on_a_discretised_seed():
    dt = 0.01
    P = ct.c2d(seed_plant(0.1), dt)
    designs = [hinfsyn_youla(P, 1, 1, basis=FIR(N, dt), tol=TOL) for N in (5, 30)]
    for d in designs:
        assert d.stable and d.info["converged"]
        assert d.controller.dt == dt
        assert d.gamma == pytest.approx(lg.hinf_norm(d.closed_loop), rel=1e-9)
        # (exact norm >= grid bound: see test_exact_norm_is_not_below_the_grid_bound)
    assert designs[1].gamma <= designs[0].gamma * (1 + TOL + SOLVER_RTOL)
    assert designs[1].gamma < designs[0].gamma * 0.95  # the longer FIR is clearly better


def test_no_refinement_warning_when_converged():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 4))
    assert d.info["converged"]
    assert not [w for w in caught if "refinement stopped" in str(w.message)]


def test_refinement_warning_when_not_converged():
    with pytest.warns(RuntimeWarning, match="refinement stopped"):
        d = hinfsyn_youla(seed_plant(0.1), 1, 1, basis=Laguerre(50, 8),
                          grid=np.logspace(-1, 3, 6), max_iter=1)
    assert not d.info["converged"] and d.info["iterations"] == 1
    # still an honest, verified design: its exact norm is above the (too coarse) bound
    assert d.gamma > d.gamma_opt * (1 + 1e-3)


def test_reported_gamma_is_not_below_a_dense_grid_evaluation(base_design):
    # an independent lower bound on the true H∞ norm: σ̄ on 20 000 frequencies
    w = np.logspace(-3, 5, 20000)
    R = frequency_response(base_design.closed_loop, w)
    grid_max = np.sqrt((np.abs(R) ** 2).sum(axis=(1, 2))).max()
    # the certified relative accuracy of hinf_norm is 2e-10
    assert base_design.gamma >= grid_max * (1 - 1e-9)


def test_exact_norm_is_not_below_the_grid_bound():
    # the grid bound is a maximum over finitely many frequencies, so the exact norm of the
    # same closed loop cannot be lower (up to the solver's accuracy)
    dt = 0.01
    d = hinfsyn_youla(ct.c2d(seed_plant(0.1), dt), 1, 1, basis=FIR(30, dt), tol=TOL)
    assert d.gamma >= d.gamma_opt * (1 - SOLVER_RTOL)


@pytest.mark.parametrize("case", ["siso_specs", "mimo"])
def test_direct_and_cvxpy_interfaces_agree(case):
    """Clarabel fed the conic data directly solves the same SOCP as through cvxpy.

    SISO with an equality (DC gain), inequalities (peak control) and a second-order-cone
    spec (high-frequency gain) besides the objective's cones, each binding on its own
    (grid bound 0.9029 without specs; 0.9207, 0.9154, 0.9571 with each alone); MIMO
    exercises the PSD triangle cones of the real embedding. Same grid bound to the
    solver's tolerance (SOLVER_RTOL), and each design verified on its own.
    """
    if case == "siso_specs":
        P, nm, nc = seed_plant(0.1), 1, 1
        kw = dict(basis=Laguerre(50.0, 8), grid=np.logspace(-2, 4, 80),
                  specs=[IntegralAction(G_N), PeakControl(bound=5.0, t=np.linspace(0, 1, 21)),
                         HighFrequencyGain(bound=5.0, omega_min=1e2)])
    else:
        G = lg.systems.tf_to_statespace(ct.tf([[[1.0], [0.5]], [[0.3], [2.0]]],
                                              [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0],
                                                                          [1.0, 1.0]]]))
        P = lg.mixed_sensitivity_plant(G, ct.tf([0.5, 5.0], [1.0, 0.05]), ct.tf([0.1], [1.0]),
                                       ct.tf([1.0, 2.0], [0.01, 20.0]))
        nm = nc = 2
        kw = dict(basis=Laguerre(3.0, 4), grid=np.logspace(-2, 3, 60))
    d = {i: hinfsyn_youla(P, nm, nc, interface=i, **kw) for i in ("direct", "cvxpy")}
    a, c = d["direct"], d["cvxpy"]
    assert a.gamma_opt == pytest.approx(c.gamma_opt, rel=SOLVER_RTOL)
    for x in d.values():
        assert x.stable and x.verified
        assert x.gamma >= x.gamma_opt * (1 - SOLVER_RTOL)


def test_matrix_case_solver_defaults_can_be_overridden(monkeypatch):
    """The direct interface hands Clarabel its defaults (chordal decomposition off) under
    the user's ``solver_options``, which override them; on a 2×2 campaign draw both
    settings deliver verified designs whose exact norms agree to 1e-2 relative (the same
    program to the solver's tolerance; the campaign's 500 draws moved by at most
    1.2e-3), and a mistyped value of the same setting is the library's SolverError
    naming it."""
    from lmi_gimc.population import draw_problem
    from lmi_gimc.synthesis import youla

    seen = []
    run = youla.run_clarabel

    def spy(data, attempts, **kw):
        seen.append(dict(attempts[0]))
        return run(data, attempts, **kw)

    monkeypatch.setattr(youla, "run_clarabel", spy)
    p = draw_problem(100026)
    assert p.nmeas == 2 and p.ncon == 2
    default = hinfsyn_youla(p.plant, p.nmeas, p.ncon)
    assert seen and all(s["chordal_decomposition_enable"] is False for s in seen)
    seen.clear()
    chordal = hinfsyn_youla(p.plant, p.nmeas, p.ncon,
                            solver_options={"chordal_decomposition_enable": True})
    assert seen and all(s["chordal_decomposition_enable"] is True for s in seen)
    for d in (default, chordal):
        assert d.stable and d.verified
    assert chordal.gamma == pytest.approx(default.gamma, rel=1e-2)
    with pytest.raises(lg.SolverError, match="chordal_decomposition_enable"):
        hinfsyn_youla(p.plant, p.nmeas, p.ncon,
                      solver_options={"chordal_decomposition_enable": "yes"})


def test_bad_interface_is_a_problem_error():
    with pytest.raises(ProblemError, match="interface"):
        hinfsyn_youla(seed_plant(0.1), 1, 1, interface="mosek")


@pytest.mark.parametrize("interface", ["direct", "cvxpy"])
def test_solver_options_errors_and_accept_unknown(interface):
    """Unknown, read-only or out-of-range Clarabel settings are the library's SolverError
    (naming the cause), on both interfaces; cvxpy's ``accept_unknown`` is accepted by both."""
    kw = dict(basis=Laguerre(50.0, 6), grid=np.logspace(-2, 4, 60), interface=interface)
    for opts in ({"not_a_setting": 1}, {"default": 1}, {"max_iter": -1}):
        with pytest.raises(lg.SolverError) as err:
            hinfsyn_youla(seed_plant(0.1), 1, 1, solver_options=opts, **kw)
        assert str(err.value)
    d = hinfsyn_youla(seed_plant(0.1), 1, 1, solver_options={"accept_unknown": True}, **kw)
    assert d.stable and d.verified


@pytest.mark.parametrize(("draw", "theta_max"), [(100146, 1e3), (100429, 1e4)])
def test_singular_polish_takes_the_peaks_between_its_grid_points_and_keeps_a_small_q(
        draw, theta_max):
    """The least-norm point presses σ̄ to the bound on the grid and can pass β(1 + tol)
    between grid points; solves with those peaks added are kept (population draws with W2
    empty: 100146 ‖θ‖ 7.3e4 unpolished, 34 after a second solve; 100429 8.1e5, 1.8e3
    after more)."""
    from lmi_gimc.population import draw_problem

    p = draw_problem(draw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="youla")
    assert d.verified and d.info["polished"]
    assert d.info["theta_norm"] < theta_max
    assert d.gamma <= d.info["grid_bound"] * (1 + d.info["tol"])
