"""Exact H∞ norm: closed forms, grid lower bounds, MIMO, discrete time, lightly damped poles."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from lmi_gimc import ImproperSystemError, frequency_response, hinf_norm
from lmi_gimc.norms import hinf_norm_below, largest_singular_values

# The issue asks for 1e-9 relative agreement with closed forms; the algorithm certifies
# ‖G‖ ∈ [value, value(1 + 2 tol)] with tol = 1e-10, and the polished peak is limited only by
# rounding of σ̄ evaluations (~1e-13 relative for these conditioning levels).
CLOSED_FORM_RTOL = 1e-9
SCALED_SEEDS = (0, 23, 49, 71, 104)  # 23..104: the earlier code was 1e-6..1e-5 low there


def second_order(zeta: float, wn: float = 1.0):
    return ct.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])


def resonant_peak(zeta: float) -> tuple[float, float]:
    """|G| peak of wn²/(s²+2ζwn s+wn²) with wn = 1: value and frequency (ζ < 1/√2)."""
    return 1.0 / (2 * zeta * math.sqrt(1 - zeta**2)), math.sqrt(1 - 2 * zeta**2)


@pytest.mark.parametrize("a,k", [(1.0, 1.0), (0.01, 3.0), (250.0, 1e4)])
def test_first_order_closed_form(a, k):
    # k/(s + a): peak k/a at ω = 0
    value, w = hinf_norm(ct.tf([k], [1.0, a]), return_frequency=True)
    assert value == pytest.approx(k / a, rel=CLOSED_FORM_RTOL)
    assert w == 0.0


def test_first_order_high_pass_peak_at_infinity():
    # s/(s + 1): sup is the high-frequency limit 1
    value, w = hinf_norm(ct.tf([1.0, 0.0], [1.0, 1.0]), return_frequency=True)
    assert value == pytest.approx(1.0, rel=CLOSED_FORM_RTOL)
    assert math.isinf(w)


@pytest.mark.parametrize("zeta", [0.5, 0.1, 1e-2, 1e-3, 1e-4])
def test_second_order_resonance_closed_form(zeta):
    peak, w_peak = resonant_peak(zeta)
    value, w = hinf_norm(second_order(zeta), return_frequency=True)
    assert value == pytest.approx(peak, rel=CLOSED_FORM_RTOL)
    # the peak is flat: frequency accuracy ~ sqrt(tol) relative
    assert w == pytest.approx(w_peak, rel=1e-6)


def test_second_order_overdamped_peak_at_dc():
    value = hinf_norm(second_order(2.0, wn=3.0))
    assert value == pytest.approx(1.0, rel=CLOSED_FORM_RTOL)


def test_pole_near_axis_scaled_frequency():
    # ζ = 1e-4 at ωn = 1e3: peak 1/(2ζ√(1−ζ²)) at ωn√(1−2ζ²)
    zeta, wn = 1e-4, 1e3
    peak, w_peak = resonant_peak(zeta)
    value, w = hinf_norm(second_order(zeta, wn), return_frequency=True)
    assert value == pytest.approx(peak, rel=CLOSED_FORM_RTOL)
    assert w == pytest.approx(wn * w_peak, rel=1e-6)


def test_two_resonances_picks_the_higher():
    G = second_order(0.05, 1.0) + 0.5 * second_order(0.01, 10.0)
    value, w = hinf_norm(G, return_frequency=True)
    grid = np.concatenate([np.linspace(0.9, 1.1, 20001), np.linspace(9.9, 10.1, 20001)])
    lower = np.abs(frequency_response(G, grid)[:, 0, 0]).max()
    assert lower <= value * (1 + 1e-12)
    assert value <= lower * (1 + 1e-6)
    assert w == pytest.approx(10.0, rel=1e-2)


def _grid_lower_bound(sys, n=20001):
    if ct.isdtime(sys, strict=True):
        dt = 1.0 if sys.dt is True else sys.dt
        w = np.linspace(0, math.pi / dt, n)
    else:
        p = np.abs(np.linalg.eigvals(sys.A))
        w = np.concatenate([[0.0], np.logspace(np.log10(p.min()) - 2, np.log10(p.max()) + 2, n)])
    G = frequency_response(sys, w)
    return np.linalg.svd(G, compute_uv=False)[:, 0].max()


@pytest.mark.parametrize("seed", range(12))
def test_never_below_grid_lower_bound_continuous(seed):
    np.random.seed(seed)  # control.rss draws from numpy's global generator
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 51))
    ny, nu = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    sys = ct.rss(n, ny, nu, strictly_proper=bool(seed % 2))
    value = hinf_norm(sys)
    lower = _grid_lower_bound(sys)
    # grid values are σ̄ at sampled points, so ≤ the norm; 1e-11 covers σ̄ rounding
    assert lower <= value * (1 + 1e-11)
    # and a 20001-point log grid gets close to the peak for these random systems
    assert value <= lower * 1.05


@pytest.mark.parametrize("seed", range(8))
def test_never_below_grid_lower_bound_discrete(seed):
    np.random.seed(seed)
    n = 1 + 6 * seed
    sys = ct.drss(n, 2, 2, dt=0.01)
    value, w = hinf_norm(sys, return_frequency=True)
    lower = _grid_lower_bound(sys)
    assert lower <= value * (1 + 1e-11)
    assert 0.0 <= w <= math.pi / 0.01 + 1e-9
    # the peak frequency attains the value
    at_peak = np.linalg.svd(frequency_response(sys, [w]), compute_uv=False)[0, 0]
    assert at_peak == pytest.approx(value, rel=1e-9)


def test_discrete_first_order_closed_form():
    # 1/(z − a) with 0 < a < 1: peak 1/(1 − a) at ω = 0; with a < 0 peak 1/(1 + |a|) … at π
    for a, peak, w_peak in [(0.9, 10.0, 0.0), (-0.5, 1 / 0.5, math.pi)]:
        value, w = hinf_norm(ct.tf([1.0], [1.0, -a], True), return_frequency=True)
        assert value == pytest.approx(peak, rel=CLOSED_FORM_RTOL)
        assert w == pytest.approx(w_peak, abs=1e-6)


def test_mimo_static_and_diagonal():
    # diag(1/(s+1), 3/(s+2)) → max(1, 1.5)
    G = ct.append(ct.ss(ct.tf([1], [1, 1])), ct.ss(ct.tf([3], [1, 2])))
    assert hinf_norm(G) == pytest.approx(1.5, rel=CLOSED_FORM_RTOL)
    D = np.array([[1.0, 2.0], [3.0, 4.0]])
    assert hinf_norm(ct.ss([], [], [], D)) == pytest.approx(np.linalg.norm(D, 2), rel=1e-14)


def test_mimo_agrees_with_rotated_copy():
    # unitary input/output rotations leave the norm unchanged
    np.random.seed(3)
    sys = ct.rss(8, 3, 3)
    U = np.linalg.qr(np.random.randn(3, 3))[0]
    V = np.linalg.qr(np.random.randn(3, 3))[0]
    rotated = ct.ss(sys.A, sys.B @ V, U @ sys.C, U @ sys.D @ V)
    assert hinf_norm(rotated) == pytest.approx(hinf_norm(sys), rel=1e-9)


def test_unstable_is_infinite():
    assert hinf_norm(ct.tf([1], [1, -1])) == math.inf
    value, w = hinf_norm(ct.tf([1], [1, 0, 1]), return_frequency=True)  # poles on the axis
    assert value == math.inf and math.isnan(w)
    assert hinf_norm(ct.tf([1], [1, -1.5], True)) == math.inf


def test_improper_raises():
    with pytest.raises(ImproperSystemError, match="improper"):
        hinf_norm(ct.tf([1, 0, 0], [1, 1]))


def test_bad_tolerance():
    with pytest.raises(ValueError):
        hinf_norm(ct.tf([1], [1, 1]), tol=0)


def test_doctest_value():
    assert hinf_norm(ct.tf([1], [1, 0.2, 1])) == pytest.approx(5.025189076296, rel=1e-11)


@pytest.mark.parametrize("eps", [1e-2, 1e-4, 1e-7])
def test_interior_peak_barely_above_feedthrough(eps):
    # G = 1 + eps·s/(s² + s + 1): |G| ≤ 1 + eps·|h| ≤ 1 + eps at ω = 1 (ζ = 1/2), while
    # ‖D‖ = 1 is the value at ω = ∞. The first test level (1 + 2 tol)·‖D‖ makes DᵀD − γ²I
    # nearly singular; the pencil formulation must still find the interior peak.
    G = 1 + eps * ct.tf([1.0, 0.0], [1.0, 1.0, 1.0])
    value, w = hinf_norm(G, return_frequency=True)
    assert value == pytest.approx(1 + eps, rel=CLOSED_FORM_RTOL)
    assert w == pytest.approx(1.0, rel=1e-3)


def test_stability_decision_agrees_with_is_stable():
    # A closed loop with poles from 1e-3 to 2e9 rad/s (a near-improper mixsyn controller on
    # Skogestad–Postlethwaite Ex. 2.11): balancing moves its slow eigenvalues, so hinf_norm
    # must decide stability on the realisation as given, like is_stable does.
    pytest.importorskip("slycot")
    from pathlib import Path

    import lmi_gimc as lg

    p = lg.load_problem(Path(__file__).resolve().parents[1] / "problems"
                        / "sp_example_2_11_siso.toml")
    P, ny, nu, _ = lg.problem_plant(p)
    K, _, _ = ct.mixsyn(p.plant, p.W1, p.W2, p.W3)
    CL = lg.lft(P, K, ny, nu)
    value = hinf_norm(CL)
    assert lg.is_stable(CL) == math.isfinite(value)
    if math.isfinite(value):
        # the optimum of this problem is 1.3659 (Riccati and slycot agree); the loop is a
        # suboptimal central controller just above it
        assert 1.3659 <= value < 1.5


@pytest.mark.parametrize("seed", range(5))
def test_schur_screening_agrees_with_exact_evaluation(seed):
    # The start of the iteration is screened through a complex Schur form; it must agree
    # with the batched LU evaluation (sigma_max) to well inside the 1e-6 band within which
    # the candidates are re-evaluated exactly (the largest difference seen, on a stiff
    # GIMC closed loop, is 4e-9 relative).
    from lmi_gimc.norms import _screen, sigma_max

    rng = np.random.default_rng(seed)
    n, p, m = 3 + 4 * seed, 1 + seed % 3, 1 + (seed + 1) % 3
    A = rng.standard_normal((n, n))
    A -= (max(np.linalg.eigvals(A).real) + 0.1) * np.eye(n)
    B, C, D = (rng.standard_normal(s) for s in ((n, m), (p, n), (p, m)))
    w = np.concatenate([[0.0], np.logspace(-3, 3, 200)])
    exact = sigma_max(A, B, C, D, w)
    assert np.max(np.abs(_screen(A, B, C, D, w) - exact) / exact) < 1e-10


def test_plateau_start_is_the_exact_maximum():
    # A GIMC closed loop (seed problem, W2 = 0.1) whose σ̄ is flat to 1e-9 over
    # ω ∈ [0, 0.01]: the screened maximum sits elsewhere on the plateau than the exact
    # one, and the norm must still be at least every exactly evaluated candidate
    # (a lower bound of the norm by definition) -- up to the accuracy of σ̄ evaluations on
    # this realisation (cond A = 2.6e7): 1.2e-10 against 40-digit arithmetic, and
    # 2.4e-10 between the balanced and the unbalanced realisation, so 1e-9.
    from lmi_gimc import hinfsyn, lft
    from lmi_gimc.gimc_design import problem_plant
    from lmi_gimc.norms import sigma_max
    from lmi_gimc.problem import load_problem

    pr = load_problem("problems/hydraulic_actuator.toml").with_params({"W2.constant": 0.1})
    P, nm, nc, _ = problem_plant(pr)
    CL = lft(P, hinfsyn(P, nm, nc, method="lmi").controller, nm, nc)
    A, B, C, D = (np.asarray(M, float) for M in (CL.A, CL.B, CL.C, CL.D))
    w = np.concatenate([[0.0], np.logspace(-8, -1, 400)])
    assert hinf_norm(CL) >= np.max(sigma_max(A, B, C, D, w)) * (1 - 1e-9)


@pytest.mark.parametrize("gamma,expected", [
    (0.5, 2.0),
    (0.105, math.sqrt((1.21 - 0.105**2) / (0.105**2 - 0.01))),  # γ close to ‖D‖ = 0.1
])
def test_crossing_frequencies_closed_form(gamma, expected):
    # G = 0.1 + 1/(s + 1): |G(jω)|² = (1.21 + 0.01ω²)/(1 + ω²) = γ² at
    # ω² = (1.21 − γ²)/(γ² − 0.01): the pencil's imaginary eigenvalues are exactly that ω
    from lmi_gimc.norms import _imaginary_eigs

    A, B, C, D = (np.array([[v]]) for v in (-1.0, 1.0, 1.0, 0.1))
    w = _imaginary_eigs(A, B, C, D, gamma)
    # (the pencil returns the crossing twice: its ±jω pair rounds apart at 1e-14)
    assert w.size >= 1 and np.allclose(w, expected, rtol=1e-10, atol=0)


@pytest.fixture(scope="module")
def seed_gimc():
    from lmi_gimc.gimc_design import design_gimc
    from lmi_gimc.problem import load_problem

    return design_gimc(load_problem("problems/hydraulic_actuator.toml"), method="lmi")


def test_tustin_preserves_the_norm_of_a_high_gain_q(seed_gimc):
    # The bilinear (Tustin) map preserves the H∞ norm exactly, an independent reference.
    # The seed's Q (gain ~1e5, poles to 1e4 rad/s) discretised at 0.01 s: after the
    # internal bilinear map ‖C‖ = 1e8, ‖B‖ = 1.8, and an unscaled pencil lost the
    # crossings (the norm came out 7.2e-4 low, 98655.3 against 98726.1). 1e-8: the
    # agreement of two certified values (tol 1e-10 each) on a realisation of cond 1.6e3,
    # with margin for the rounding of the discretisation.
    Q = seed_gimc.Q
    assert hinf_norm(ct.c2d(Q, 0.01, method="tustin")) == pytest.approx(hinf_norm(Q),
                                                                        rel=1e-8)


def test_ill_conditioned_loop_map_not_below_grid(seed_gimc):
    # T_ur of the seed's GIMC loop (13 states, cond A = 3e11): two resonances at ~20
    # rad/s; the crossing eigenvalues come out with real parts 4e-4·|λ| and a 1e-4
    # threshold missed them (the norm was 8.9e-4 below this grid). 1e-8: the accuracy
    # of σ̄ evaluations on this realisation (checked against 50-digit arithmetic: 6e-13
    # at the peak; the grid itself is evaluated on the unbalanced realisation).
    T = seed_gimc.loop.maps()["ur"]
    w = np.linspace(15.0, 25.0, 20001)
    grid = np.max(np.abs(frequency_response(T, w)[:, 0, 0]))
    assert hinf_norm(T) >= grid * (1 - 1e-8)


def test_non_normal_realisation_keeps_its_crossings():
    # cond A = 1.8e11 with a Hamiltonian 200× larger than A: the crossing eigenvalues at
    # γ ≈ 0.2512 must still be found (a Hamiltonian route returned 1e-5 low). Reference:
    # σ̄ at the peak frequency in 50-digit arithmetic, 0.251230814078074; the value is
    # attained to the accuracy of double-precision σ̄ on this realisation (1e-8).
    A = np.array([[-4945.9669843874535, 152533.6893856797, -3065.2700867640847,
                   -111452.01598162917],
                  [-160.59962514001228, 4952.976911438648, -98.47561193972152,
                   -3618.4355426581583],
                  [13.066093622562342, -403.3657872692261, 2.71335074469179,
                   289.02706890122937],
                  [-0.762, 23.595610884555274, 0.734394724441306, -16.937277795886256]])
    B = np.array([[-4518.4453625495935, 3912.6215237324495],
                  [-146.77115770590785, 127.1184192467507],
                  [11.780554966553423, -10.313303539380778], [-0.661, 0.612]])
    C = np.array([[1.777, -55.81966344075423, -12.79841520323607, 18.046243444048805]])
    value = hinf_norm(ct.ss(A, B, C, np.zeros((1, 2))))
    assert value == pytest.approx(0.251230814078074, rel=1e-8)


def _scaled_or_non_normal(rng, k):
    """Random stable systems of the families that broke the earlier crossing test: B and
    C scaled by up to 1e±4 independently, in continuous time (k % 3 == 0) and after a
    Tustin discretisation at 0.01 s (k % 3 == 1), and lightly damped modes (ζ down to
    1e-4) seen through a badly conditioned similarity (k % 3 == 2)."""
    n, p, m = (int(v) for v in rng.integers(1, [12, 3, 3], endpoint=True))
    if k % 3 < 2:
        A = rng.standard_normal((n, n))
        A -= (max(np.linalg.eigvals(A).real) + 0.3) * np.eye(n)
        B = rng.standard_normal((n, m)) * 10 ** rng.uniform(-4, 4)
        C = rng.standard_normal((p, n)) * 10 ** rng.uniform(-4, 4)
    else:
        Ad = np.zeros((n, n))
        i = 0
        while i < n:
            w, z = 10 ** rng.uniform(-2, 3), 10 ** rng.uniform(-4, -1)
            if i + 1 < n:
                Ad[i:i + 2, i:i + 2] = [[-z * w, w], [-w, -z * w]]
                i += 2
            else:
                Ad[i, i] = -w
                i += 1
        T = rng.standard_normal((n, n)) * 10 ** rng.uniform(0, 2, size=(1, n))
        A = T @ Ad @ np.linalg.inv(T)
        B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) * rng.choice([0.0, 0.1, 1.0])
    s = ct.ss(A, B, C, D)
    if k % 3 == 1:
        s = ct.c2d(s, 0.01, method="tustin")
    return s


@pytest.mark.parametrize("seed", SCALED_SEEDS)
def test_never_below_grid_badly_scaled_and_non_normal(seed):
    # Never below a 40001-point grid (1e-8: σ̄ rounding on realisations of cond ≤ 1e12).
    # The seeds include systems on which the earlier code (no rescaling of the pencil,
    # crossing threshold 1e-4) was 1e-6..1e-4 low.
    rng = np.random.default_rng(seed)
    checked = 0
    for k in range(6):
        s = _scaled_or_non_normal(rng, k)
        A = np.asarray(s.A)
        if np.linalg.cond(A) > 1e12:
            continue
        wmax = math.pi / s.dt if s.dt else 100 * max(np.abs(np.linalg.eigvals(A)))
        w = np.concatenate([[0.0], np.logspace(-4, np.log10(wmax * (1 - 1e-9)), 40001)])
        grid = np.max(np.linalg.svd(frequency_response(s, w), compute_uv=False)[:, 0])
        assert hinf_norm(s) >= grid * (1 - 1e-8)
        checked += 1
    assert checked >= 3


@pytest.mark.parametrize("seed", range(16))
def test_norm_below_agrees_with_the_exact_norm(seed):
    """``hinf_norm_below`` decides ``‖G‖∞ < γ`` as the exact norm does, 1e-6 either side
    of it (continuous and discrete, SISO and MIMO, with and without feedthrough), and
    what it reports as attained is never above the norm."""
    np.random.seed(seed)
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 21))
    ny, nu = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    sys = (ct.drss(n, ny, nu, dt=0.05) if seed % 3 == 0
           else ct.rss(n, ny, nu, strictly_proper=bool(seed % 2)))
    value = hinf_norm(sys)
    above, attained_above = hinf_norm_below(sys, value * (1 + 1e-6))
    below, attained_below = hinf_norm_below(sys, value * (1 - 1e-6))
    assert above and not below
    assert max(attained_above, attained_below) <= value * (1 + 1e-11)
    assert attained_below >= value * (1 - 1e-6)


def test_norm_below_of_an_unstable_system_is_false():
    holds, attained = hinf_norm_below(ct.tf([1], [1, -1]), 1e6)
    assert not holds and attained == math.inf


def test_norm_below_sees_a_peak_next_to_zero_on_an_ill_conditioned_loop():
    """The Riccati loops of population draw 100142 (3x3, ZOH, cond A = 2.8e17 after the
    bilinear map): the central controllers at these levels give loop norms just above
    them, peaking at ω = 4.2e-7 next to 0 in the bilinear coordinates, where the pencil
    at γ resolves no crossing. The bound test must not say "below" a value the loop
    attains. The reference is the loop's own z-domain response on a dense grid (it agrees
    with a 40-digit evaluation to 2e-11 there): on this loop hinf_norm itself is
    accurate only to ~3e-7 (cond(I − A) = 1.9e14), which is within its 1e-6 below."""
    import warnings

    import lmi_gimc as lg
    from lmi_gimc.population import draw_problem

    p = draw_problem(100142)
    for level in (0.79764, 0.797641):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati", gamma=level)
                K = d.controller
            except lg.VerificationError:
                continue  # its norm is above the level: nothing to decide here
        CL = lg.lft(p.plant, K, p.nmeas, p.ncon)
        grid = np.concatenate([[0.0], np.logspace(-9, np.log10(np.pi / CL.dt), 4000)])
        ref = max(np.linalg.norm(h, 2) for h in lg.frequency_response(CL, grid))
        norm = hinf_norm(CL)
        assert ref * (1 - 1e-9) <= norm <= ref * (1 + 1e-6)
        holds, attained = hinf_norm_below(CL, ref * (1 - 1e-7))
        assert not holds and attained >= ref * (1 - 1e-7)


@pytest.mark.parametrize("kind", ["random", "jordan", "discrete"])
def test_frequency_response_of_large_systems_against_python_control(kind):
    """Systems of 16+ states evaluated on the Schur form agree with python-control's own
    evaluation (its __call__) to 1e-10 relative: random (with feedthrough), a 40-state
    Laguerre-like chain (one repeated pole: a Jordan block, no eigenvector basis) and a
    discrete system."""
    import lmi_gimc as lg

    rng = np.random.default_rng(3)
    if kind == "jordan":
        n = 40
        A = -50 * np.eye(n) + np.diag(-100 * np.ones(n - 1), -1)
        B = np.zeros((n, 1))
        B[0] = 10.0
        sys = ct.ss(A, B, rng.standard_normal((2, n)), np.zeros((2, 1)))
    else:
        A = rng.standard_normal((35, 35))
        A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(35)
        sys = ct.ss(A, rng.standard_normal((35, 2)), rng.standard_normal((3, 35)),
                    rng.standard_normal((3, 2)))
        if kind == "discrete":
            sys = ct.c2d(sys, 0.01)
    w = np.logspace(-3, math.log10(300.0 if kind == "discrete" else 1e4), 200)
    got = lg.frequency_response(sys, w)
    pts = 1j * w if kind != "discrete" else np.exp(1j * w * 0.01)
    ref = np.array([np.atleast_2d(sys(p)) for p in pts]).reshape(got.shape)
    scale = np.abs(ref).max(axis=(1, 2))[:, None, None]
    assert np.max(np.abs(got - ref) / scale) <= 1e-10


@pytest.mark.parametrize("seed", range(4))
def test_largest_singular_values_match_the_svd(seed):
    # The closed form for stacks with two rows or two columns adds nonnegative terms
    # only, so it holds to a few ulps of the SVD's σ̄ over 300 decades of scale, on
    # rank-one stacks and on columns 1e9 apart; other shapes go through the SVD itself.
    rng = np.random.default_rng(seed)
    worst = 0.0
    for trial in range(300):
        p, m = [(2, int(rng.integers(2, 7))), (int(rng.integers(2, 7)), 2),
                (int(rng.integers(3, 6)), 3), (1, int(rng.integers(1, 5)))][trial % 4]
        G = rng.standard_normal((6, p, m)) + 1j * rng.standard_normal((6, p, m))
        if trial % 3 == 0:
            G = rng.standard_normal((6, p, 1)) @ rng.standard_normal((6, 1, m)) + 0j
        if trial % 5 == 0:
            G[:, :, 0] *= 1e-9
        G *= 10.0 ** rng.uniform(-150, 150)
        exact = np.linalg.svd(G, compute_uv=False)[:, 0]
        worst = max(worst, float(np.max(np.abs(largest_singular_values(G) - exact)
                                        / exact)))
    assert worst < 4e-15
    assert np.array_equal(largest_singular_values(np.zeros((3, 4, 2))), np.zeros(3))
