"""Tests of the Riccati (Glover–Doyle) reference method, lmi_gimc.synthesis.riccati.

Independent references used here:

* python-control 0.10.2 ``control.hinfsyn`` and slycot 0.7.1 ``sb10ad`` (SLICOT SB10AD,
  continuous) and ``sb10dd`` (SLICOT SB10DD, discrete) — Fortran implementations of the
  same theory with their own normalisation, Riccati solvers and γ search. SB10AD's γ
  tolerance is *absolute* (``gtol``, default sqrt(eps) ≈ 1.5e-8, read in SB10AD.f);
  ``control.hinfsyn`` passes no tolerance, starts at γ = 1e100 and uses JOB = 3
  (bisection, then a downward scan in steps of 0.1).
* :func:`lmi_gimc.hinf_norm` (Bruinsma–Steinbuch) for every closed-loop norm.
* The sound frequency-wise Parrott lower bound (:func:`gamma_lower_bound`), which shows
  where SB10AD is wrong.
* For the Nehari (Hankel) lower bound: a closed-form one-block model-matching problem
  (optimum 1/3), the Riccati bisection with the bound switched off, and the Riccati test
  just below the bound.

slycot is in the ``test`` extras; SB10AD is only ever called on problems whose
assumptions were checked first (it can loop for a very long time on singular ones: its
JOB = 3 scan runs from the last accepted γ down to 0 in steps of 0.1).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import control as ct
import numpy as np
import pytest
from conftest import seed_mixsens, seed_plant

from lmi_gimc import (
    AssumptionError,
    InfeasibleError,
    SolverError,
    check_assumptions,
    gimc_plant,
    hinf_norm,
    hinfsyn,
    lft,
    mixed_sensitivity_plant,
)
from lmi_gimc.problem import load_problem
from lmi_gimc.synthesis import riccati as riccati_module
from lmi_gimc.synthesis.riccati import (
    _h2_gains,
    _prepare,
    _youla_blocks,
    bilinear_to_continuous,
    bilinear_to_discrete,
    gamma_lower_bound,
    hinfsyn_riccati,
    regularize_plant,
    regularized_gamma_sequence,
    riccati_feasible,
)
from lmi_gimc.systems import frequency_response, statespace, tf_to_statespace

try:
    import slycot
except ImportError:  # the tests that need it are marked `slycot` and skip (conftest.py)
    slycot = None

# Reference values: control.hinfsyn(P, 1, 1)[2] with python-control 0.10.2 and slycot 0.7.1
# (SB10AD, default gtol sqrt(eps) absolute), on the plants built by tests/conftest.py:
#   import control as ct; from conftest import seed_plant, seed_mixsens
#   [ct.hinfsyn(P, 1, 1)[2] for P in (seed_plant(0.1), seed_plant(0.01),
#    seed_plant(1e-3), seed_plant(1e-4), seed_mixsens(0.1))]
REF_SEED_W2 = {
    0.1: 0.8752088614771111,
    0.01: 0.7333658979117873,
    1e-3: 0.6885986363891866,
    1e-4: 0.6712602239206734,
}
REF_MIXSENS_W2_01 = 0.8752088614771111

# Agreement required: 1e-6 relative in γ. Both sides are far more accurate than
# that here (ours at gtol=1e-8 relative, SB10AD at 1.5e-8 absolute on γ ≈ 0.7–0.9; the
# observed differences are ~1e-7 relative), so 1e-6 has margin without being loose.
REL_GAMMA = 1e-6


def random_plant(seed: int, n: int, nw: int, nu: int, nz: int, ny: int, *, d11: bool,
                 d22: bool) -> ct.StateSpace:
    """Random regular plant: D12 full column rank, D21 full row rank (generic Gaussian).

    A is shifted so that its spectral abscissa is a random number around 0 (about half
    the plants are open-loop unstable). Regularity (A1–A5) is asserted by the callers.
    """
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) - 0.5 * rng.standard_normal()) * np.eye(n)
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    if d11:
        D[:nz, :nw] = 0.3 * rng.standard_normal((nz, nw))
    D[:nz, nw:] = rng.standard_normal((nz, nu))
    D[nz:, :nw] = rng.standard_normal((ny, nw))
    if d22:
        D[nz:, nw:] = 0.5 * rng.standard_normal((ny, nu))
    return ct.ss(A, B, C, D)


def assert_regular(P, nmeas, ncon):
    bad = [a.name for a in check_assumptions(P, nmeas, ncon) if not a.holds]
    assert not bad, f"test plant is not regular: {bad}"


def sb10ad_gamma(P, nmeas: int, ncon: int, gamma0: float) -> float:
    """SB10AD's γ estimate by bisection only (JOB = 1) from an admissible γ0.

    Absolute tolerance 1e-10·γ0, i.e. far tighter than the default, so that the 1e-6
    comparison measures the methods and not SB10AD's stopping rule.
    """
    out = slycot.sb10ad(P.nstates, P.ninputs, P.noutputs, ncon, nmeas, gamma0, P.A, P.B,
                        P.C, P.D, job=1, gtol=1e-10 * gamma0)
    return float(out[0])


def sb10ad_controller(P, nmeas: int, ncon: int, gamma: float) -> ct.StateSpace:
    """SB10AD's suboptimal (central) controller at the given γ (JOB = 4)."""
    out = slycot.sb10ad(P.nstates, P.ninputs, P.noutputs, ncon, nmeas, gamma, P.A, P.B,
                        P.C, P.D, job=4)
    return ct.ss(*out[1:5])


# ---------------------------------------------------------------------------------------
# Seed problem, regular variants
# ---------------------------------------------------------------------------------------
@pytest.mark.slycot
@pytest.mark.parametrize(
    "make, ref",
    [
        (lambda: seed_plant(0.1), REF_SEED_W2[0.1]),
        (lambda: seed_plant(0.01), REF_SEED_W2[0.01]),
        (lambda: seed_mixsens(0.1), REF_MIXSENS_W2_01),
    ],
    ids=["gimc_W2=0.1", "gimc_W2=0.01", "mixsens_W2=0.1"],
)
def test_seed_regular_matches_control_hinfsyn(make, ref):
    P = make()
    d = hinfsyn_riccati(P, 1, 1, gtol=1e-8)
    # stored reference (provenance above) and the live one agree with ours
    assert d.gamma_opt == pytest.approx(ref, rel=REL_GAMMA)
    gamma_ct = ct.hinfsyn(P, 1, 1)[2]
    assert d.gamma_opt == pytest.approx(gamma_ct, rel=REL_GAMMA)
    # the delivered controller: stable loop, exact norm within [γ_opt, target]
    assert d.method == "riccati"
    assert d.stable and d.verified
    assert d.gamma_target == pytest.approx(1.01 * d.gamma_opt, rel=1e-12)  # default backoff
    assert d.gamma_opt * (1 - 1e-8) <= d.gamma <= d.gamma_target
    # SB10AD's central controller at the same level gives the same closed-loop norm: the
    # central controller is unique (maximum entropy), whatever the realisation. 1e-6
    # relative: both norms come from hinf_norm(tol=1e-10) on closed loops computed from
    # well-conditioned Riccati solutions at 1 % above the optimum.
    Ks = sb10ad_controller(P, 1, 1, d.gamma_target)
    assert hinf_norm(lft(P, Ks, 1, 1)) == pytest.approx(d.gamma, rel=1e-6)
    for key in ("compile_time", "solve_time", "status", "solver"):
        assert key in d.info


def test_dispatch_through_hinfsyn():
    d = hinfsyn(seed_plant(0.1), 1, 1, method="riccati")
    assert d.method == "riccati"
    assert d.gamma_opt == pytest.approx(REF_SEED_W2[0.1], rel=REL_GAMMA)


# ---------------------------------------------------------------------------------------
# Every problem file
# ---------------------------------------------------------------------------------------
PROBLEM_FILES = sorted((Path(__file__).resolve().parents[1] / "problems").glob("*.toml"))


def _problem_generalized_plant(problem):
    """The plant a problem file asks for: GIMC Q-design plant with a K0 (form from
    ``[design]``, default "open"), else the plain mixed-sensitivity plant."""
    if problem.K0 is not None:
        P = gimc_plant(problem.plant, problem.K0, problem.W1, problem.W2, problem.W3,
                       form=problem.design.get("form", "open"))
    else:
        P = mixed_sensitivity_plant(problem.plant, problem.W1, problem.W2, problem.W3)
    return P, problem.ny, problem.nu


@pytest.mark.slycot
@pytest.mark.parametrize("path", PROBLEM_FILES, ids=lambda p: p.stem)
def test_problem_files(path):
    """Regular problems: γ_opt agrees with control.hinfsyn (and the paper's printed γ, to
    its printed digits); singular ones: AssumptionError naming the assumption — SB10AD is
    never called on them."""
    problem = load_problem(path)
    P, ny, nu = _problem_generalized_plant(problem)
    failed = [a.name for a in check_assumptions(P, ny, nu) if not a.holds]
    if failed:
        t0 = time.perf_counter()
        with pytest.raises(AssumptionError) as exc:
            hinfsyn_riccati(P, ny, nu)
        assert time.perf_counter() - t0 < 2.0
        assert [a.name for a in exc.value.assumptions] == failed
        assert failed[0] in str(exc.value)
        return
    d = hinfsyn_riccati(P, ny, nu, gtol=1e-8)
    assert d.verified
    assert d.gamma_opt == pytest.approx(ct.hinfsyn(P, ny, nu)[2], rel=REL_GAMMA)
    printed = (getattr(problem, "paper", None) or {}).get("gamma")
    if printed is not None:
        # the source prints γ with two decimals (e.g. 2.80 for 2.7955): half a unit of
        # the last printed digit, plus rounding slack
        assert abs(d.gamma_opt - float(printed)) <= 0.005 + 1e-9


# ---------------------------------------------------------------------------------------
# Random well-posed plants, SISO and MIMO, D11 and D22 zero and nonzero
# ---------------------------------------------------------------------------------------
# (seed, n, nw, nu, nz, ny, d11, d22); all regular (asserted), n ≤ 20.
RANDOM_CASES = [
    (1001, 10, 2, 2, 4, 2, False, False),
    (1003, 17, 1, 1, 1, 1, False, True),
    (1006, 10, 4, 2, 3, 2, True, True),
    (1012, 13, 2, 1, 3, 2, True, True),
    (1013, 19, 2, 2, 4, 2, False, False),
    (1014, 4, 2, 2, 3, 2, True, False),
    (1018, 18, 3, 1, 3, 1, True, True),
    (1027, 2, 3, 2, 2, 1, False, True),
    (4, 20, 4, 2, 3, 2, True, True),
]


@pytest.mark.slycot
@pytest.mark.parametrize("case", RANDOM_CASES, ids=lambda c: f"seed{c[0]}_n{c[1]}")
def test_random_plants_match_sb10ad(case):
    seed, n, nw, nu, nz, ny, d11, d22 = case
    P = random_plant(seed, n, nw, nu, nz, ny, d11=d11, d22=d22)
    assert_regular(P, ny, nu)
    d = hinfsyn_riccati(P, ny, nu, gtol=1e-8)
    gamma_sb = sb10ad_gamma(P, ny, nu, 2.0 * d.info["bracket"][1])
    assert d.gamma_opt == pytest.approx(gamma_sb, rel=REL_GAMMA)
    # our sound lower bound holds for the independent estimate too
    assert gamma_lower_bound(P, ny, nu)["parrott_frequency"] <= gamma_sb * (1 + 1e-9)
    # closed loops: ours and SB10AD's central controller at the same level agree and are
    # both below the level (1e-6 relative: see the seed test; observed ~1e-12)
    assert d.stable and d.verified
    Ks = sb10ad_controller(P, ny, nu, d.gamma_target)
    CLs = lft(P, Ks, ny, nu)
    gamma_cl_sb = hinf_norm(CLs)
    assert gamma_cl_sb == pytest.approx(d.gamma, rel=1e-6)
    assert gamma_cl_sb <= d.gamma_target * (1 + 1e-9)
    # frequency responses of the two controllers agree (realisations differ)
    w = np.logspace(-2, 3, 40)
    Fk = frequency_response(d.controller, w)
    Fs = frequency_response(Ks, w)
    assert np.max(np.abs(Fk - Fs)) <= 1e-5 * max(1.0, np.max(np.abs(Fs)))


@pytest.mark.slycot
def test_sb10ad_gamma_violates_sound_bound_where_it_disagrees():
    """On this plant control.hinfsyn reports a γ below a *sound* lower bound.

    SB10AD accepts a γ when its controller gives a stable loop, without testing the
    Riccati conditions (its Y-Riccati solve reports rcond ≈ 1e-16 here); its own controller
    then misses its claimed γ by ~40 %. The frequency-wise Parrott bound (valid for every
    stabilising controller) proves that γ unattainable; ours respects the bound and its
    controller achieves its target.
    """
    P = random_plant(2, 6, 3, 2, 3, 2, d11=True, d22=True)
    assert_regular(P, 2, 2)
    K_ct, _, gamma_ct, _ = ct.hinfsyn(P, 2, 2)
    bound = gamma_lower_bound(P, 2, 2)["bound"]
    assert gamma_ct < bound  # the reference is provably wrong here
    assert hinf_norm(lft(P, K_ct, 2, 2)) > 1.2 * gamma_ct
    d = hinfsyn_riccati(P, 2, 2)
    assert d.gamma_opt >= bound
    assert d.verified
    # the level is nearly tight against the bound (within 0.1 %): γ_opt is not inflated
    assert d.gamma_opt <= bound * 1.001


# ---------------------------------------------------------------------------------------
# Singular problems: clear errors, no hang, and the regularised limit
# ---------------------------------------------------------------------------------------
def test_seed_singular_raises_assumption_error_quickly():
    P = seed_plant(None)
    t0 = time.perf_counter()
    with pytest.raises(AssumptionError, match="D12") as exc:
        hinfsyn_riccati(P, 1, 1)
    assert time.perf_counter() - t0 < 2.0  # a rank check, not an iteration
    assert [a.name for a in exc.value.assumptions] == ["D12 full column rank"]
    assert "regularize" in str(exc.value) and "lmi" in str(exc.value)
    with pytest.raises(AssumptionError, match="D12"):
        riccati_feasible(P, 1, 1, 1.0)


def test_seed_singular_regularized_sequence():
    P = seed_plant(None)
    eps = (1e-1, 1e-2, 1e-3, 1e-4)
    rows = regularized_gamma_sequence(P, 1, 1, eps=eps, gtol=1e-8)
    g = [r.gamma_opt for r in rows]
    # P_eps is seed_plant(W2=eps) up to the order of the z rows (z2 = W2·u): the values
    # must match control.hinfsyn on those regular plants (REF_SEED_W2).
    for e, value in zip(eps, g, strict=True):
        assert value == pytest.approx(REF_SEED_W2[e], rel=REL_GAMMA)
    # non-increasing as eps decreases (each P_eps contains the next): up to gtol
    assert all(b <= a * (1 + 1e-8) for a, b in zip(g, g[1:], strict=False))
    # converging: the last step changes γ by less than 3 % (observed 2.5 %)
    assert (g[-2] - g[-1]) / g[-1] < 0.03
    # the sound frequency-wise bound of the singular plant sits below the whole sequence
    bound = gamma_lower_bound(P, 1, 1)
    assert math.isnan(bound["parrott_d"])  # condition (i) needs a full-rank D12
    assert 0 < bound["bound"] <= g[-1]
    # each regularised controller verified on the ORIGINAL plant, below its target
    for r in rows:
        assert r.stable
        assert r.gamma_verified <= 1.01 * r.gamma_opt * (1 + 1e-9)


def test_regularized_design_is_verified_on_original_plant():
    P = seed_plant(None)
    d = hinfsyn_riccati(P, 1, 1, regularize=1e-3)
    assert d.info["regularized"] == 1e-3
    assert "original" in d.info["note"] and "P_eps" in d.info["note"]
    assert d.plant.noutputs == P.noutputs and d.plant.ninputs == P.ninputs
    assert d.stable and d.verified
    # the regularised optimum is an upper bound on the original infimum; the verified
    # norm on P is below it (P's loop is a sub-block of P_eps's loop)
    assert d.gamma <= d.gamma_target
    assert d.gamma_opt == pytest.approx(REF_SEED_W2[1e-3], rel=REL_GAMMA)


def test_regularize_plant_structure():
    P = seed_plant(None)
    Pe = regularize_plant(P, 1, 1, 0.5)
    assert (Pe.noutputs, Pe.ninputs) == (P.noutputs + 1, P.ninputs)  # only D12 side
    # at every frequency, P's blocks are sub-blocks of P_eps's; the new row is 0.5·u
    w = np.logspace(-2, 3, 7)
    F, Fe = frequency_response(P, w), frequency_response(Pe, w)
    nz = P.noutputs - 1
    assert np.allclose(Fe[:, :nz, :], F[:, :nz, :], rtol=1e-12, atol=0)
    assert np.allclose(Fe[:, nz, :], [0.0, 0.5], rtol=0, atol=1e-14)
    assert np.allclose(Fe[:, -1, :], F[:, -1, :], rtol=1e-12, atol=0)
    both = regularize_plant(P, 1, 1, 0.5, which="both")
    assert (both.noutputs, both.ninputs) == (P.noutputs + 1, P.ninputs + 1)


def test_d21_deficient_raises_and_regularizes():
    P0 = random_plant(1014, 4, 2, 2, 3, 2, d11=True, d22=False)
    A, B, C, D = (np.array(M) for M in (P0.A, P0.B, P0.C, P0.D))
    D[3:, :2] = 0.0  # D21 = 0: noise-free measurements
    P = ct.ss(A, B, C, D)
    with pytest.raises(AssumptionError, match="D21"):
        hinfsyn_riccati(P, 2, 2)
    d = hinfsyn_riccati(P, 2, 2, regularize=1e-2)
    assert d.info["regularized"] == 1e-2
    assert d.verified


def test_axis_zero_of_p12_raises():
    # GIMC "closed" form: S0 has a zero at s = 0 (integrator of K0), hence P12 too
    P = seed_plant(0.1, form="closed")
    with pytest.raises(AssumptionError, match="zeros"):
        hinfsyn_riccati(P, 1, 1)


def test_unstabilisable_plant_is_not_regularized_away():
    # an unstable mode (s = +1) reachable by w but not by u
    A = np.diag([1.0, -2.0])
    B = np.array([[1.0, 0.0], [1.0, 1.0]])  # [B1 B2]
    C = np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 1.0]])
    D = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    P = ct.ss(A, B, C, D)
    for reg in (None, 1e-2):
        with pytest.raises(AssumptionError, match="stabilisable"):
            hinfsyn_riccati(P, 1, 1, regularize=reg)


def test_regularize_on_regular_problem_is_noted_not_applied():
    d = hinfsyn_riccati(seed_plant(0.1), 1, 1, regularize=1e-3)
    assert d.info["regularized"] is None
    assert "ignored" in d.info["note"]
    assert d.gamma_opt == pytest.approx(REF_SEED_W2[0.1], rel=REL_GAMMA)


# ---------------------------------------------------------------------------------------
# Options and errors
# ---------------------------------------------------------------------------------------
def test_explicit_gamma_and_infeasible_gamma():
    P = seed_plant(0.1)
    d = hinfsyn_riccati(P, 1, 1, gamma=1.0)
    assert d.gamma_target == 1.0
    assert d.verified and d.gamma < 1.0
    with pytest.raises(InfeasibleError, match="gamma_opt"):
        hinfsyn_riccati(P, 1, 1, gamma=0.8)  # below REF_SEED_W2[0.1] = 0.8752


def test_feasibility_test_brackets_optimum():
    P = seed_plant(0.1)
    ok, reason, data = riccati_feasible(P, 1, 1, REF_SEED_W2[0.1] * (1 + 1e-5))
    assert ok and reason == "" and data["X"] is not None
    ok, reason, _ = riccati_feasible(P, 1, 1, REF_SEED_W2[0.1] * (1 - 1e-5))
    assert not ok and reason


def test_iteration_cap_gives_clear_error():
    with pytest.raises(SolverError, match="max_iter"):
        hinfsyn_riccati(seed_plant(0.1), 1, 1, max_iter=2)


@pytest.mark.parametrize("kw", [{"gtol": 0.0}, {"backoff": -1.0}, {"gamma": -1.0},
                                {"regularize": 0.0}, {"max_iter": 0}])
def test_bad_options(kw):
    with pytest.raises(ValueError):
        hinfsyn_riccati(seed_plant(0.1), 1, 1, **kw)


# ---------------------------------------------------------------------------------------
# Discrete time
# ---------------------------------------------------------------------------------------
def test_bilinear_transform_roundtrip_and_frequency_map():
    P = ct.c2d(random_plant(1006, 10, 4, 2, 3, 2, d11=True, d22=True), 0.1)
    Pc = bilinear_to_continuous(P)
    theta = np.linspace(0.05, 3.0, 9)  # rad/sample
    Fd = frequency_response(P, theta / 0.1)
    Fc = frequency_response(Pc, np.tan(theta / 2))  # e^{jθ} ↔ jω with ω = tan(θ/2)
    assert np.allclose(Fd, Fc, rtol=1e-9, atol=1e-12)
    back = bilinear_to_discrete(Pc, 0.1)
    assert back.dt == 0.1
    assert np.allclose(frequency_response(back, theta / 0.1), Fd, rtol=1e-9, atol=1e-12)


def test_discrete_singular_names_the_transformed_assumption():
    # z = w (C1 = 0, D12 = 0): P12 ≡ 0, so P12(z = -1), the D12 of the continuous
    # equivalent, is zero too
    P = ct.ss([[0.5]], [[1.0, 1.0]], [[0.0], [1.0]], [[1.0, 0.0], [1.0, 0.0]], 0.1)
    with pytest.raises(AssumptionError, match="z = -1"):
        hinfsyn_riccati(P, 1, 1)


def test_static_plant():
    # z = 0.5 w + u, y = 0.3 w + 2 u: K = 0.5/0.7 cancels w exactly, so γ_opt = 0
    P = statespace(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)),
                   [[0.5, 1.0], [0.3, 2.0]])
    d = hinfsyn_riccati(P, 1, 1)
    assert d.verified and d.order == 0
    assert d.gamma < 1e-6 and d.gamma_opt < 1e-6


@pytest.mark.slycot
@pytest.mark.parametrize(
    "make, ny, nu",
    [
        (lambda: ct.c2d(random_plant(1003, 17, 1, 1, 1, 1, d11=False, d22=True), 0.1), 1, 1),
        (lambda: ct.c2d(random_plant(1006, 10, 4, 2, 3, 2, d11=True, d22=True), 0.1), 2, 2),
    ],
    ids=["siso_n17", "mimo_n10"],
)
def test_discrete_vs_continuous_equivalent_and_sb10dd(make, ny, nu):
    P = make()
    assert_regular(P, ny, nu)
    d = hinfsyn_riccati(P, ny, nu, gtol=1e-8)
    assert d.controller.dt == P.dt
    assert d.stable and d.verified
    # the bilinear continuous equivalent has the same optimum and, with the continuous
    # controller, the same closed-loop norm: checks the controller's way back to z
    Pc = bilinear_to_continuous(P)
    dc = hinfsyn_riccati(Pc, ny, nu, gtol=1e-8)
    # the same problem in other coordinates (the design maps with α = 2/dt, this test
    # with α = 1): the two optima agree within their stated accuracies
    assert abs(dc.gamma_opt - d.gamma_opt) <= dc.gamma_opt_accuracy + d.gamma_opt_accuracy
    assert dc.gamma == pytest.approx(d.gamma, rel=1e-6)  # two hinf_norm runs, tol 1e-10
    # SB10DD (discrete formulas, no transform) independently: admissible just above our
    # γ_opt, not just below. ±1e-4 leaves room for SB10DD's own conditioning near the
    # optimum while pinning γ_opt far more tightly than any modelling question needs.
    def sb10dd_ok(gamma):
        try:
            slycot.sb10dd(P.nstates, P.ninputs, P.noutputs, nu, ny, gamma, P.A, P.B, P.C,
                          P.D)
        except slycot.exceptions.SlycotArithmeticError:
            return False
        return True
    assert sb10dd_ok(d.gamma_opt * (1 + 1e-4))
    assert not sb10dd_ok(d.gamma_opt * (1 - 1e-4))


def test_lower_bound_is_sound_on_seed():
    b = gamma_lower_bound(seed_plant(0.1), 1, 1)
    assert 0 < b["bound"] <= REF_SEED_W2[0.1]
    assert math.isfinite(b["frequency"])


# ---------------------------------------------------------------------------------------
# Hankel (Nehari) lower bound
# ---------------------------------------------------------------------------------------
def _freq(G, w):
    """Frequency response of an (A, B, C, D) tuple at the frequencies w (rad/s)."""
    return frequency_response(statespace(*G, 0), w)


def _gamma_opt_without_hankel(P, ny, nu, **kw):
    """γ_opt by the Riccati γ search, which does not use the Hankel bound: an estimate
    independent of the bound under test."""
    return hinfsyn_riccati(P, ny, nu, **kw).gamma_opt


def one_block_model_matching():
    """P11 = 1/(s+2), P12 = (s−1)/(s+1), P21 = 1, P22 = 0: inputs [w; u], outputs [z; y].

    Stable plant, so the stabilising K are the stable K and T = P11 + P12 K. P12 is inner,
    so inf ‖T‖∞ = dist(P12~ P11, RH∞); P12~ P11 = (s+1)/((s−1)(s+2)) has antistable part
    (2/3)/(s−1), of Hankel norm (2/3)/(2·1) = 1/3.
    """
    T = ct.tf([[[1.0], [1.0, -1.0]], [[1.0], [0.0]]],
              [[[1.0, 2.0], [1.0, 1.0]], [[1.0], [1.0]]])
    return tf_to_statespace(T)


def test_hankel_bound_closed_form_one_block():
    P = one_block_model_matching()
    assert_regular(P, 1, 1)
    b = gamma_lower_bound(P, 1, 1)
    # 1e-9 relative: a 2-state problem, every step (Riccati, Schur, Sylvester, Lyapunov)
    # is backward stable on well-conditioned data (observed error ~1e-15)
    assert b["hankel"] == pytest.approx(1 / 3, rel=1e-9)
    assert b["hankel_reason"] == ""
    assert b["bound"] == b["hankel"]
    # the Parrott bounds see nothing here (one-block problem): the RHP zero of P12 is
    # what limits the performance, and only the Hankel bound captures it
    assert b["parrott_frequency"] == 0.0 and b["parrott_d"] == 0.0
    d = hinfsyn(P, 1, 1, method="riccati")
    # gamma_opt is a γ that passed the test, within its stated accuracy of the optimum
    assert 1 / 3 * (1 - 1e-9) <= d.gamma_opt <= 1 / 3 + d.gamma_opt_accuracy + 1e-15
    assert d.gamma_opt == pytest.approx(1 / 3, rel=1e-8)
    assert d.verified and d.gamma <= d.gamma_target
    # the test just above / below 1/3 (±1e-6: far beyond its decision tolerances here)
    assert riccati_feasible(P, 1, 1, (1 + 1e-6) / 3)[0]
    assert not riccati_feasible(P, 1, 1, (1 - 1e-6) / 3)[0]


def test_hankel_closed_form_lmi():
    # The LMI method (interior point, non-strict LMIs): ~1e-4 relative is what it resolves
    # on this 2-state problem (observed 5.5e-5); ~0.1 s.
    d = hinfsyn(one_block_model_matching(), 1, 1, method="lmi")
    assert d.gamma_opt == pytest.approx(1 / 3, rel=1e-4)


@pytest.mark.parametrize("case", [(1006, 10, 4, 2, 3, 2, True, True),
                                  (1014, 4, 2, 2, 3, 2, True, False),
                                  (1003, 17, 1, 1, 1, 1, False, True)],
                         ids=lambda c: f"seed{c[0]}")
def test_youla_parametrisation_and_inner_factors(case):
    """T11 + T12 Q T21 = lft(P, lft(J, Q)) for random stable Q (ZDG Thm 12.8 generator,
    positive feedback), and with the H2 gains T12 = U is inner, T21 = V co-inner."""
    seed, n, nw, nu, nz, ny, d11, d22 = case
    nrm = _prepare(random_plant(seed, n, nw, nu, nz, ny, d11=d11, d22=d22), ny, nu)
    F, L = _h2_gains(nrm)
    T11, U, V = _youla_blocks(nrm, F, L)
    assert np.max(np.linalg.eigvals(U[0]).real) < 0
    assert np.max(np.linalg.eigvals(V[0]).real) < 0
    w = np.array([0.0, 0.03, 0.7, 2.0, 15.0, 400.0])
    Fu, Fv = _freq(U, w), _freq(V, w)
    # inner / co-inner: 1e-9 (Riccati solutions of moderately conditioned problems;
    # observed ~1e-13)
    for k in range(len(w)):
        assert np.allclose(Fu[k].conj().T @ Fu[k], np.eye(nu), rtol=0, atol=1e-9)
        assert np.allclose(Fv[k] @ Fv[k].conj().T, np.eye(ny), rtol=0, atol=1e-9)
    A, B2, C2 = nrm.A, nrm.B2, nrm.C2
    J = statespace(A + B2 @ F + L @ C2, np.hstack([-L, B2]), np.vstack([F, -C2]),
                   np.block([[np.zeros((nu, ny)), np.eye(nu)],
                             [np.eye(ny), np.zeros((ny, nu))]]), 0)
    Pn = nrm.plant_without_d22()
    rng = np.random.default_rng(seed)
    F11 = _freq(T11, w)
    for _ in range(3):
        Aq = rng.standard_normal((3, 3))
        Aq -= (np.max(np.linalg.eigvals(Aq).real) + 0.5) * np.eye(3)  # stable Q
        Qc = statespace(Aq, rng.standard_normal((3, ny)), rng.standard_normal((nu, 3)),
                        rng.standard_normal((nu, ny)), 0)
        CL = lft(Pn, lft(J, Qc, ny, nu), ny, nu)
        Fcl, Fq = frequency_response(CL, w), frequency_response(Qc, w)
        # 1e-9 relative to the size of the terms (the two sides are different
        # realisations of the same rational function; observed ~1e-13)
        for k in range(len(w)):
            affine = F11[k] + Fu[k] @ Fq[k] @ Fv[k]
            scale = 1 + np.abs(F11[k]).max() + np.abs(Fu[k] @ Fq[k] @ Fv[k]).max()
            assert np.abs(Fcl[k] - affine).max() <= 1e-9 * scale


# random regular plants with one block (nz = nu, nw = ny), where the bound is exact, and
# two- and four-block ones; (seed, n, nw, nu, nz, ny, d11, d22). The one-block seeds are
# chosen with γ_opt well away from 0 (a generic one-block plant whose P12 and P21 have
# only stable zeros has γ_opt = 0, which the bisection resolves only to ~1e-7 absolute).

HANKEL_RANDOM_CASES = RANDOM_CASES + [
    (2001, 5, 1, 1, 1, 1, True, False),
    (2002, 8, 2, 2, 2, 2, False, True),
    (2003, 6, 3, 1, 2, 2, True, True),
    (2004, 3, 1, 2, 2, 1, False, False),
    (2005, 6, 2, 1, 1, 2, True, True),
]


@pytest.mark.parametrize("case", HANKEL_RANDOM_CASES, ids=lambda c: f"seed{c[0]}_n{c[1]}")
def test_hankel_bound_sound_on_random_plants(case):
    seed, n, nw, nu, nz, ny, d11, d22 = case
    P = random_plant(seed, n, nw, nu, nz, ny, d11=d11, d22=d22)
    assert_regular(P, ny, nu)
    b = gamma_lower_bound(P, ny, nu)
    h = b["hankel"]
    assert math.isfinite(h) and h > 0 and b["hankel_reason"] == ""
    assert b["bound"] == max(h, b["parrott_frequency"], b["parrott_d"])
    # against γ_opt computed without the bound (a γ that passed the Riccati test, so an
    # upper bound on the true optimum): 1e-6 relative is rounding slack only
    d = hinfsyn_riccati(P, ny, nu, gtol=1e-8)
    g = d.gamma_opt
    assert h <= g * (1 + 1e-6)
    # and the theorem directly: just below the bound, no γ passes the Riccati test
    assert not riccati_feasible(P, ny, nu, h * (1 - 1e-6))[0]
    if nz == nu and nw == ny:
        # one-block: the bound is the optimum (observed agreement ~5e-9 at gtol 1e-8)
        assert h == pytest.approx(g, rel=1e-6)
    assert d.gamma >= h  # an actual stabilising controller's exact norm


def _hankel_problem(name):
    """Regular problems of problems/: the seed with W2 = 0.1, and the two S&P examples."""
    folder = PROBLEM_FILES[0].parent
    if name == "seed_W2=0.1":
        return load_problem(folder / "hydraulic_actuator.toml").with_params(
            {"W2.constant": 0.1})
    return load_problem(folder / f"{name}.toml")


@pytest.mark.parametrize("name", ["seed_W2=0.1", "sp_example_2_11_siso",
                                  "sp_example_3_8_mimo"])
def test_hankel_bound_sound_on_problem_files(name):
    problem = _hankel_problem(name)
    P, ny, nu = _problem_generalized_plant(problem)
    assert_regular(P, ny, nu)
    b = gamma_lower_bound(P, ny, nu)
    h = b["hankel"]
    assert math.isfinite(h) and h > 0
    g = _gamma_opt_without_hankel(P, ny, nu, gtol=1e-8)
    assert h <= g * (1 + 1e-6)
    assert b["bound"] <= g * (1 + 1e-6)
    assert not riccati_feasible(P, ny, nu, h * (1 - 1e-6))[0]
    if name == "seed_W2=0.1":
        assert g == pytest.approx(REF_SEED_W2[0.1], rel=REL_GAMMA)


def test_hankel_bound_discrete_plant():
    # judged on the bilinear continuous equivalent; one-block SISO, so exact
    P = ct.c2d(random_plant(1003, 17, 1, 1, 1, 1, d11=False, d22=True), 0.1)
    h = gamma_lower_bound(P, 1, 1)["hankel"]
    g = _gamma_opt_without_hankel(P, 1, 1, gtol=1e-8)
    assert h <= g * (1 + 1e-6)
    assert h == pytest.approx(g, rel=1e-6)


def test_hankel_bound_singular_seed_is_nan_and_bound_sound():
    b = gamma_lower_bound(seed_plant(None), 1, 1)
    assert math.isnan(b["hankel"]) and "singular" in b["hankel_reason"]
    assert math.isnan(b["parrott_d"])
    # known infimum of the singular seed (tests/test_lmi.py::test_singular_seed_infimum:
    # 0.65727394 by an independent regular formulation)
    assert 0 < b["bound"] <= 0.6572738
    assert b["bound"] == b["parrott_frequency"]


def test_hankel_bound_static_plant():
    P = statespace(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)),
                   [[0.5, 1.0], [0.3, 2.0]])
    b = gamma_lower_bound(P, 1, 1)
    assert b["hankel"] == 0.0  # a constant G has no antistable part


def test_hankel_bound_guards_give_nan_not_a_number(monkeypatch):
    """When a precondition of the bound fails it is nan (not available), never a value;
    the other bounds and the design are unaffected."""
    P = random_plant(1027, 2, 3, 2, 2, 1, d11=False, d22=True)  # open-loop unstable
    ref = gamma_lower_bound(P, 1, 2)
    with monkeypatch.context() as m:
        m.setattr(riccati_module, "INNER_TOL", -1.0)  # no residual passes
        b = gamma_lower_bound(P, 1, 2)
        assert math.isnan(b["hankel"]) and "residual" in b["hankel_reason"]
        assert b["bound"] == max(ref["parrott_frequency"], ref["parrott_d"])
    with monkeypatch.context() as m:
        # gains that do not stabilise (F = 0, L = 0 on a plant with an unstable A)
        nrm = _prepare(P, 1, 2)
        assert np.max(np.linalg.eigvals(nrm.A).real) > 0
        m.setattr(riccati_module, "_h2_solutions", lambda nrm: (
            np.zeros((nrm.n, nrm.n)), np.zeros((nrm.n, nrm.n)),
            np.zeros((nrm.m2, nrm.n)), np.zeros((nrm.n, nrm.p2))))
        b = gamma_lower_bound(P, 1, 2)
        assert math.isnan(b["hankel"]) and "not stable" in b["hankel_reason"]
    with monkeypatch.context() as m:
        m.setattr(riccati_module, "_h2_solutions", lambda nrm: None)
        b = gamma_lower_bound(P, 1, 2)
        assert math.isnan(b["hankel"]) and "failed" in b["hankel_reason"]


def _benchmark_scaling_plant(n: int):
    """The generalized plant of the benchmark's scaling family (benchmarks/run.py)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "run.py"
    spec = importlib.util.spec_from_file_location("lmi_gimc_benchmark_run", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build_problem({"random": n, "seed": n})[:3]


@pytest.mark.slycot
def test_psd_decision_with_vanishing_filter_solution():
    """Regression: on the benchmark's n = 12 plant Y∞ ≈ 0 and λ_min(Y∞) = −2.8e-14 at
    γ = 1.2; an absolute tolerance without the ‖H‖ factor rejected that γ while accepting
    smaller ones (non-monotone test), and the bisection then returned 1.2358 instead of
    0.76036. Reference: slycot SB10AD at γ0 = 10 (the ordering of the two is 1e-6)."""
    P, nmeas, ncon = _benchmark_scaling_plant(12)
    ref = sb10ad_gamma(P, nmeas, ncon, 10.0)
    d = hinfsyn_riccati(P, nmeas, ncon)
    assert d.gamma_opt == pytest.approx(ref, rel=1e-6)  # measured 0.760361873 vs ref
    # the test is monotone above γ_opt on this plant
    for g in (1.01 * ref, 1.1 * ref, 1.2, 1.5, 3.0):
        assert riccati_feasible(P, nmeas, ncon, g)[0], g
