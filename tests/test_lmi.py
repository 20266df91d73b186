"""Tests of the LMI H∞ synthesis (lmi_gimc.synthesis.lmi).

Properties only: optimal γ against independent references, stability and exact norms of
the delivered controllers, σ̄ on frequency grids, invariances. Reference values:

* slycot (``control.hinfsyn``) on the seed problem's regular variants, where its γ agrees
  with its own controllers' exact norms (2e-5);
* an independent Riccati bisection (``_riccati_gamma`` below: Glover–Doyle conditions with
  scipy's CARE solver, every solution checked by its residual) on random plants — slycot is
  *not* a reference there: on ``_random_plant(1, ...)`` it reports γ = 0.0273 while its
  own controller achieves 2.58 and the optimum is 0.6389;
* for the singular seed problem (W2 empty), an independent regular formulation of the same
  infimum (see ``test_singular_seed_infimum``).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from conftest import HAS_SLYCOT, W1, W3, seed_mixsens, seed_plant

from lmi_gimc import (
    AssumptionError,
    InfeasibleError,
    LmiGimcError,
    SolverError,
    check_assumptions,
    hinfsyn,
    lft,
    mixed_sensitivity_plant,
    partition,
)
from lmi_gimc.synthesis import conic, verify_controller
from lmi_gimc.synthesis.lmi import LmiSynthesizer, clear_cache, compiled_lmi, hinfsyn_lmi
from lmi_gimc.systems import frequency_response, statespace

# Relative tolerance on γ_opt against the references (the requirement). Measured
# agreement is 1e-7..3e-5 (the largest on the open-loop-unstable MIMO plant, whose passes end
# "optimal_inaccurate" with a relative duality gap of 1e-6).
GAMMA_RTOL = 1e-4
# Verification tolerance of Design.verified (exact norm ≤ target·(1 + 1e-6)).
VERIFY_RTOL = 1e-6


# ------------------------------------------------------------------------------------------
# independent references
# ------------------------------------------------------------------------------------------
def _riccati_feasible(b, g: float) -> bool:
    """Glover–Doyle test at γ (general D11, D12 full column, D21 full row rank).

    X∞, Y∞ stabilising solutions of the H∞ Riccati equations with
    R = D1•ᵀD1• − diag(γ²I, 0) (and dually), X∞, Y∞ ⪰ 0, ρ(X∞Y∞) < γ², and Parrott's
    bounds on D11. scipy's CARE solver can return an inaccurate "solution" close to the
    optimum (residual 4e-3 at γ 0.07 % below it on _random_plant(1) with D11 = 0), so every
    solution is checked by its residual.
    """
    if np.linalg.norm(b.D11 @ (np.eye(b.nw) - np.linalg.pinv(b.D21) @ b.D21), 2) >= g:
        return False
    if np.linalg.norm((np.eye(b.nz) - b.D12 @ np.linalg.pinv(b.D12)) @ b.D11, 2) >= g:
        return False
    B = np.hstack([b.B1, b.B2])
    D1 = np.hstack([b.D11, b.D12])
    Rx = D1.T @ D1 - np.diag([g**2] * b.nw + [0.0] * b.nu)
    C = np.vstack([b.C1, b.C2])
    D2 = np.vstack([b.D11, b.D21])
    Ry = D2 @ D2.T - np.diag([g**2] * b.nz + [0.0] * b.ny)
    try:
        X = sla.solve_continuous_are(b.A, B, b.C1.T @ b.C1, Rx, s=b.C1.T @ D1)
        Y = sla.solve_continuous_are(b.A.T, C.T, b.B1 @ b.B1.T, Ry, s=b.B1 @ D2.T)
    except (np.linalg.LinAlgError, ValueError):
        return False
    qx = (X @ B + b.C1.T @ D1) @ np.linalg.solve(Rx, (X @ B + b.C1.T @ D1).T)
    rx = b.A.T @ X + X @ b.A + b.C1.T @ b.C1 - qx
    qy = (Y @ C.T + b.B1 @ D2.T) @ np.linalg.solve(Ry, (Y @ C.T + b.B1 @ D2.T).T)
    ry = b.A @ Y + Y @ b.A.T + b.B1 @ b.B1.T - qy
    if np.abs(rx).max() > 1e-8 * (np.abs(b.A.T @ X).max() + np.abs(b.C1.T @ b.C1).max()
                                  + np.abs(qx).max()):
        return False
    if np.abs(ry).max() > 1e-8 * (np.abs(b.A @ Y).max() + np.abs(b.B1 @ b.B1.T).max()
                                  + np.abs(qy).max()):
        return False
    tol = 1e-9 * max(1.0, np.abs(X).max(), np.abs(Y).max())
    if np.linalg.eigvalsh((X + X.T) / 2)[0] < -tol or np.linalg.eigvalsh((Y + Y.T) / 2)[0] < -tol:
        return False
    return bool(np.max(np.abs(np.linalg.eigvals(X @ Y))) < g**2)


def _riccati_gamma(P, nmeas: int, ncon: int, rtol: float = 1e-10) -> float:
    """Optimal γ by bisection on :func:`_riccati_feasible` (feasibility is monotone in γ).

    scipy's CARE solver sporadically rejects a feasible γ ("Hamiltonian eigenvalues too
    close to the imaginary axis": on the seed problem at 2 of 400 values in [0.875, 0.95],
    from the exactly-zero Y∞ of its disturbance-feedforward structure); such isolated false
    negatives would break the bisection, so a γ counts as feasible if it or one of two
    neighbours 1e-9 above passes (false positives are excluded by the residual checks).
    """
    b = partition(P, nmeas, ncon)

    def feasible(g):
        return any(_riccati_feasible(b, g * (1 + k * 1e-9)) for k in range(3))

    lo, hi = 1e-6, 1.0
    while not feasible(hi):
        lo, hi = hi, 2 * hi
        assert hi < 1e9, "no feasible gamma found"
    while hi - lo > rtol * hi:
        mid = math.sqrt(lo * hi) if hi / lo > 2 else (lo + hi) / 2
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _slycot_gamma(P, nmeas: int, ncon: int) -> float:
    """slycot's γ (sb10ad, the routine behind control.hinfsyn), called directly: the same
    number as control.hinfsyn (checked on the seed variants) without its 8 s overhead."""
    import slycot

    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    return float(slycot.sb10ad(A.shape[0], B.shape[1], C.shape[0], ncon, nmeas, 1e100,
                               A, B, C, D, job=1)[0])


def _random_plant(seed: int, n: int, nw: int, nu: int, nz: int, ny: int, *,
                  unstable: bool = False, d22: bool = False) -> ct.StateSpace:
    """A regular random generalized plant (D12 full column, D21 full row rank a.s.)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    if not unstable:
        A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[:nz, :nw] = 0.3 * rng.standard_normal((nz, nw))
    D[:nz, nw:] = rng.standard_normal((nz, nu))
    D[nz:, :nw] = rng.standard_normal((ny, nw))
    if d22:
        D[nz:, nw:] = rng.standard_normal((ny, nu))
    return statespace(A, B, C, D)


def _with_d22_zero(P, nmeas: int, ncon: int) -> ct.StateSpace:
    D = np.array(P.D, dtype=float)
    D[-nmeas:, -ncon:] = 0.0
    return statespace(P.A, P.B, P.C, D, P.dt)


def _sigma_max_grid(sys, omega) -> np.ndarray:
    return np.linalg.svd(frequency_response(sys, omega), compute_uv=False)[:, 0]


def _check_design(d, backoff: float = 0.01) -> None:
    """The properties every delivered design must have."""
    assert d.stable
    assert d.verified
    assert d.gamma <= d.gamma_target * (1 + VERIFY_RTOL)
    # no controller beats the infimum (beyond the stated accuracy)
    assert d.gamma >= d.gamma_opt - 2 * d.gamma_opt_accuracy - GAMMA_RTOL * d.gamma_opt
    # σ̄ of the closed loop on a grid (2000 points over 1e-4..1e6 rad/s, or up to the
    # Nyquist frequency) never above the verified norm. Evaluated on a minimal realisation:
    # the full closed loop of the disturbance-feedforward route keeps the exact
    # estimator's error modes (uncontrollable from w), and with controller poles near
    # 1e5 rad/s its A matrix has condition 4e12, so σ̄ evaluated on it carries relative
    # errors of 1e-4 at low frequency (measured 3e-5 above the norm at 1.6e-3 rad/s, while
    # the minimal realisation is 8e-6 below it). 1e-6 relative: the verification tolerance.
    # (python-control's minreal is slycot's TB01PD staircase: without slycot this grid
    # cross-check is left out; the exact norm above is checked either way)
    if HAS_SLYCOT:
        cl = ct.minreal(d.closed_loop, tol=1e-9, verbose=False)
        omega = np.logspace(-4, 6, 2000)
        if not (d.closed_loop.dt is None or d.closed_loop.dt == 0):
            omega = np.logspace(-4, math.log10(math.pi / d.closed_loop.dt), 2000)
        assert np.max(_sigma_max_grid(cl, omega)) <= d.gamma_target * (1 + VERIFY_RTOL)
    for key in ("solver", "status", "iterations", "compile_time", "solve_time", "verify_time",
                "controller_order", "fastest_controller_pole", "gamma_passes"):
        assert key in d.info


# ------------------------------------------------------------------------------------------
# the singular seed problem (W2 empty, D12 = 0)
# ------------------------------------------------------------------------------------------
@pytest.mark.slycot
def test_singular_seed_infimum():
    """γ_opt of the singular seed problem equals an independent regular formulation.

    The open GIMC plant gives z = [W1 (1 − G_N Q) d; W3 G_N Q d]. G_N is stable with no
    finite zeros, so T = G_N Q ranges (in closure, Q improper being approached by fast
    poles) over all stable proper T: the infimum is that of the *regular* problem with G_N
    replaced by 1, ‖[W1 (1 − T); W3 T]‖∞ over stable T — the mixed-sensitivity plant of
    G = 1 with W1, W3 (D12 = [−W1(∞); W3(∞)] full rank). Its optimum by the Riccati
    bisection and by slycot: 0.65727394 / 0.65727395.
    """
    P = seed_plant(None)
    failed = [a.name for a in check_assumptions(P, 1, 1) if not a.holds]
    assert failed == ["D12 full column rank"]
    P1 = mixed_sensitivity_plant(ct.tf([1.0], [1.0]), W1, None, W3)
    ref = _riccati_gamma(P1, 1, 1)
    ref_slycot = _slycot_gamma(P1, 1, 1)
    assert abs(ref - ref_slycot) <= 1e-6 * ref  # the two references agree (measured 1e-8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # backoff fallback, tested below
        d = hinfsyn_lmi(P, 1, 1)
    # measured |γ_opt − ref| / ref ≈ 1.5e-7 (three elimination levels, one pass)
    assert abs(d.gamma_opt - ref) <= GAMMA_RTOL * ref
    assert d.gamma_opt_accuracy <= GAMMA_RTOL * ref
    assert d.info["structure"]["R_levels"] == 3   # relative degree 3 of G_N
    assert d.info["structure"]["S_infinite"]       # y = d: disturbance feedforward


def test_singular_seed_controller():
    """A verified, stable controller; the backoff actually reached is reported.

    At 1 % backoff the near-optimal controllers of this problem need poles near 1e4 rad/s
    (W1 = 100 at DC forces |1 − T| ≲ 0.0066 at low frequency while T = G_N Q has to roll
    off with relative degree 3); the reconstruction reaches the 1 % asked (measured: 1 %,
    two homotopy steps, fastest pole 9.9e3 rad/s); if a level cannot be reached the
    lowest verified one is delivered with a warning (checked below with backoff 1e-3).
    """
    P = seed_plant(None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        d = hinfsyn_lmi(P, 1, 1)
    _check_design(d)
    achieved = d.info["backoff_achieved"]
    assert d.gamma_target == pytest.approx((1 + achieved) * d.gamma_opt, rel=1e-12)
    if achieved > 0.01 * (1 + 1e-9):
        assert any("backoff" in str(w.message) for w in caught)
    # 1 % is reached on this machine; the bound leaves room for a fallback one homotopy
    # step away on another BLAS (the fallback path itself is tested with backoff 1e-3)
    assert achieved <= 0.015
    assert d.fastest_controller_pole > 1e3  # the physics above: fast poles are needed
    # an explicit, reachable backoff is met without fallback
    d5 = hinfsyn_lmi(P, 1, 1, backoff=0.05)
    _check_design(d5, backoff=0.05)
    assert d5.gamma <= 1.05 * d5.gamma_opt * (1 + VERIFY_RTOL)
    assert d5.info["backoff_achieved"] == pytest.approx(0.05, rel=1e-9)
    # 0.1 % is out of numerical reach here: the lowest verified level is delivered, with
    # a warning naming the backoff (measured: 0.98 %)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        d3 = hinfsyn_lmi(P, 1, 1, backoff=1e-3)
    _check_design(d3, backoff=d3.info["backoff_achieved"])
    assert d3.info["backoff_achieved"] > 1e-3
    assert any("backoff" in str(w.message) for w in caught)


def test_singular_seed_regularisation_limit():
    """γ(ε) of the regularised problems (W2 = ε) decreases to the singular γ_opt.

    γ(ε) ≥ γ_inf for every ε (adding ε·u to z can only raise the norm) and γ(ε) → γ_inf.
    Measured by LMI: γ(ε) − γ_inf = 0.218, 0.076, 0.031, 0.014 for ε = 1e-1…1e-4 (slow,
    about ε^0.4: the fast-pole physics of test_singular_seed_controller); the test asks for
    monotone decrease, every value above γ_inf, and the gap shrinking by at least 1.5× per
    decade.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        g_inf = hinfsyn_lmi(seed_plant(None), 1, 1, backoff=0.05).gamma_opt
        gam = [hinfsyn_lmi(seed_plant(eps), 1, 1, backoff=0.05).gamma_opt
               for eps in (1e-1, 1e-2, 1e-3, 1e-4)]
    gaps = np.array(gam) - g_inf
    assert np.all(gaps > 0)
    assert np.all(np.diff(gam) < 0)
    assert np.all(gaps[:-1] / gaps[1:] >= 1.5)


# ------------------------------------------------------------------------------------------
# regular problems against slycot and the Riccati bisection
# ------------------------------------------------------------------------------------------
@pytest.mark.slycot
@pytest.mark.parametrize("name, P", [
    ("seed W2=0.1", seed_plant(0.1)),
    ("seed W2=0.01", seed_plant(0.01)),
    ("mixed sensitivity W2=0.1", seed_mixsens(0.1)),
])
def test_regular_seed_variants(name, P):
    """Against slycot's γ (sb10ad), which on these plants agrees with its own controller's
    exact norm to 2e-5 (its controller has a pole near −2e8). The Riccati bisection below
    is not used here: on these disturbance-feedforward plants Y∞ = 0 exactly and X∞ blows
    up at the optimum, and scipy's CARE solver then rejects feasible γ up to 3e-4 above
    it."""
    ref_slycot = _slycot_gamma(P, 1, 1)
    d = hinfsyn_lmi(P, 1, 1)
    # measured |γ_opt/slycot − 1| ≤ 7e-8
    assert abs(d.gamma_opt - ref_slycot) <= GAMMA_RTOL * ref_slycot, name
    _check_design(d)
    assert d.gamma <= 1.01 * d.gamma_opt * (1 + VERIFY_RTOL)
    assert d.info["backoff_achieved"] == pytest.approx(0.01, rel=1e-9)


@pytest.mark.parametrize("seed, dims, kw", [
    (1, (3, 2, 1, 2, 1), {}),
    (3, (4, 3, 2, 3, 2), {}),                  # MIMO 2×2
    (4, (5, 3, 2, 3, 2), {"unstable": True}),  # MIMO 2×2, open-loop unstable
    (5, (4, 2, 1, 2, 1), {"d22": True}),       # D22 ≠ 0
])
def test_random_plants_vs_riccati(seed, dims, kw):
    n, nw, nu, nz, ny = dims
    P = _random_plant(seed, *dims, **kw)
    ref = _riccati_gamma(_with_d22_zero(P, ny, nu), ny, nu)  # γ does not depend on D22
    d = hinfsyn_lmi(P, ny, nu)
    assert abs(d.gamma_opt - ref) <= GAMMA_RTOL * ref
    _check_design(d)
    assert d.gamma <= 1.01 * d.gamma_opt * (1 + VERIFY_RTOL)


def test_d22_handled():
    """D22 ≠ 0: same γ_opt as with D22 = 0, and the controller is verified on the true
    plant (lft with D22, independent of the design's own D22 transformation)."""
    P = _random_plant(5, 4, 2, 1, 2, 1, d22=True)
    P0 = _with_d22_zero(P, 1, 1)
    d = hinfsyn_lmi(P, 1, 1)
    d0 = hinfsyn_lmi(P0, 1, 1)
    assert abs(d.gamma_opt - d0.gamma_opt) <= 1e-6 * d0.gamma_opt  # measured 1e-9
    CL = lft(P, d.controller, 1, 1)
    omega = np.logspace(-3, 4, 3000)
    assert np.max(_sigma_max_grid(CL, omega)) <= d.gamma_target * (1 + VERIFY_RTOL)
    assert np.max(np.linalg.eigvals(np.asarray(CL.A)).real) < 0
    # the same controller on the D22 = 0 plant is a different closed loop (the mapping
    # K = K̃ (I + D22 K̃)^{-1} matters): its norm differs
    assert abs(d.gamma - verify_controller(P0, d.controller, 1, 1)["gamma"]) > 1e-3


# ------------------------------------------------------------------------------------------
# discrete time, scaling, reduced order
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, P, ny, nu", [
    ("random 3 states", _random_plant(1, 3, 2, 1, 2, 1), 1, 1),
    ("seed W2=0.1", seed_plant(0.1), 1, 1),
])
def test_discrete_time_bilinear(name, P, ny, nu):
    """The Tustin map s = (2/T)(z − 1)/(z + 1) preserves H∞ norms and maps stabilising
    controllers one-to-one, so the discrete γ_opt equals the continuous one (measured
    agreement 1e-8; T = 0.01 s)."""
    Pd = ct.c2d(P, 0.01, method="tustin")
    dc = hinfsyn_lmi(P, ny, nu)
    dd = hinfsyn_lmi(Pd, ny, nu)
    assert abs(dd.gamma_opt - dc.gamma_opt) <= GAMMA_RTOL * dc.gamma_opt, name
    assert dd.controller.dt == pytest.approx(0.01)
    _check_design(dd)


def test_state_scaling_invariance():
    """x ↦ diag(1e-3 … 1e3) x changes nothing but the realisation."""
    P = seed_plant(0.1)
    T = np.diag(np.logspace(-3, 3, P.nstates))
    Ti = np.linalg.inv(T)
    Ps = statespace(Ti @ P.A @ T, Ti @ P.B, P.C @ T, P.D)
    d = hinfsyn_lmi(P, 1, 1)
    ds = hinfsyn_lmi(Ps, 1, 1)
    assert abs(ds.gamma_opt - d.gamma_opt) <= GAMMA_RTOL * d.gamma_opt
    _check_design(ds)
    # both controllers are within the backoff on both realisations of the plant
    for K in (d.controller, ds.controller):
        for Q in (P, Ps):
            v = verify_controller(Q, K, 1, 1)
            assert v["stable"]
            assert v["gamma"] <= 1.01 * d.gamma_opt * (1 + 1e-5)


def test_reduced_order_state_feedback():
    """y = x (all states measured, D21 = 0): S does not enter its LMI, the minimum-trace
    (R, S) has S = R⁻¹ (σ = 1 for every mode, R − S⁻¹ = 0) and the controller is static."""
    rng = np.random.default_rng(7)
    n = 3
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 2))
    C1 = np.vstack([rng.standard_normal((1, n)), np.zeros((1, n))])
    D = np.zeros((2 + n, 2))
    D[1, 1] = 1.0  # z2 = u
    P = statespace(A, B, np.vstack([C1, np.eye(n)]), D)
    d = hinfsyn_lmi(P, n, 1)
    _check_design(d)
    assert d.order < n
    assert d.info["reduced_order"]


# ------------------------------------------------------------------------------------------
# errors
# ------------------------------------------------------------------------------------------
def test_gamma_below_optimum_is_infeasible():
    P = seed_plant(0.1)
    d = hinfsyn_lmi(P, 1, 1)
    with pytest.raises(InfeasibleError) as err:
        hinfsyn_lmi(P, 1, 1, gamma=0.9 * d.gamma_opt)
    assert "below the optimum" in str(err.value)
    # an explicit reachable target is met
    dg = hinfsyn_lmi(P, 1, 1, gamma=1.05 * d.gamma_opt)
    assert dg.gamma <= 1.05 * d.gamma_opt * (1 + VERIFY_RTOL)
    assert dg.gamma_target == pytest.approx(1.05 * d.gamma_opt, rel=1e-12)


def test_bad_solver_name():
    with pytest.raises(SolverError) as err:
        hinfsyn_lmi(seed_plant(0.1), 1, 1, solver="NO_SUCH_SOLVER")
    assert "CLARABEL" in str(err.value)  # the message lists what is installed
    assert "CLARABEL" in err.value.details["installed"]


def test_unstabilisable_plant():
    # an unstable mode (+1) that u cannot reach
    A = np.diag([1.0, -2.0])
    B = np.array([[1.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]])
    D = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    P = statespace(A, B, C, D)
    with pytest.raises(AssumptionError) as err:
        hinfsyn_lmi(P, 1, 1)
    assert isinstance(err.value, LmiGimcError)
    assert "stabilis" in str(err.value)


# ------------------------------------------------------------------------------------------
# compiled form, solvers, dispatch
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("interface", ["cvxpy", "direct"])
def test_compiled_form_reuses_canonicalisation(interface):
    clear_cache()
    P1, P2 = seed_plant(0.1), seed_plant(0.02)
    b = partition(P1, 1, 1)
    syn = compiled_lmi(b.n, b.nw, b.nu, b.nz, b.ny, interface=interface)
    assert compiled_lmi(b.n, b.nw, b.nu, b.nz, b.ny, interface=interface) is syn
    d1 = syn.solve(P1)
    d2 = syn.solve(P2)
    assert d1.info["interface"] == d2.info["interface"] == interface
    if interface == "cvxpy":
        assert all(sdp.problem.is_dpp() for sdp in conic.cached_sdps())
    else:  # nothing to canonicalise: the conic data go to Clarabel as they are
        assert all(isinstance(sdp, conic.ClarabelSDP) for sdp in conic.cached_sdps())
    # structural, not timed (timings belong to benchmarks/): the first solve of the
    # structure canonicalised, the second reused it
    assert not d1.info["canonicalisation_cached"]
    assert d2.info["canonicalisation_cached"]
    fresh = LmiSynthesizer(b.n, b.nw, b.nu, b.nz, b.ny, use_cache=False,
                           interface=interface).solve(P2)
    # same γ_opt as a fresh build (solver round-off only: measured 1e-9)
    assert abs(d2.gamma_opt - fresh.gamma_opt) <= 1e-6 * fresh.gamma_opt
    with pytest.raises(LmiGimcError):
        syn.solve(_random_plant(1, 3, 2, 1, 2, 1))  # wrong shape


def test_result_independent_of_history():
    """hinfsyn_lmi is a pure function of the plant: cold cache, warm cache, or no cache.

    The compiled problems are shared between plants of one structure (and a first solve
    canonicalises); whatever was solved before, the same plant must give bit-identical
    results (the sweep's executors compare serial and worker-process runs at 1e-9).
    """
    PA, PB, PC = seed_plant(0.1), seed_plant(0.02), seed_plant(0.05)
    omega = np.logspace(-3, 5, 200)

    def fingerprint(d):
        return d.gamma_opt, d.gamma, d.gamma_target, frequency_response(d.controller, omega)

    clear_cache()
    cold = fingerprint(hinfsyn_lmi(PA, 1, 1))
    hinfsyn_lmi(PB, 1, 1)
    hinfsyn_lmi(_random_plant(1, 3, 2, 1, 2, 1), 1, 1)  # other sizes in between
    hinfsyn_lmi(PC, 1, 1)
    warm = fingerprint(hinfsyn_lmi(PA, 1, 1))
    fresh = fingerprint(hinfsyn_lmi(PA, 1, 1, use_cache=False))
    for other in (warm, fresh):
        # exact equality (==): no tolerance, the computation is the same floating-point work
        assert other[:3] == cold[:3]
        np.testing.assert_array_equal(other[3], cold[3])


_PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


def _hydraulic(dc_gain: float):
    from lmi_gimc import load_problem, problem_plant

    pr = load_problem(_PROBLEMS / "hydraulic_actuator.toml")
    return problem_plant(pr.with_params({"W2.constant": 0.1, "W1.dc_gain": dc_gain}))[:3]


def _sp_2_11():
    from lmi_gimc import load_problem, problem_plant

    return problem_plant(load_problem(_PROBLEMS / "sp_example_2_11_siso.toml"))[:3]


# Cases where Clarabel ends (some) γ_opt passes with "AlmostSolved" (optimal_inaccurate)
# while its primal and dual objectives agree to ~1e-8: a SolverError in an earlier version.
# Measured |γ_opt/γ_riccati − 1|: 2.0e-5 (sp 2.11, passes "optimal_inaccurate"), 2.7e-7,
# 3.6e-7 ("optimal_inaccurate"), 7.0e-7, 5.5e-7.
@pytest.mark.parametrize("case", ["sp_2_11", "hyd_31.6", "hyd_139", "hyd_268", "hyd_518"])
def test_almost_solved_cases(case):
    P, ny, nu = _sp_2_11() if case == "sp_2_11" else _hydraulic(float(case.split("_")[1]))
    ref = hinfsyn(P, ny, nu, method="riccati").gamma_opt  # independent (Riccati bisection)
    d = hinfsyn_lmi(P, ny, nu)
    assert d.verified and d.stable
    assert d.info["status"] in ("optimal", "optimal_inaccurate")
    assert abs(d.gamma_opt - ref) <= GAMMA_RTOL * ref  # the 1e-4 requirement
    assert d.info["lmi_strictness"] == 0.0  # γ_opt LMIs solved non-strictly


def test_gamma_retry_after_solver_failure():
    """A γ_opt solve that stops short (here: forced by an 8-iteration limit, Clarabel status
    MaxIterations) is retried once with more iterations and 1e-7 tolerances."""
    P = seed_plant(0.1)
    ref = hinfsyn(P, 1, 1, method="riccati").gamma_opt
    # after the retry the controller stage uses the retry options too (with the 8-iteration
    # cap its LMIs stop short), so the requested backoff is reached without a warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        d = hinfsyn_lmi(P, 1, 1, solver_options={"max_iter": 8})
    assert d.info["gamma_retry"] is not None
    assert d.info["gamma_retry"]["first_status"] == "user_limit"
    assert d.info["gamma_retry"]["options"]["max_iter"] >= 1000
    assert d.verified and d.stable
    assert abs(d.gamma_opt - ref) <= GAMMA_RTOL * ref  # measured 6e-7
    assert hinfsyn_lmi(P, 1, 1).info["gamma_retry"] is None  # no retry when not needed


def test_scs_solver():
    """Any installed cvxpy SDP solver: SCS, with looser accuracy (first-order method)."""
    P = _random_plant(1, 3, 2, 1, 2, 1)
    ref = _riccati_gamma(P, 1, 1)
    d = hinfsyn_lmi(P, 1, 1, solver="SCS",
                    solver_options={"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 20000})
    assert d.info["solver"] == "SCS"
    # measured 5e-8; SCS's eps 1e-8 is relative to its scaled problem, so allow 1e-4
    assert abs(d.gamma_opt - ref) <= GAMMA_RTOL * ref
    _check_design(d)


def test_hinfsyn_dispatch():
    d = hinfsyn(seed_plant(0.1), 1, 1, method="lmi")
    assert d.method == "lmi"
    assert d.controller.ninputs == 1 and d.controller.noutputs == 1
    assert d.info["compile_time"] >= 0 and d.info["solve_time"] > 0
    assert d.info["solver"] == "CLARABEL"


@pytest.mark.parametrize("w2", [0.1, None])
def test_direct_and_cvxpy_interfaces_agree(w2):
    """The direct Clarabel interface solves the same conic problem as cvxpy's.

    Same data (up to the round-off of cvxpy's parameter tensor) and so the same γ_opt up
    to the solver's accuracy: both are checked against each other within the sum of their
    stated accuracies (1e-6 relative floors; measured difference 6e-8 on the singular
    seed, 1e-9 on W2 = 0.1), and both controllers are verified within the backoff.
    """
    P = seed_plant(w2)
    d = {i: hinfsyn_lmi(P, 1, 1, interface=i) for i in ("direct", "cvxpy")}
    a, c = d["direct"], d["cvxpy"]
    assert abs(a.gamma_opt - c.gamma_opt) <= a.gamma_opt_accuracy + c.gamma_opt_accuracy
    for x in d.values():
        assert x.stable
        assert x.gamma <= 1.01 * x.gamma_opt * (1 + 1e-6)
    assert a.info["interface"] == "direct" and c.info["interface"] == "cvxpy"


@pytest.mark.parametrize("interface", ["direct", "cvxpy"])
def test_unknown_clarabel_setting_is_a_solver_error(interface):
    with pytest.raises(SolverError) as err:
        hinfsyn_lmi(seed_plant(0.1), 1, 1, interface=interface,
                    solver_options={"not_a_setting": 1})
    assert "not_a_setting" in str(err.value)


def test_bad_interface_is_rejected():
    with pytest.raises(LmiGimcError, match="interface"):
        hinfsyn_lmi(seed_plant(0.1), 1, 1, interface="mosek-fusion")


@pytest.mark.parametrize("which", ["seed_w2_0.1", "sp_3_8"])
def test_regular_problems_take_two_homotopy_steps(which):
    """On regular problems the homotopy is one intermediate level (10× the backoff) and the
    target, both accepted (measured on every backoff from 5e-3 to 5e-2).

    Guards the intermediate-level check (closed-loop stability only): a stability test
    with a relative threshold once rejected SP 3.8's intermediate controller (a slow weight
    pole at −1e-4 against controller poles at 1e5) and the walk took six steps.
    """
    if which == "sp_3_8":
        from lmi_gimc import load_problem, problem_plant

        P, nmeas, ncon, _ = problem_plant(load_problem(_PROBLEMS / "sp_example_3_8_mimo.toml"))
    else:
        P, nmeas, ncon = seed_plant(0.1), 1, 1
    d = hinfsyn_lmi(P, nmeas, ncon)
    _check_design(d)
    steps = d.info["homotopy"]
    assert [s["ok"] for s in steps] == [True, True]
    assert steps[-1]["gamma"] == pytest.approx(1.01 * d.gamma_opt, rel=1e-12)


def test_discretised_singular_seed_gamma_opt_not_undercut():
    """A lone "AlmostSolved" rescaling pass may not set γ_opt.

    On the Tustin-discretised singular seed (Tustin preserves the H∞ norm, so the
    infimum is the continuous 0.657274) the third pass ends AlmostSolved at 0.6277 with
    a small gap and residuals, unconfirmed by its neighbours; selecting it put γ_b =
    1.01·γ_opt below the infimum (measured). γ_opt must not undercut the continuous
    infimum by more than 1e-3 relative (then γ_b = 1.01·γ_opt is still above it; measured:
    0.660162, 4.4e-3 *above*, the known inaccuracy of this stiff discretisation), the
    stated accuracy must cover the infimum (it reaches down to the unconfirmed passes:
    0.0325; the neighbour change alone, 0.0022, did not), and the 1 % backoff is reached.
    """
    P = ct.c2d(seed_plant(None), 0.01, method="tustin")
    ref = hinfsyn_lmi(seed_plant(None), 1, 1).gamma_opt
    d = hinfsyn_lmi(P, 1, 1)
    assert d.gamma_opt >= ref * (1 - 1e-3)
    assert abs(d.gamma_opt - ref) <= d.gamma_opt_accuracy
    _check_design(d)
    # every level the log calls ok was verified when it mattered, or never needed
    for h in d.info["homotopy"]:
        if h["ok"] and h.get("gamma_verified") is not None:
            assert h["gamma_verified"] <= h["gamma"] * (1 + 1e-6)


def test_mimo_elimination_route_reaches_the_backoff_on_both_interfaces():
    """A controller LMI that Clarabel does not finish with the true sparsity pattern is
    retried with the complete one (this MIMO elimination-route plant: through cvxpy it
    stopped at 1.16 % instead of 1 % before the retry)."""
    P = _random_plant(4, 5, 3, 2, 3, 2, unstable=True)
    for interface in ("direct", "cvxpy"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)
            d = hinfsyn_lmi(P, 2, 2, interface=interface)
        assert d.info["route"].startswith("elimination")
        _check_design(d)
        assert d.info["backoff_achieved"] == pytest.approx(0.01, rel=1e-9)


@pytest.mark.parametrize("interface", ["direct", "cvxpy"])
@pytest.mark.parametrize("opts", [{"default": 1}, {"equilibrate_max_iter": -3}])
def test_bad_clarabel_option_values_are_solver_errors(interface, opts):
    """Read-only or out-of-range settings: the library's SolverError, not a raw
    AttributeError/OverflowError from Clarabel's bindings."""
    with pytest.raises(SolverError):
        hinfsyn_lmi(seed_plant(0.1), 1, 1, interface=interface, solver_options=opts)


def test_controller_stage_rescue_walk_when_the_first_walks_fail(monkeypatch):
    """When the homotopy's first walk (and so its eager repeat) reaches no level, a last
    walk starts afresh at 2·γ_opt (identity coordinates, every level verified): forced
    here by failing the walks that start from the default distance, on the seed with
    W2 = 0.1; the rescued design verifies and its log marks the rescue's levels."""
    from lmi_gimc.synthesis.lmi import homotopy

    walk = homotopy._homotopy
    forced = []

    def failing_first(step, gamma_opt, gamma_b, *, e0=None, **kw):
        if e0 is None:  # the first and the eager walks; the rescue starts at e0 = 1
            forced.append(gamma_b)
            return None, [{"gamma": gamma_b, "ok": False, "reason": "forced failure"}]
        return walk(step, gamma_opt, gamma_b, e0=e0, **kw)

    monkeypatch.setattr(homotopy, "_homotopy", failing_first)
    P = seed_plant(0.1)
    d = hinfsyn_lmi(P, 1, 1, use_cache=False)
    assert forced, "the first walk was not forced"
    assert d.stable and d.verified
    assert d.gamma <= d.gamma_target * (1 + 1e-6)
    log = d.info["homotopy"]
    assert any(e.get("reason") == "forced failure" for e in log)
    assert any(e.get("rescue") and e["ok"] for e in log)
