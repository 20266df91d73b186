"""H∞ bounds on other channels in the gridded Youla SOCP (``lg.HinfBound``) and the
gridded route of ``lg.multiobjective`` (``youla_program="grid"``).

Every figure checked here is recomputed from the delivered controller: exact H∞ norms of
``lft(P, K)`` channels (:func:`lmi_gimc.hinf_norm`) and, for the seed, the GIMC loop's
own maps (:class:`lmi_gimc.GimcLoop`).
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import lmi_gimc as lg
from lmi_gimc.bases import Laguerre
from lmi_gimc.gimc_robust import RobustSpec, robust_plant
from lmi_gimc.population import draw_population
from lmi_gimc.systems import ss_matrices, statespace

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
SEED = PROBLEMS / "hydraulic_actuator.toml"
#: the bounds' relative tolerance (HinfBound.rtol, NORM_RTOL of the channel checks)
RTOL = 1e-6


def _rows(P, rows, nmeas=1):
    """P restricted to the outputs ``rows`` plus the measurement."""
    A, B, C, D = ss_matrices(P)
    keep = list(rows) + list(range(P.noutputs - nmeas, P.noutputs))
    return statespace(A, B, C[keep], D[keep], P.dt)


@pytest.fixture(scope="module")
def seed_rs():
    """The seed's Q-design plant split into the objective and the robust-stability row."""
    p = lg.load_problem(SEED)
    P, rows = robust_plant(p, "open", RobustSpec(robust_stability=True))
    return _rows(P, rows["objective"]), _rows(P, rows["robust_stability"])


def test_bound_is_met_exactly_and_costs_something(seed_rs):
    Pobj, Prs = seed_rs
    basis = Laguerre(50, 12)
    free = lg.hinfsyn(Pobj, 1, 1, method="youla", basis=basis, central="zero")
    d = lg.hinfsyn(Pobj, 1, 1, method="youla", basis=basis, central="zero",
                   specs=[lg.HinfBound(Prs, 1.0)])
    assert d.verified and d.info["converged"]
    T = lg.hinf_norm(lg.lft(Prs, d.controller, 1, 1))
    assert T <= 1 + RTOL
    (report,) = d.info["bounds"].values()
    assert report["met"] and report["norm"] == pytest.approx(T, rel=1e-9)
    # without the bound the channel is far above 1, and the bound has a price
    assert lg.hinf_norm(lg.lft(Prs, free.controller, 1, 1)) > 1.5
    assert d.gamma > free.gamma


def test_bad_bounds_are_named(seed_rs):
    Pobj, Prs = seed_rs
    run = dict(method="youla", basis=Laguerre(50, 4), central="zero")
    with pytest.raises(lg.ProblemError, match="bound must be finite and > 0"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound(Prs, 0.0)], **run)
    with pytest.raises(lg.ProblemError, match="rtol"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound(Prs, 1.0, rtol=0.5)], **run)
    A, B, C, D = ss_matrices(Prs)
    other = statespace(A, B, C, D + np.array([[0, 0], [0, 1.0]]), 0)  # another P22
    with pytest.raises(lg.ProblemError, match="P22"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound(other, 1.0)], **run)
    integrator = statespace(np.zeros((1, 1)), np.ones((1, 2)), np.ones((2, 1)),
                            np.zeros((2, 2)), 0)
    with pytest.raises(lg.ProblemError, match="stability boundary|P22"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound(integrator, 1.0)], **run)
    with pytest.raises(lg.ProblemError, match="not a system"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound("P", 1.0)], **run)


def test_a_bound_below_a_fixed_value_is_infeasible(seed_rs):
    """T(0) = 1 for every Q (K0 integrates): ‖T‖∞ ≤ 0.5 cannot hold, and the error
    names the specification and the frequency."""
    Pobj, Prs = seed_rs
    with pytest.raises(lg.InfeasibleError, match=r"HinfBound#0.*at 0 rad/s"):
        lg.hinfsyn(Pobj, 1, 1, method="youla", basis=Laguerre(50, 4), central="zero",
                   specs=[lg.HinfBound(Prs, 0.5)])


def _seed_without(**design):
    p = lg.load_problem(SEED)
    return dataclasses.replace(p, design={"form": "open", **design})


def test_seed_robust_stability_grid_reaches_20_db():
    """Issue 18's figure: robust stability alone (‖T‖∞ ≤ 1 + 1e-6, exact, on the GIMC
    loop) with at least 20 dB of rejection at 0.1 rad/s."""
    g = lg.design_gimc(_seed_without(robust_stability=True), "youla",
                       basis=Laguerre(50, 24), youla_program="grid")
    assert g.multiobjective.verified and g.design.verified
    assert g.loop.is_stable() and lg.is_stable(g.Q)
    T = lg.hinf_norm(g.loop.complementary_sensitivity())
    assert T <= 1 + RTOL
    assert g.robust_stability["GIMC"].holds  # to 1e-9 (moved towards Q = 0)
    assert g.rejection_improvement_db[0.1] >= 20.0
    assert g.tracking_deviation < 1e-8
    json.dumps(g.summary())


def test_grid_never_above_kyp_on_the_same_basis():
    """Both programs are exact over the basis; the grid one (refined to the exact norms)
    is never above the bounded-real LMIs' delivered cost (measured: 9.668 against
    13.03, the KYP solve ending inaccurate)."""
    p = _seed_without(robust_stability=True)
    basis = Laguerre(50, 12)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        grid = lg.design_gimc(p, "youla", basis=basis, youla_program="grid")
    kyp = lg.design_gimc(p, "youla", basis=basis)
    for g in (grid, kyp):
        assert g.multiobjective.verified
        assert lg.hinf_norm(g.loop.complementary_sensitivity()) <= 1 + RTOL
        assert g.robust_stability["GIMC"].holds
        shrink = g.multiobjective.info["shrink"]
        assert shrink["factor"] == 1.0 or shrink["objective_after"] >= shrink[
            "objective_before"] * (1 - 1e-9)
    assert grid.design.gamma <= kyp.design.gamma * (1 + 1e-6)
    # a move that raises the objective by more than 1e-3 says so (measured: 9.668 →
    # 9.748 on the AVX-512 machine, the grid's peak near DC at 1 + 8.8e-7 before it)
    shrink = grid.multiobjective.info["shrink"]
    if shrink["factor"] < 1 and shrink["objective_after"] > shrink["objective_before"] * (
            1 + 1e-3):
        assert any("moved towards" in str(w.message) for w in caught)


def test_control_bound_and_robust_stability_grid():
    g = lg.design_gimc(_seed_without(robust_stability=True, control_bound=10.0), "youla",
                       basis=Laguerre(50, 12), youla_program="grid")
    assert g.multiobjective.verified
    assert lg.hinf_norm(g.loop.complementary_sensitivity()) <= 1 + RTOL
    assert lg.hinf_norm(g.loop.maps()["ud"]) <= 10 * (1 + RTOL)
    assert g.control_gain["GIMC"] <= 10 * (1 + RTOL)


def test_problem_file_key_and_option_errors():
    p = _seed_without(robust_stability=True, youla_program="grid")
    g = lg.design_gimc(p, "youla", basis=Laguerre(50, 6))
    assert g.multiobjective.method == "youla-grid"
    P = lg.gimc_plant(p.plant, p.K0, p.W1, None, p.W3)
    with pytest.raises(lg.OptionError, match="youla_program"):
        lg.multiobjective(P, 1, 1, minimize=lg.Hinf(), method="youla",
                          basis=Laguerre(50, 4), youla_program="fir")
    with pytest.raises(lg.OptionError, match="H∞ channels only"):
        lg.multiobjective(P, 1, 1, minimize=lg.H2(z=[1]), method="youla",
                          basis=Laguerre(50, 4), youla_program="grid")
    bad = {"name": "x", "plant": {"num": [1.0], "den": [1.0, 1.0]},
           "design": {"youla_program": "fir"}}
    with pytest.raises(lg.ProblemError, match="design.youla_program"):
        lg.problem_from_dict(bad)


def _draws():
    """Seeded SISO continuous-time draws of the campaign's class (stable, unstable and
    non-minimum-phase plants) with a W2 row: objective the W1 (S) row, constraint the
    W2 (KS) row."""
    out = []
    for p in draw_population(120, 7):
        if p.plant.dt == 0 and p.nmeas == 1 and p.ncon == 1 and p.plant.noutputs == 3 \
                and p.plant.ninputs == 2 and "W3none" in p.name and "W2const" in p.name:
            out.append(p)
    return out[:6]


def test_population_constrained_designs_verify():
    """On seeded random draws: constrain the KS row to 0.9 of its value in the
    unconstrained design over the same basis. Each constrained design meets the bound
    exactly and is not below the unconstrained one, or raises a library error (never an
    unverified controller); most are designed."""
    draws = _draws()
    assert len(draws) == 6
    designed = 0
    for p in draws:
        P, basis = p.plant, Laguerre(_pole(p.plant), 8)
        run = dict(method="youla", youla_program="grid", basis=basis)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            free = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[0]), **run)
            level = 0.9 * _channel_norm(free, P, [1])
            try:
                mo = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(z=[0]),
                                       constraints=[lg.Hinf(z=[1], bound=level)], **run)
            except (lg.InfeasibleError, lg.VerificationError) as err:
                assert str(err), p.name
                continue
        designed += 1
        assert mo.verified and mo.stable, p.name
        assert _channel_norm(mo, P, [1]) <= level * (1 + RTOL), p.name
        assert mo.channels[0].norm >= free.channels[0].norm * (1 - 1e-3), p.name
    assert designed >= 4


def _pole(P) -> float:
    """A Laguerre pole at the geometric mean of the plant's pole magnitudes."""
    lam = np.abs(np.linalg.eigvals(ss_matrices(P)[0]))
    lam = lam[lam > 1e-6]
    return float(np.exp(np.mean(np.log(lam)))) if lam.size else 1.0


def _channel_norm(mo, P, rows) -> float:
    return float(lg.hinf_norm(lg.lft(_rows(P, rows), mo.controller, 1, 1)))


def _mimo_and_discrete():
    """Seeded draws: the first two 2×2 and the first two discrete-time SISO S/KS problems."""
    pop = [p for p in draw_population(200, 11) if "W3none" in p.name and "W2const" in p.name]
    return ([p for p in pop if p.ncon == 2][:2]
            + [p for p in pop if p.ncon == 1 and p.plant.dt][:2])


def test_mimo_and_discrete_bounds_verify():
    """The gridded route on 2×2 (one unstable) and discrete (ZOH, Tustin) draws: the KS
    rows bounded at 0.9 of their value in the unconstrained design; every bound met
    exactly, the objective not below the unconstrained one."""
    draws = _mimo_and_discrete()
    assert len(draws) == 4 and sum(bool(p.plant.dt) for p in draws) == 2
    for p in draws:
        P = p.plant
        nz = P.noutputs - p.nmeas
        S, KS = list(range(nz // 2)), list(range(nz // 2, nz))
        basis = (lg.DiscreteLaguerre(0.5, 8, P.dt) if P.dt else Laguerre(1.0, 6))
        run = dict(method="youla", youla_program="grid", basis=basis)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            free = lg.multiobjective(P, p.nmeas, p.ncon, minimize=lg.Hinf(z=S), **run)
            ks = _norm_of(P, KS, p.nmeas, p.ncon, free.controller)
            mo = lg.multiobjective(P, p.nmeas, p.ncon, minimize=lg.Hinf(z=S),
                                   constraints=[lg.Hinf(z=KS, bound=0.9 * ks)], **run)
        assert mo.verified and mo.stable, p.name
        assert _norm_of(P, KS, p.nmeas, p.ncon, mo.controller) <= 0.9 * ks * (1 + RTOL)
        assert mo.channels[0].norm >= free.channels[0].norm * (1 - 1e-3), p.name


def _norm_of(P, rows, nmeas, ncon, K) -> float:
    return float(lg.hinf_norm(lg.lft(_rows(P, rows, nmeas), K, nmeas, ncon)))


def test_more_bad_inputs_are_named(seed_rs):
    """dense_points, a bound plant no controller stabilises, the route's basis and its
    youla_options: each a library error naming the field."""
    Pobj, Prs = seed_rs
    run = dict(method="youla", basis=Laguerre(50, 4), central="zero")
    with pytest.raises(lg.ProblemError, match="dense_points"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound(Prs, 1.0, dense_points=0)], **run)
    A, B, C, D = ss_matrices(Prs)
    n = A.shape[0]
    # an unstable mode that neither u nor y sees, visible in the channel's output
    Au = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n)), np.ones((1, 1))]])
    Bu = np.vstack([B, [[1.0, 0.0]]])
    Cu = np.hstack([C, np.array([[1.0], [0.0]])])
    with pytest.raises(lg.ProblemError, match="no controller stabilises"):
        lg.hinfsyn(Pobj, 1, 1, specs=[lg.HinfBound(statespace(Au, Bu, Cu, D, 0), 1.0)],
                   **run)
    p = _seed_without(robust_stability=True)
    with pytest.raises(lg.OptionError, match="basis"):
        lg.design_gimc(p, "youla", basis="laguerre", youla_program="grid")
    with pytest.raises(lg.OptionError, match="youla_options: 'specs'"):
        lg.design_gimc(p, "youla", basis=Laguerre(50, 4), youla_program="grid",
                       youla_options={"specs": []})
