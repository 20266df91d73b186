"""Multiobjective synthesis (state-space SGC LMIs): specifications, validation, exact
verification, and cross-checks against independent computations.

References used here:

* Scherer, Gahinet & Chilali, "Multiobjective output-feedback control via LMI
  optimization", IEEE TAC 42(7), 1997, Example 7 (plant data as in python-control's
  ``examples/scherer_etal_ex7_H2_h2syn.py`` and ``..._Hinf_hinfsyn.py``). Its H2-optimal
  value 7.748350599360575 is quoted there as "the same as reported in [1]".
* The library's own Riccati (Glover–Doyle, pure scipy) and LMI (elimination) γ_opt.
* slycot's SB10HD through ``control.h2syn`` for H2 optima (tests marked ``slycot``).
"""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest
import scipy.integrate as sint
import scipy.linalg as sla
from conftest import seed_plant

import lmi_gimc as lg
from lmi_gimc.population import draw_population, draw_problem
from lmi_gimc.synthesis.multiobjective import h2_norm

# --------------------------------------------------------------------------------------
# plants
# --------------------------------------------------------------------------------------
_A7 = np.array([[0.0, 10.0, 2.0], [-1.0, 1.0, 0.0], [0.0, 2.0, -5.0]])
_B17 = np.array([[1.0], [0.0], [1.0]])
_B27 = np.array([[0.0], [1.0], [0.0]])
_C27 = np.array([[0.0, 1.0, 0.0]])
_D217 = np.array([[2.0]])
#: z∞ = [x1; u] (rows 0, 1) and z2 = [x2; x3; u] (rows 2, 3, 4)
_C17 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0],
                 [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
_D127 = np.array([[0.0], [1.0], [0.0], [0.0], [1.0]])
Z_INF, Z_2 = [0, 1], [2, 3, 4]
#: SGC 1997 Example 7, H2-optimal ‖T_{z2 w}‖₂ (python-control's example quotes it from the paper)
SGC_EX7_H2_OPT = 7.748350599360575


def _ex7(rows=None, dt=0):
    """SGC Example 7 plant; ``rows`` selects performance outputs (default all five)."""
    rows = list(range(5)) if rows is None else list(rows)
    C1, D12 = _C17[rows], _D127[rows]
    D = np.block([[np.zeros((len(rows), 1)), D12], [_D217, np.zeros((1, 1))]])
    P = ct.ss(_A7, np.hstack([_B17, _B27]), np.vstack([C1, _C27]), D)
    return ct.c2d(P, dt) if dt else P


def _random_h2_plant(seed: int):
    """Regular H2 plant (D11 = 0, D12 = [0; I], D21 = [0, I]), possibly unstable."""
    rng = np.random.default_rng([seed, 18])
    n, nu, ny = int(rng.integers(2, 6)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(-1.0, 0.5)) * np.eye(n)
    B1 = np.hstack([0.5 * rng.standard_normal((n, n)), np.zeros((n, ny))])
    C1 = np.vstack([0.5 * rng.standard_normal((n, n)), np.zeros((nu, n))])
    D12 = np.vstack([np.zeros((n, nu)), np.eye(nu)])
    D21 = np.hstack([np.zeros((ny, n)), np.eye(ny)])
    D = np.block([[np.zeros((n + nu, n + ny)), D12], [D21, np.zeros((ny, nu))]])
    P = ct.ss(A, np.hstack([B1, rng.standard_normal((n, nu))]),
              np.vstack([C1, rng.standard_normal((ny, n))]), D)
    return P, ny, nu


def _assert_verified(d):
    assert d.verified and d.stable
    for c in d.channels:
        assert c.norm <= c.bound * (1 + 1e-6), c
    if d.region is not None:
        assert d.region.satisfied and d.region.max_violation <= 1e-6 * max(
            1.0, float(np.max(np.abs(d.region.poles))))


# --------------------------------------------------------------------------------------
# specifications and validation
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("make, match", [
    (lambda: lg.Hinf(w=[]), "empty channel"),
    (lambda: lg.H2(z=[]), "empty channel"),
    (lambda: lg.Hinf(w=[-1]), "integers >= 0"),
    (lambda: lg.Hinf(z=[0.5]), "integers >= 0"),
    (lambda: lg.Hinf(z=[1, 1]), "repeated"),
    (lambda: lg.Hinf(bound=-1.0), "positive"),
    (lambda: lg.H2(bound=0.0), "positive"),
    (lambda: lg.Hinf(bound=math.inf), "positive and finite"),
    (lambda: lg.Hinf(bound="x"), "number"),
    (lambda: lg.Region(), "at least one"),
    (lambda: lg.Region(alpha=-1.0), "alpha"),
    (lambda: lg.Region(radius=0.0), "radius"),
    (lambda: lg.Region(damping=1.0), "damping"),
    (lambda: lg.Region(alpha=1.0, center=-2.0), "center"),
])
def test_specification_errors(make, match):
    with pytest.raises(lg.OptionError, match=match):
        make()


def test_specifications_are_values():
    spec = lg.Hinf(w=0, z=(0, 1), bound=2)
    assert spec.w == (0,) and spec.z == (0, 1) and spec.bound == 2.0
    assert spec.label == "Hinf(w=[0], z=[0, 1])" and lg.H2().label == "H2(w=all, z=all)"
    assert spec == lg.Hinf(w=[0], z=[0, 1], bound=2.0) and hash(spec)
    assert lg.Region(alpha=0.5, radius=100, damping=0.3).describe(0) == \
        "Re s <= -0.5, |s| <= 100, damping >= 0.3"
    assert lg.Region(alpha=1.0).describe(0.1) == f"|z| <= {math.exp(-0.1):.6g}"


@pytest.mark.parametrize("kwargs, match", [
    (dict(minimize=lg.Hinf(z=[5])), r"minimize: Hinf\(w=all, z=\[5\]\): z index 5 out of range"),
    (dict(minimize=lg.Hinf(), constraints=[lg.Hinf(w=[1], bound=1)]),
     r"constraints\[0\].*w index 1 out of range"),
    (dict(minimize=lg.Hinf(bound=1.0)), "takes no bound"),
    (dict(minimize=lg.Hinf(), constraints=[lg.H2(z=Z_2)]), "needs a bound"),
    (dict(minimize="Hinf"), "minimize: expected"),
    (dict(minimize=lg.Hinf(), constraints=[3]), r"constraints\[0\]: expected"),
    (dict(minimize=lg.Hinf(), method="youla"), "method"),
    (dict(minimize=lg.Hinf(), solver="NOPE"), "not an installed cvxpy SDP solver"),
    (dict(minimize=lg.Hinf(), backoff=0.0), "backoff"),
    (dict(minimize=lg.Hinf(), region=(1, 2)), "region: expected"),
    (dict(minimize=lg.Hinf(), formulation="feedforward"), "feedforward"),
    (dict(minimize=lg.Hinf(), solver_options={"no_such_setting": 1}), "solver_options"),
])
def test_argument_errors(kwargs, match):
    with pytest.raises(lg.OptionError, match=match):
        lg.multiobjective(_ex7(), 1, 1, **kwargs)


def test_h2_channel_with_feedthrough_is_refused():
    P = _ex7()
    D = np.array(P.D)
    D[0, 0] = 0.5  # D11 of the z∞ rows
    P = ct.ss(P.A, P.B, P.C, D)
    with pytest.raises(lg.OptionError, match="zero feedthrough in closed loop"):
        lg.multiobjective(P, 1, 1, minimize=lg.H2(z=[0]))
    # a discrete H2 norm is finite with feedthrough: no error for a sampled plant
    Pd = ct.c2d(P, 0.05)
    d = lg.multiobjective(Pd, 1, 1, minimize=lg.H2(z=[0, 2]))
    _assert_verified(d)


def test_discrete_regions_checked_against_the_time_base():
    Pd = _ex7(dt=0.05)
    with pytest.raises(lg.OptionError, match="damping has no LMI region in discrete time"):
        lg.multiobjective(Pd, 1, 1, minimize=lg.Hinf(), region=lg.Region(damping=0.5))
    with pytest.raises(lg.OptionError, match="not inside the unit circle"):
        lg.multiobjective(Pd, 1, 1, minimize=lg.Hinf(),
                          region=lg.Region(radius=0.6, center=0.5))


# --------------------------------------------------------------------------------------
# the H2 norm by Gramians, against independent computations
# --------------------------------------------------------------------------------------
def test_h2_norm_first_order_closed_forms():
    a, b, c = 3.0, 2.0, 0.5
    assert h2_norm(ct.ss([[-a]], [[b]], [[c]], [[0.0]])) == pytest.approx(
        abs(b * c) / math.sqrt(2 * a), rel=1e-12)
    p, d = 0.8, 0.3  # h_0 = d, h_k = c p^(k-1) b
    assert h2_norm(ct.ss([[p]], [[b]], [[c]], [[d]], 0.1)) == pytest.approx(
        math.sqrt(d**2 + (b * c) ** 2 / (1 - p**2)), rel=1e-12)
    assert h2_norm(ct.ss([[-a]], [[b]], [[c]], [[1e-3]])) == math.inf
    assert h2_norm(ct.ss([[a]], [[b]], [[c]], [[0.0]])) == math.inf


def test_h2_norm_against_impulse_sum_and_frequency_integral():
    rng = np.random.default_rng(7)
    for _ in range(3):
        # a seeded random stable system (ct.rss draws from numpy's global state), poles
        # at least 0.5 left of the axis so that the Markov sum below converges
        A = rng.standard_normal((5, 5))
        A -= (np.max(np.linalg.eigvals(A).real) + 0.5 + rng.random()) * np.eye(5)
        G = ct.ss(A, rng.standard_normal((5, 3)), rng.standard_normal((2, 5)),
                  rng.standard_normal((2, 3)))
        Gd = ct.c2d(G, 0.2)
        A, B, C, D = (np.asarray(M) for M in (Gd.A, Gd.B, Gd.C, Gd.D))
        total, X = float(np.sum(D**2)), B.copy()
        for _ in range(20000):  # Markov parameters C A^k B
            total += float(np.sum((C @ X) ** 2))
            X = A @ X
        assert h2_norm(Gd) == pytest.approx(math.sqrt(total), rel=1e-10)
        Gc = ct.ss(G.A, G.B, G.C, np.zeros_like(G.D))

        def integrand(theta, Gc=Gc):
            w = math.tan(theta)
            H = lg.frequency_response(Gc, [w])[0]
            return float(np.sum(np.abs(H) ** 2)) / math.cos(theta) ** 2

        val, _ = sint.quad(integrand, 0.0, math.pi / 2, limit=500, epsabs=0, epsrel=1e-11)
        assert h2_norm(Gc) == pytest.approx(math.sqrt(val / math.pi), rel=1e-8)


# --------------------------------------------------------------------------------------
# single objectives are exact: against Riccati, slycot and the published value
# --------------------------------------------------------------------------------------
def test_sgc_example7_h2_optimum_is_the_published_one():
    d = lg.multiobjective(_ex7(), 1, 1, minimize=lg.H2(z=Z_2))
    assert d.optimum == pytest.approx(SGC_EX7_H2_OPT, rel=1e-5)
    assert abs(d.optimum - SGC_EX7_H2_OPT) <= d.optimum_accuracy + 1e-8 * SGC_EX7_H2_OPT
    # an H2 objective's bound is on ν² (the level of the program)
    assert d.info["dual_bound"]["lower"] <= SGC_EX7_H2_OPT**2 * (1 + 1e-9)
    _assert_verified(d)
    # any stabilising controller's exact norm is above the optimum
    assert d.value >= SGC_EX7_H2_OPT * (1 - 1e-9)
    assert d.design is None and d.objective.peak_frequency is None
    assert d.info["conservative"] is False


@pytest.mark.slycot
def test_sgc_example7_h2_against_h2syn():
    P2 = _ex7(Z_2)
    K = ct.h2syn(P2, 1, 1)
    ref = h2_norm(lg.lft(P2, K))
    d = lg.multiobjective(_ex7(), 1, 1, minimize=lg.H2(z=Z_2))
    assert d.optimum == pytest.approx(ref, rel=1e-5)


def test_sgc_example7_hinf_against_riccati_and_design_object():
    ref = lg.hinfsyn(_ex7(Z_INF), 1, 1, method="riccati").gamma_opt
    d = lg.multiobjective(_ex7(), 1, 1, minimize=lg.Hinf(z=Z_INF))
    assert d.optimum == pytest.approx(ref, rel=1e-4)
    _assert_verified(d)
    assert d.value >= ref * (1 - 1e-6)  # no controller beats the optimum
    # the duals' certified bound lies below the optimum and within the stated accuracy
    lower = d.info["dual_bound"]["lower"]
    assert ref * (1 - 1e-4) <= lower <= ref * (1 + 1e-9)
    assert d.optimum - lower <= d.optimum_accuracy
    des = d.design
    assert isinstance(des, lg.Design) and des.method == "multiobjective-lmi"
    assert des.verified and des.gamma == pytest.approx(d.value, rel=1e-12)
    assert des.plant.noutputs == len(Z_INF) + 1 and des.gamma_target == d.target
    json.dumps(d.summary())
    json.dumps(des.summary())


@pytest.mark.slycot
@pytest.mark.parametrize("seed", range(6))
def test_h2_optimum_against_h2syn_on_random_plants(seed):
    P, ny, nu = _random_h2_plant(seed)
    ref = h2_norm(lg.lft(P, ct.h2syn(P, ny, nu)))
    d = lg.multiobjective(P, ny, nu, minimize=lg.H2())
    assert d.optimum == pytest.approx(ref, rel=1e-5)
    _assert_verified(d)


def _population_references(count: int, seed: int):
    """Continuous regular draws (≤ 8 states) whose Riccati and LMI γ_opt agree to 1e-6."""
    out = []
    for p in draw_population(count, seed):
        if p.features["time"] != "ct" or not p.regular or p.plant.nstates > 8:
            continue
        ric = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati").gamma_opt
        lmi = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi").gamma_opt
        if abs(ric - lmi) <= 1e-6 * ric:
            out.append((p, ric))
    return out


#: known defect (docs/multiobjective.md): on this draw the SGC passes plateau 2e-3 above
#: the optimum (1.37228 against 1.369559); the dual bound's accuracy covers it, but the
#: optimum is not within 1e-3. The test fails when this changes, so the list stays true.
SGC_PLATEAU = {"s100005-1x1-unstable-W2const-W3highpass-ct"}


def test_single_hinf_objective_equals_gamma_opt_on_a_population():
    refs = _population_references(20, 1)
    assert len(refs) >= 5
    far, bounded = set(), 0
    for p, ric in refs:
        d = lg.multiobjective(p.plant, p.nmeas, p.ncon, minimize=lg.Hinf())
        _assert_verified(d)
        assert d.value >= ric * (1 - 1e-6), p.name
        # the stated accuracy covers the true error on every draw
        assert abs(d.optimum - ric) <= d.optimum_accuracy + 1e-8 * ric, p.name
        # the duals' bound, where the moved duals stay in their cones, is sound
        lower = d.info["dual_bound"]["lower"]
        if lower is not None:
            assert lower <= ric * (1 + 1e-8), p.name
            bounded += 1
        if d.optimum != pytest.approx(ric, rel=1e-3):
            far.add(p.name)
    assert far == SGC_PLATEAU
    # found on 12 of 12 draws (11 of 12 with python-control's slycot-free realisations)
    assert bounded >= 0.8 * len(refs)


def test_discrete_hinf_against_riccati_and_discrete_regions():
    Pd = _ex7(Z_INF, dt=0.05)
    ref = lg.hinfsyn(Pd, 1, 1, method="riccati").gamma_opt
    d = lg.multiobjective(Pd, 1, 1, minimize=lg.Hinf())
    assert d.optimum == pytest.approx(ref, rel=1e-4)
    _assert_verified(d)
    for region, radius in ((lg.Region(radius=0.95), 0.95),
                           (lg.Region(alpha=1.0), math.exp(-0.05))):
        dr = lg.multiobjective(Pd, 1, 1, minimize=lg.Hinf(), region=region)
        _assert_verified(dr)
        assert np.max(np.abs(dr.region.poles)) <= radius * (1 + 1e-6)
        assert dr.optimum >= d.optimum - d.optimum_accuracy - dr.optimum_accuracy


def test_plant_with_d22():
    p = next(p for p in draw_population(40, 4)
             if p.features["biproper"] and p.features["time"] == "ct" and p.regular
             and p.plant.nstates <= 6)
    assert np.any(np.asarray(p.plant.D)[-p.nmeas:, -p.ncon:])
    ref = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati").gamma_opt
    d = lg.multiobjective(p.plant, p.nmeas, p.ncon, minimize=lg.Hinf())
    assert d.optimum == pytest.approx(ref, rel=1e-4)
    _assert_verified(d)


# --------------------------------------------------------------------------------------
# multiobjective problems: invariants and the published example's trade-off
# --------------------------------------------------------------------------------------
def test_sgc_example7_mixed_tradeoff():
    """min ‖T_{z2 w}‖₂ s.t. ‖T_{z∞ w}‖∞ ≤ b (SGC 1997, Example 7 plant).

    Independent facts checked: no bound lowers the H2 optimum of the unconstrained
    problem; a looser bound never raises the optimum; every delivered controller meets
    its bound exactly; a very loose bound recovers the H2 optimum (the common Lyapunov
    matrix's cost vanishes as b → ∞).
    """
    P = _ex7()
    previous = math.inf
    for bound in (30.0, 50.0, 100.0, 1e3):
        d = lg.multiobjective(P, 1, 1, minimize=lg.H2(z=Z_2),
                              constraints=[lg.Hinf(z=Z_INF, bound=bound)])
        _assert_verified(d)
        assert d.info["conservative"] is True
        assert d.optimum >= SGC_EX7_H2_OPT * (1 - 1e-6)
        assert d.optimum <= previous + d.optimum_accuracy
        assert d.constraints[0].norm <= bound * (1 + 1e-6)
        previous = d.optimum
    assert previous == pytest.approx(SGC_EX7_H2_OPT, rel=1e-3)


def test_sgc_example7_pole_regions():
    P = _ex7()
    free = lg.multiobjective(P, 1, 1, minimize=lg.H2(z=Z_2))
    for region in (lg.Region(alpha=1.0), lg.Region(alpha=1.0, radius=50.0, damping=0.5),
                   lg.Region(radius=20.0)):
        d = lg.multiobjective(P, 1, 1, minimize=lg.H2(z=Z_2), region=region)
        _assert_verified(d)
        lam = d.region.poles
        assert lam.size == P.nstates * 2
        if region.alpha is not None:
            assert np.max(lam.real) <= -region.alpha * (1 - 1e-6)
        if region.damping is not None:
            zeta = -lam.real / np.abs(lam)
            assert np.min(zeta) >= region.damping * (1 - 1e-6)
        assert d.optimum >= free.optimum - free.optimum_accuracy - d.optimum_accuracy


def test_infeasible_constraint():
    gamma = lg.hinfsyn(_ex7(Z_INF), 1, 1, method="riccati").gamma_opt
    with pytest.raises(lg.SolverError):  # InfeasibleError, or the solver's failure on it
        lg.multiobjective(_ex7(), 1, 1, minimize=lg.H2(z=Z_2),
                          constraints=[lg.Hinf(z=Z_INF, bound=0.5 * gamma)])


def test_invariants_on_a_population():
    """Mixed problems on random mixed-sensitivity plants: minimise ‖W1 S‖∞ subject to a
    bound on the other channels, tight (1.05·γ_opt of the whole loop) or loose (2·γ_opt),
    with and without a pole region. Checked: constraints hold for the exact norms of the
    delivered controller (1e-6 relative), poles are in the region, a tighter bound or an
    added region never lowers the optimum (within the stated accuracies), and the tight
    problem's optimum is at most 1.05·γ_opt (the whole-loop design is feasible for it)."""
    checked = 0
    for p in draw_population(12, 2):
        P = p.plant
        nz = P.noutputs - p.nmeas
        if p.features["time"] != "ct" or P.nstates > 7 or nz < 2 or not p.regular:
            continue
        whole = lg.multiobjective(P, p.nmeas, p.ncon, minimize=lg.Hinf())
        g, rest = whole.optimum, list(range(1, nz))
        runs = {}
        radius = 5 * float(np.max(np.abs(np.linalg.eigvals(np.asarray(whole.closed_loop.A)))))
        for key, bound, region in (("loose", 2 * g, None), ("tight", 1.05 * g, None),
                                   ("region", 1.05 * g, lg.Region(radius=radius,
                                                                  damping=0.1))):
            d = lg.multiobjective(P, p.nmeas, p.ncon, minimize=lg.Hinf(z=[0]),
                                  constraints=[lg.Hinf(z=rest, bound=bound)], region=region)
            _assert_verified(d)
            runs[key] = d
        lo, ti, re_ = runs["loose"], runs["tight"], runs["region"]
        assert ti.optimum >= lo.optimum - lo.optimum_accuracy - ti.optimum_accuracy, p.name
        assert re_.optimum >= ti.optimum - ti.optimum_accuracy - re_.optimum_accuracy, p.name
        assert ti.optimum <= 1.05 * g + ti.optimum_accuracy + whole.optimum_accuracy, p.name
        checked += 1
    assert checked >= 3


# --------------------------------------------------------------------------------------
# the seed GIMC plant: the cost of a pole disk
# --------------------------------------------------------------------------------------
def test_seed_gimc_pole_disk():
    P = seed_plant(0.1)
    free = lg.multiobjective(P, 1, 1, minimize=lg.Hinf())
    ref = lg.hinfsyn(P, 1, 1, method="lmi").gamma_opt
    assert free.optimum == pytest.approx(ref, rel=1e-5)
    assert free.info["formulation"] == "feedforward"
    disk = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(), region=lg.Region(radius=1e3))
    _assert_verified(disk)
    q_poles = np.linalg.eigvals(np.asarray(disk.controller.A))  # Q = -K
    assert np.max(np.abs(q_poles)) <= 1e3 * (1 + 1e-6)
    assert disk.optimum >= free.optimum - free.optimum_accuracy - disk.optimum_accuracy
    K = disk.design.controller
    assert np.allclose(sla.eigvals(np.asarray(K.A)), q_poles)


# --------------------------------------------------------------------------------------
# H2 channels on the Youla (KYP) route
# --------------------------------------------------------------------------------------
def _h2_gimc_plant():
    """A GIMC Q-design plant whose objective has no feedthrough (strictly proper W1), so
    its H2 norm is finite: ``[W1 (1 − G_N Q); 0.1 Q]`` with the seed's G_N."""
    G = ct.tf([9000.0], [1.0, 30.0, 700.0, 1000.0])
    return lg.gimc_plant(G, None, ct.tf([10.0], [1.0, 0.1]), 0.1, None)


def test_youla_route_h2_objective_approaches_the_h2_optimum():
    """H2 over a Laguerre basis is exact over the basis: never below the H2 optimum over
    all controllers (h2syn, exact Gramian norm), and within 1e-4 of it with 21 functions
    (measured 1.4e-5; 8e-4 with 13)."""
    P = _h2_gimc_plant()
    h2 = lg.h2syn(P, 1, 1)
    best = lg.h2_norm(lg.lft(P, h2.controller, 1, 1))
    previous = math.inf
    for order in (6, 12, 20):
        d = lg.multiobjective(P, 1, 1, minimize=lg.H2(), method="youla",
                              basis=lg.Laguerre(10.0, order))
        assert d.verified and d.stable
        norm = d.objective.norm
        assert norm >= best * (1 - 1e-9)
        assert norm <= previous * (1 + 1e-9)  # nested bases: never worse
        previous = norm
        # the 0.1 Q row has feedthrough 0.1 Q(∞): the design makes Q strictly proper
        assert abs(float(np.asarray(d.controller.D).item())) < 1e-9
    assert previous <= best * (1 + 1e-4)


def test_youla_route_h2_constraint_and_feedthrough():
    """An H2 bound as a constraint of an H∞ objective is met by the exact norm; an H2
    channel with feedthrough that no controller removes (W1(∞) ≠ 0 on 1 − G_N Q) is
    refused by name."""
    P = _h2_gimc_plant()
    free = lg.multiobjective(P, 1, 1, minimize=lg.H2(), method="youla",
                             basis=lg.Laguerre(10.0, 12))
    bound = 1.05 * free.objective.norm
    d = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(), constraints=[lg.H2(bound=bound)],
                          method="youla", basis=lg.Laguerre(10.0, 12))
    assert d.verified
    (c,) = d.constraints
    assert c.norm <= bound * (1 + 1e-6) and c.satisfied
    unconstrained = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(), method="youla",
                                      basis=lg.Laguerre(10.0, 12))
    assert d.objective.norm >= unconstrained.objective.norm * (1 - 1e-6)
    seed = lg.gimc_plant(ct.tf([9000.0], [1.0, 30.0, 700.0, 1000.0]), None,
                         ct.tf([0.1111, 6.667, 100.0], [1.0, 2.0, 1.0]), 0.1, None)
    with pytest.raises(lg.OptionError, match="D11 of the channel is nonzero"):
        lg.multiobjective(seed, 1, 1, minimize=lg.H2(z=[0]), method="youla",
                          basis=lg.Laguerre(10.0, 6))


def test_youla_route_h2_objective_with_an_active_hinf_bound():
    """An H2 objective pressed against an H∞ bound: the LMIs hold to the solver's
    tolerance only, so the route re-solves with the bound tightened by the exact norm's
    miss; every delivered design meets its bound to 1e-6 (measured misses before: up to
    6e-4)."""
    P = _h2_gimc_plant()
    basis = lg.Laguerre(10.0, 12)
    free = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(), constraints=[lg.H2(bound=1e3)],
                             method="youla", basis=basis).optimum
    for factor in (1.001, 1.05, 1.1):
        d = lg.multiobjective(P, 1, 1, minimize=lg.H2(),
                              constraints=[lg.Hinf(bound=factor * free)], method="youla",
                              basis=basis)
        assert d.verified
        (c,) = d.constraints
        assert c.norm <= factor * free * (1 + 1e-6)


# --------------------------------------------------------------------------------------
# controller-independent gains of a channel (lg.channel_fixed_gain)
# --------------------------------------------------------------------------------------


def _at(sys, point: str, rows) -> float:
    """σ_max of ``sys[rows, :]`` at a boundary point, from its realisation."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if point == "s = inf":
        return float(np.linalg.norm(D[rows], 2))
    s0 = {"s = 0": 0.0, "z = 1": 1.0, "z = -1": -1.0}[point]
    H = C[rows] @ np.linalg.solve(s0 * np.eye(A.shape[0]) - A, B) + D[rows]
    return float(np.linalg.norm(H, 2))


def test_fixed_gains_hold_for_delivered_controllers_and_survive_tustin():
    """On a population: where a channel has a controller-independent gain, the Riccati
    controller's closed loop has exactly that gain there (1e-8), γ_opt is not below it,
    and the Tustin discretisation has the same gain at z = -1 (s = ∞ maps there)."""
    checked = tustin = 0
    for p in draw_population(16, 3):
        P = p.plant
        if p.features["time"] != "ct" or not p.regular:
            continue
        nz = P.noutputs - p.nmeas
        d = lg.hinfsyn(P, p.nmeas, p.ncon, method="riccati")
        CL = lg.lft(P, d.controller, p.nmeas, p.ncon)
        Pd = ct.c2d(P, 0.01, "tustin")
        for i in range(nz):
            fg = lg.channel_fixed_gain(P, p.nmeas, p.ncon, lg.Hinf(z=[i]))
            if fg is None:
                continue
            assert _at(CL, fg.point, [i]) == pytest.approx(fg.gain, rel=1e-8, abs=1e-12)
            assert d.gamma_opt >= fg.gain * (1 - 1e-9), p.name
            checked += 1
            if fg.point == "s = inf":
                fd = lg.channel_fixed_gain(Pd, p.nmeas, p.ncon, lg.Hinf(z=[i]))
                assert fd is not None and fd.point == "z = -1", p.name
                assert fd.gain == pytest.approx(fg.gain, rel=1e-8)
                tustin += 1
    assert checked >= 8 and tustin >= 8


def test_constraint_below_its_fixed_gain_is_infeasible_for_both_routes():
    """``S(∞) = 1`` for every controller of a strictly proper plant: ‖W1 S‖∞ ≥ |W1(∞)|.
    A bound below that is refused before any solve, by both routes; at the gain itself
    the SGC route refuses (its strict LMIs cannot meet it) and names the cause."""
    P = lg.mixed_sensitivity_plant(ct.tf([1.0], [1.0, 2.0, 1.0]),
                                   ct.tf([0.5, 1.0], [1.0, 1e-3]), ct.tf([0.1], [1.0]), None)
    fg = lg.channel_fixed_gain(P, 1, 1, lg.Hinf(z=[0]))
    assert fg.point == "s = inf" and fg.gain == pytest.approx(0.5, rel=1e-12)
    for method in ("lmi", "youla"):
        with pytest.raises(lg.InfeasibleError, match=r"constraints\[0\].*gain 0\.5 at s = inf"):
            lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[1]), method=method,
                              constraints=[lg.Hinf(z=[0], bound=0.45)])
    with pytest.raises(lg.AssumptionError, match="only be met with equality"):
        lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[1]), method="lmi",
                          constraints=[lg.Hinf(z=[0], bound=0.5)])


def test_feedforward_failure_falls_back_to_the_full_lmis_when_forced(monkeypatch):
    """The reduced LMIs made to fail (a solver failure injected into the SGC route on
    the feedforward form only): the design solves the full ones, verifies, and says why;
    an infeasible reduced program is final (its LMIs are necessary for the full ones)."""
    from lmi_gimc.synthesis.multiobjective import design as mo

    real, calls = mo._sgc, []

    def flaky(st, **kw):
        calls.append(st.form)
        if st.form == "feedforward":
            raise lg.VerificationError("forced", status="not_verified")
        return real(st, **kw)

    monkeypatch.setattr(mo, "_sgc", flaky)
    P = lg.mixed_sensitivity_plant(ct.tf([1.0], [1.0, 2.0, 1.0]),
                                   ct.tf([0.5, 1.0], [1.0, 1e-3]), ct.tf([0.1], [1.0]), None)
    d = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[1]),
                          constraints=[lg.Hinf(z=[0], bound=2.0)])
    _assert_verified(d)
    assert calls == ["feedforward", "full"] and d.info["formulation"] == "full"
    assert "forced" in d.info["feedforward_failure"]

    def infeasible(st, **kw):
        calls.append(st.form)
        raise lg.InfeasibleError("forced", status="infeasible")

    monkeypatch.setattr(mo, "_sgc", infeasible)
    calls.clear()
    with pytest.raises(lg.InfeasibleError):
        lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[1]),
                          constraints=[lg.Hinf(z=[0], bound=2.0)])
    assert calls == ["feedforward"]


def test_fixed_gain_is_structural_not_small():
    """A small true feedthrough of G (1e-3) under a slow W1 pole is no structural zero:
    no fixed gain, and a bound below |W1(∞)| is met (a PI controller reaches 0.4167).
    ZOH puts the zero of a strictly proper plant near z = −1, not on it: no fixed gain
    there, however fast the sampling; Tustin puts it on z = −1."""
    G = ct.tf([1e-3, 1.0 + 1e-3], [1.0, 1.0])
    P = lg.mixed_sensitivity_plant(G, ct.tf([0.5, 1.0], [1.0, 1e-6]), ct.tf([1e-4], [1.0]),
                                   None)
    assert lg.channel_fixed_gain(P, 1, 1, lg.Hinf(z=[0])) is None
    d = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[1]),
                          constraints=[lg.Hinf(z=[0], bound=0.49)])
    _assert_verified(d)
    Pc = lg.mixed_sensitivity_plant(ct.tf([1.0], [1.0, 2.0, 1.0]),
                                    ct.tf([0.5, 1.0], [1.0, 1e-3]), ct.tf([0.1], [1.0]), None)
    for dt in (1e-2, 1e-3, 1e-4):
        zoh = ct.sample_system(Pc, dt, method="zoh")
        assert lg.channel_fixed_gain(zoh, 1, 1, lg.Hinf(z=[0])) is None, dt
        tustin = lg.channel_fixed_gain(ct.sample_system(Pc, dt, method="tustin"), 1, 1,
                                       lg.Hinf(z=[0]))
        assert tustin.point == "z = -1" and tustin.gain == pytest.approx(0.5, rel=1e-9)


def test_feedforward_failure_falls_back_to_the_full_lmis():
    """Draw 200006 (1×1 non-minimum-phase, W1's pole at −1.9e-6): the reduced
    feedforward LMIs can end at a controller that does not stabilise (closed-loop pole
    at +0.12 on one machine, not on another): the design verifies either way."""
    p = draw_problem(200006)
    P = p.plant
    nz = P.noutputs - p.nmeas
    g = lg.multiobjective(P, p.nmeas, p.ncon, minimize=lg.Hinf()).optimum
    d = lg.multiobjective(P, p.nmeas, p.ncon, minimize=lg.Hinf(z=[0]),
                          constraints=[lg.Hinf(z=list(range(1, nz)), bound=2 * g)])
    _assert_verified(d)
