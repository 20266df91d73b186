"""Robust GIMC design: the seed's mixed-sensitivity cost under robust stability, a
control-gain bound and a pole radius, verified on the GIMC loop itself.

Every figure checked here is recomputed from the delivered Q on the assembled GIMC loop
(:class:`lmi_gimc.GimcLoop`), independently of the LMIs: exact H∞ norms
(:func:`lmi_gimc.hinf_norm`), the poles of Q's realisation, the disturbance responses.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest

import lmi_gimc as lg
from lmi_gimc.bases import Laguerre
from lmi_gimc.gimc_robust import RobustSpec, robust_plant

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
SEED = PROBLEMS / "hydraulic_actuator.toml"
ROBUST = PROBLEMS / "hydraulic_actuator_robust.toml"
#: relative tolerance of a verified bound (the LMI solver meets its constraints to ~1e-8)
RTOL = 1e-6


def _rejection_db(g, w: float) -> float:
    """20 log10(|T_yd,PI| / |T_yd,GIMC|) at ω from the two loops' own realisations."""
    pi = lg.frequency_response(g.pi_loop.maps()["yd"], [w])[0, 0, 0]
    gimc = lg.frequency_response(g.loop.maps()["yd"], [w])[0, 0, 0]
    return float(20 * np.log10(abs(pi) / abs(gimc)))


def _check_delivered(g, spec: RobustSpec):
    """The constraints of ``spec`` hold for the exact norms of the delivered loop."""
    assert g.design.verified and g.multiobjective.verified
    assert g.loop.is_stable()
    assert lg.is_stable(g.Q)
    if spec.robust_stability:
        assert g.robust_stability["GIMC"].peak <= 1 + RTOL
    if spec.control_bound is not None:
        ud = lg.hinf_norm(g.loop.maps()["ud"])
        assert g.control_gain["GIMC"] == pytest.approx(ud, rel=1e-9)
        assert ud <= spec.control_bound * (1 + RTOL)
    if spec.pole_radius is not None:
        assert np.max(np.abs(lg.systems.poles(g.Q))) <= spec.pole_radius
    # the channel results agree with the loop's own maps
    rows = {c.spec.label: c for c in g.multiobjective.constraints}
    assert len(rows) == spec.robust_stability + (spec.control_bound is not None)
    json.dumps(g.summary())


@pytest.fixture(scope="module")
def seed_free():
    """The unconstrained cost over the same basis (every basis pole is inside 1e3)."""
    return lg.design_gimc(lg.load_problem(SEED), "youla", pole_radius=1e3)


@pytest.fixture(scope="module")
def seed_robust():
    return lg.design_gimc(lg.load_problem(ROBUST), "youla")


def test_seed_robust_file_youla(seed_robust, seed_free):
    """The problem file's constraints (robust_stability, control_bound = 10,
    pole_radius = 1e3): all met exactly, and their price against the unconstrained
    design over the same basis."""
    g = seed_robust
    spec = g.robust
    assert spec == RobustSpec(True, 10.0, 1e3)
    _check_delivered(g, spec)
    # robustly stable to the rounding of the exact norm (1e-9), not only to the LMI
    # solver's tolerance: the small-gain test the report prints says "holds"
    assert g.robust_stability["GIMC"].holds
    assert g.robust_stability["GIMC"].peak <= 1 + 1e-9
    assert g.control_gain["GIMC"] <= 10 * (1 + 1e-9)
    s = g.summary()
    assert s["constraints"]["robust_stability"] and s["constraints"]["verified"]
    assert s["control_gain"]["GIMC"] <= 10 * (1 + RTOL)
    # the reported rejection is that of the loops' own disturbance responses
    rej = g.rejection_improvement_db[0.1]
    assert rej == pytest.approx(_rejection_db(g, 0.1), abs=1e-6)
    free = seed_free
    _check_delivered(free, free.robust)
    # the unconstrained design is not robustly stable and needs more control gain
    assert free.robust_stability["GIMC"].peak > 1.0
    assert free.control_gain["GIMC"] > 10.0
    # the price: a higher cost and less rejection at 0.1 rad/s
    assert g.design.gamma >= free.design.gamma
    assert free.rejection_improvement_db[0.1] > rej
    # the robust loop rejects at least as well as K0 alone at 0.1 rad/s
    assert rej > 0


def test_youla_route_moves_a_solver_level_miss_towards_q_zero(monkeypatch):
    """A Youla-route design whose constraints the exact norms miss within the verifier's
    tolerance (forced: the solved coefficients scaled by 1 + 2e-4, the tolerance raised
    to 1e-3 so that no re-solve absorbs the miss) is moved towards Q = 0 (the PI loop,
    which meets both constraints) until every constraint holds to 1e-9;
    ``info["shrink"]`` records the excess and the factor."""
    from lmi_gimc.synthesis.multiobjective import verification, youla_route

    monkeypatch.setattr(verification, "NORM_RTOL", 1e-3)

    solve = youla_route.solve_youla

    def inflated(*args, **kwargs):
        sol = solve(*args, **kwargs)
        return type(sol)(sol.theta * (1 + 2e-4), sol.level, sol.stats, sol.states,
                         sol.error_bounds)

    monkeypatch.setattr(youla_route, "solve_youla", inflated)
    g = lg.design_gimc(lg.load_problem(ROBUST), "youla")
    shrink = g.multiobjective.info["shrink"]
    assert 1e-6 < shrink["excess"] <= 1e-3
    assert 0.5 < shrink["factor"] < 1.0
    assert g.robust_stability["GIMC"].holds
    assert g.control_gain["GIMC"] <= 10 * (1 + 1e-9)
    _check_delivered(g, g.robust)


def test_seed_robust_stability_only(seed_free):
    p = lg.load_problem(SEED)
    g = lg.design_gimc(p, "youla", robust_stability=True)
    _check_delivered(g, g.robust)
    assert g.robust_stability["PI"].peak == pytest.approx(1.0, abs=1e-6)  # T(0) = 1
    assert g.design.gamma >= seed_free.design.gamma
    assert g.rejection_improvement_db[0.1] < seed_free.rejection_improvement_db[0.1]
    # the nominal closed loop is still the one the design certifies (S0 (1 - G_N Q))
    assert g.tracking_deviation < 1e-8


def test_seed_control_bound_only(seed_free):
    g = lg.design_gimc(lg.load_problem(SEED), "youla", control_bound=10.0)
    _check_delivered(g, g.robust)
    assert g.design.gamma >= seed_free.design.gamma * (1 - RTOL)


def test_stacked_plant_channels_are_the_loop_maps():
    """The constraint rows of the stacked Q-design plant are ``W_Δ T`` and ``T_ud``
    (the plant input) of the GIMC loop, for any stable Q (checked on a grid against GimcLoop)."""
    p = lg.load_problem(SEED)
    P, rows = robust_plant(p, "open", RobustSpec(True, 5.0, None))
    Q = ct.ss(ct.tf([2.0, 3.0], [1.0, 4.0, 5.0]))
    CL = lg.lft(P, -Q, 1, 1)  # v = K f with K = -Q
    loop = lg.GimcLoop(lg.systems.as_statespace(p.plant), lg.systems.as_statespace(p.K0), Q)
    w = np.logspace(-2, 3, 60)
    H = lg.frequency_response(CL, w)
    T = lg.frequency_response(loop.complementary_sensitivity(), w)[:, 0, 0]
    ud = lg.frequency_response(loop.maps()["ud"], w)[:, 0, 0]
    np.testing.assert_allclose(H[:, rows["robust_stability"][0], 0], T, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(H[:, rows["control"][0], 0], ud, rtol=1e-9, atol=1e-12)
    free = lg.frequency_response(lg.lft(lg.gimc_plant(p.plant, p.K0, p.W1, p.W2, p.W3),
                                        -Q, 1, 1), w)
    np.testing.assert_allclose(H[:, rows["objective"], 0], free[:, :, 0], rtol=1e-9)


def test_lmi_route_on_the_seed_robust_file():
    """The SGC route cannot meet ‖T‖∞ ≤ 1 on the seed: T(0) = 1 for every Q (K0
    integrates, so Q's path S0 G_N vanishes at s = 0), and its strict LMIs exclude the
    equality. It says so at once, naming the key, in both forms."""
    for form in ("open", "closed"):
        with pytest.raises(lg.AssumptionError, match=r"robust_stability: \|W_Δ T\(0\)\| = 1 "
                                                     r"for every Q.*bound 1 .*method 'youla'"):
            lg.design_gimc(lg.load_problem(ROBUST), "lmi", form=form)


def test_seed_fixed_gains_of_the_constrained_maps():
    """T(0) = 1 and T_ud(0) = −1/G_N(0) = −1/9 whatever Q (S0(0) = 0, S0 K0 → 1/G_N):
    the fixed gains of the stacked rows, checked on loops with two different Qs."""
    p = lg.load_problem(SEED)
    P, rows = robust_plant(p, "open", RobustSpec(True, 5.0, None))
    fT = lg.channel_fixed_gain(P, 1, 1, lg.Hinf(z=rows["robust_stability"]))
    fu = lg.channel_fixed_gain(P, 1, 1, lg.Hinf(z=rows["control"]))
    assert (fT.point, fu.point) == ("s = 0", "s = 0")
    assert fT.gain == pytest.approx(1.0, rel=1e-12)
    assert fu.gain == pytest.approx(1 / 9, rel=1e-12)
    for Q in (ct.ss(ct.tf([2.0, 3.0], [1.0, 4.0, 5.0])), ct.ss(ct.tf([-7.0], [0.1, 1.0]))):
        loop = lg.GimcLoop(lg.systems.as_statespace(p.plant), lg.systems.as_statespace(p.K0), Q)
        w = [1e-7]
        assert abs(lg.frequency_response(loop.complementary_sensitivity(), w)[0, 0, 0]) \
            == pytest.approx(fT.gain, rel=1e-6)
        assert abs(lg.frequency_response(loop.maps()["ud"], w)[0, 0, 0]) \
            == pytest.approx(fu.gain, rel=1e-6)


@pytest.mark.parametrize("method", ["lmi", "youla"])
def test_control_bound_below_its_dc_value_is_infeasible(method):
    with pytest.raises(lg.InfeasibleError, match=r"control_bound: \|T_ud\(0\)\| = 0\.111111111 "
                                                 r"for every Q, so ‖T_ud‖∞ ≥ .* above the "
                                                 r"bound 0\.1"):
        lg.design_gimc(lg.load_problem(SEED), method, control_bound=0.1)


def test_uncertainty_beyond_the_fixed_gain_is_infeasible():
    """An uncertainty bound of 1.2: |W_Δ T(0)| = 1.2 > 1 for every Q; the hint is the
    uncertainty, not robust_stability (a switch)."""
    p = lg.load_problem(SEED).with_params({"uncertainty.bound": 1.2})
    with pytest.raises(lg.InfeasibleError, match=r"robust_stability: \|W_Δ T\(0\)\| = 1\.2 "
                                                 r".*above the bound 1.*uncertainty"):
        lg.design_gimc(p, "youla", robust_stability=True)


def test_lmi_route_with_a_control_bound():
    """SGC route with the control bound and the pole disk only: verified."""
    g = lg.design_gimc(lg.load_problem(SEED), "lmi", control_bound=10.0, pole_radius=1e3)
    _check_delivered(g, g.robust)
    assert g.multiobjective.info["conservative"] is True


def test_youla_route_of_multiobjective_against_riccati():
    """A single H∞ objective over a basis: no controller beats γ_opt (Riccati), and the
    LMI level agrees with the exact norm of its own controller."""
    P = lg.gimc_plant(ct.tf([9000.0], [1.0, 30.0, 700.0, 1000.0]), None,
                      ct.tf([0.1111, 6.667, 100.0], [1.0, 2.0, 1.0]), ct.tf([0.1], [1.0]),
                      ct.tf([9.494, 94.94], [1.0, 300.0]))
    ref = lg.hinfsyn(P, 1, 1, method="riccati").gamma_opt
    d = lg.multiobjective(P, 1, 1, minimize=lg.Hinf(), method="youla",
                          basis=Laguerre(50.0, 10))
    assert d.verified and d.value >= ref * (1 - 1e-9)
    assert abs(d.optimum - d.value) <= d.optimum_accuracy
    assert d.optimum_accuracy <= 1e-4 * d.value
    np.testing.assert_allclose(np.sort(np.real(lg.systems.poles(d.controller))), -50.0)


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(control_bound=-1.0), lg.OptionError, "control_bound"),
    (dict(pole_radius=math.inf), lg.OptionError, "pole_radius"),
    (dict(robust_stability="yes"), lg.OptionError, "robust_stability"),
    (dict(control_bound=10.0, method="riccati"), lg.OptionError, "method"),
    (dict(pole_radius=100.0, method="lmi"), lg.OptionError, "pole_radius"),
    (dict(control_bound=10.0, regularize=1e-3), lg.OptionError, "regularize"),
])
def test_bad_arguments(kwargs, error, match):
    method = kwargs.pop("method", "youla")
    with pytest.raises(error, match=match):
        lg.design_gimc(lg.load_problem(SEED), method, **kwargs)


@pytest.mark.parametrize("line, key", [
    ("control_bound = -2.0", "design.control_bound"),
    ("pole_radius = \"far\"", "design.pole_radius"),
    ("robust_stability = 1", "design.robust_stability"),
])
def test_bad_problem_file_keys(tmp_path, line, key):
    text = SEED.read_text().replace('form = "open"', f'form = "open"\n{line}')
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(lg.ProblemError) as exc:
        lg.load_problem(path)
    assert exc.value.key == key


def test_seed_robust_file_gridded_route(seed_robust):
    """The robust file's three constraints on the gridded route (every channel a
    constraint of the SOCP): all met exactly on the GIMC loop, Q's poles inside the
    radius, and a cost no higher than the bounded-real route's over the same basis."""
    g = lg.design_gimc(lg.load_problem(ROBUST), "youla", youla_program="grid")
    assert g.multiobjective.method == "youla-grid"
    _check_delivered(g, g.robust)
    assert lg.hinf_norm(g.loop.complementary_sensitivity()) <= 1 + RTOL
    assert g.robust_stability["GIMC"].holds  # to 1e-9: moved towards Q = 0 if needed
    # both programs' designs may be moved towards Q = 0 (info["shrink"]): on this file the
    # moves cost 1.5e-4 (grid) and 6.9e-5 (bounded-real) of the objective, measured on
    # the AVX-512 machine; before them the grid's cost is not above the other's
    grid, kyp = (x.multiobjective.info["shrink"].get("objective_before", x.design.gamma)
                 for x in (g, seed_robust))
    assert grid <= kyp * (1 + 1e-6)
    assert g.design.gamma <= seed_robust.design.gamma * (1 + 1e-3)
