"""The Riccati method on a seeded random population and on published reference cases.

Invariants checked on every draw of :func:`lmi_gimc.population.draw_population` (the
textbook mixed-sensitivity class: slow W1 poles, unstable and non-minimum-phase plants,
MIMO, ZOH and Tustin discretisations, singular W2-empty variants):

* a regular problem gets a stable controller whose exact norm is at most its target;
  a singular one is refused with :class:`lmi_gimc.AssumptionError`, nothing else;
* no ``gamma_opt − accuracy`` above the exact norm of the delivered controller, nor
  ``gamma_opt + accuracy`` below the sound lower bound of
  :func:`lmi_gimc.synthesis.riccati.gamma_lower_bound` (1e-9 relative slack: the
  accuracy of ``hinf_norm`` on these loops);
* agreement with slycot's SB10AD (``control.hinfsyn``) within 1e-6 relative wherever
  SB10AD's own controller verifies and its γ is not below the sound lower bound (SB10AD
  is occasionally wrong: it can report a γ that its controller does not reach).
"""

from __future__ import annotations

import importlib.util
import math

import control as ct
import numpy as np
import pytest
from conftest import sp_example_2_11_plant, sp_example_3_8_plant

import lmi_gimc as lg
from lmi_gimc.bilinear import bilinear_to_continuous, bilinear_to_discrete, tustin_alpha
from lmi_gimc.population import draw_population, draw_problem
from lmi_gimc.synthesis.riccati import gamma_lower_bound

#: 60 draws of seed 7: about 50 regular ones, continuous and discrete, SISO and MIMO
POPULATION = draw_population(60, 7)
SLACK = 1e-9


def _slycot(p):
    """control.hinfsyn on P (or its Tustin equivalent), its γ and its verified norm."""
    Pc = p.plant
    discrete = p.plant.dt not in (0, None)
    if discrete:
        Pc = bilinear_to_continuous(p.plant, tustin_alpha(p.plant.dt))
    try:
        K, _, gam, _ = ct.hinfsyn(Pc, p.nmeas, p.ncon)
    except Exception:  # SB10AD's own refusals (its rank tests): no evidence either way
        return math.nan, {"stable": False, "gamma": math.inf}
    if discrete:
        K = bilinear_to_discrete(K, p.plant.dt, tustin_alpha(p.plant.dt))
    v = lg.verify_controller(p.plant, K, p.nmeas, p.ncon)
    return float(gam), v


@pytest.mark.parametrize("p", POPULATION, ids=lambda p: p.name)
def test_population_invariants(p):
    if not p.regular:
        with pytest.raises(lg.AssumptionError):
            lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
        return
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert d.stable and d.verified
    acc = d.gamma_opt_accuracy
    assert acc >= 0
    assert d.gamma_opt - acc <= d.gamma * (1 + SLACK)
    lower = gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"]
    assert d.gamma_opt + acc >= lower * (1 - SLACK)


@pytest.mark.slycot
@pytest.mark.parametrize("p", [p for p in POPULATION if p.regular], ids=lambda p: p.name)
def test_population_matches_slycot(p):
    pytest.importorskip("slycot")
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    gam, v = _slycot(p)
    lower = gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"]
    if not (v["stable"] and v["gamma"] <= gam * (1 + 1e-6) and gam >= lower):
        # SB10AD's answer is not evidence here; ours must still beat its controller
        assert not v["stable"] or d.gamma_opt - d.gamma_opt_accuracy <= v["gamma"]
        return
    assert d.gamma_opt == pytest.approx(gam, rel=1e-6)


def test_population_has_the_intended_mix():
    kinds = {(p.features["size"], p.features["time"] != "ct", p.regular) for p in POPULATION}
    assert {(1, False, True), (2, False, True), (1, True, True)} <= kinds
    assert any(not p.regular for p in POPULATION)
    assert any(p.features["plant"] == "unstable" and p.regular for p in POPULATION)


# ---------------------------------------------------------------------------------------
# Published cases
# ---------------------------------------------------------------------------------------
def test_python_control_exact_solution_example():
    """python-control's robust_test.py: ss(-1, [1 1], [1; 1], [0 1; 1 0]); SB10AD (and
    Octave) give K = −1/(s + 3), which cancels w exactly: γ_opt = 0."""
    P = ct.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    d = lg.hinfsyn(P, 1, 1, method="riccati")
    assert d.verified
    assert d.gamma_opt - d.gamma_opt_accuracy <= 0.0 <= d.gamma_opt + d.gamma_opt_accuracy
    assert d.gamma_opt < 1e-12
    w = np.logspace(-2, 2, 9)
    K = lg.frequency_response(d.controller, w)[:, 0, 0]
    assert np.allclose(K, -1.0 / (1j * w + 3.0), rtol=1e-6, atol=1e-12)


def test_python_control_mixsyn_example():
    """python-control's robust_test.py mixsyn case: Skogestad–Postlethwaite example 2.11
    with ωB = 10, A = 1e-4, W2 = 1; the book gives γ ≈ 1.37, SB10AD 1.3659253."""
    P = sp_example_2_11_plant()
    d = lg.hinfsyn(P, 1, 1, method="riccati")
    assert d.verified
    assert d.gamma_opt == pytest.approx(1.3659253, rel=1e-6)


@pytest.mark.parametrize("wb, gamma", [((0.25, 25.0), 2.91618), ((25.0, 0.25), 6.72285)],
                         ids=["design2", "design3"])
def test_sp_example_3_8_designs_2_and_3(wb, gamma):
    """problems/sp_example_3_8_mimo.toml [paper]: designs 2 and 3 (the book prints 2.92
    and 6.73; SB10AD and the LMI give 2.91618 and 6.72285 to the digits shown)."""
    d = lg.hinfsyn(sp_example_3_8_plant(*wb), 2, 2, method="riccati")
    assert d.verified
    assert d.gamma_opt == pytest.approx(gamma, abs=5e-6)
    assert abs(d.gamma_opt - gamma) <= 0.5e-5 + d.gamma_opt_accuracy


def test_stated_accuracy_brackets_the_optimum_on_a_hard_draw():
    """A draw whose X solution spans 1e10 (a fast high-pass weight mode): the γ test is
    decided on the symplectically scaled equation, so the bracket is honest. Its failures
    within 8e-5 of the optimum have sigma_min(X₁) below the error bound of their stable
    basis, so they do not end the bracket (docs/riccati.md, "Honest bracket")."""
    p = next(q for q in draw_population(60, 1) if q.seed == 100044)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    lo, hi = d.gamma_opt - d.gamma_opt_accuracy, d.gamma_opt + d.gamma_opt_accuracy
    assert d.gamma_opt == pytest.approx(1.9892384, rel=1e-7)  # SB10AD and the LMI
    assert lo <= 1.9892384 * (1 - 1e-7) and 1.9892384 * (1 + 1e-7) <= hi
    # the undecided band below the optimum depends on rounding: 8e-5 wide on one
    # machine, 1.0e-4 on another
    assert d.gamma_opt_accuracy <= 1e-3 * d.gamma_opt
    assert not lg.synthesis.riccati.riccati_feasible(p.plant, 1, 1, lo * (1 - 1e-9))[0]
    assert lg.synthesis.riccati.riccati_feasible(p.plant, 1, 1, hi * (1 + 1e-9))[0]
    assert math.isfinite(d.gamma) and d.gamma <= d.gamma_target


#: draws of the 1000-draw campaign (benchmarks/STRESS.md, commit b23f7fc) whose Riccati
#: bracket missed the optimum, with the evidence: the exact norm of another method's
#: verified controller there (an upper bound on the optimum; None where the evidence is
#: the sound lower bound of gamma_lower_bound instead)
ONCE_WRONG = {
    100059: 5.495963904341274,  # slycot's controller
    100155: 0.019391276836279486,  # the Youla design's (ZOH, cond(I - A) = 4e15)
    100327: 0.5840168347097335,  # the Youla design's
    200172: 0.7345119789189691,  # the LMI design's
    100187: None,
    200141: None,
}


@pytest.mark.parametrize("seed", sorted(ONCE_WRONG))
def test_bracket_holds_on_the_campaign_draws_it_once_missed(seed):
    p = draw_problem(seed)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert d.verified
    lower = gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"]
    upper = ONCE_WRONG[seed] if ONCE_WRONG[seed] is not None else d.gamma
    assert d.gamma_opt - d.gamma_opt_accuracy <= upper * (1 + SLACK)
    assert d.gamma_opt + d.gamma_opt_accuracy >= lower * (1 - SLACK)
    assert d.gamma_opt_accuracy <= 1e-2 * d.gamma_opt  # honest, and still informative


@pytest.mark.parametrize("seed, upper", [(200305, 0.45562456905501614),
                                         (200361, 6.208926697806576e-13)])
def test_biproper_plant_without_w2_gets_a_controller(seed, upper):
    """Biproper plants with S weighted alone: the central controller inverts the plant at
    infinite frequency (I + DK·D22 singular), so a small Q of the generator is added.
    ``upper`` is the exact norm of the Youla design's controller in the campaign."""
    p = draw_problem(seed)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert d.verified and d.gamma <= d.gamma_target
    lower = gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"]
    assert d.gamma_opt - d.gamma_opt_accuracy <= upper * (1 + SLACK)
    assert d.gamma_opt + d.gamma_opt_accuracy >= lower * (1 - SLACK)


@pytest.mark.skipif(importlib.util.find_spec("slycot") is None,
                    reason="slycot (control.hinfsyn) not installed")
def test_the_stated_accuracy_covers_sb10ad_where_a_sure_pass_is_wrong():
    """Draw 100142 (3x3, ZOH): the search's last pass, at γ_opt(1 + 1.3e-7), looks sure,
    but the central controllers near it all give loop norms above 0.7976404 and SB10AD's
    verified controller sits at 0.7976402: passes below the probe's level are no upper
    bound, so the stated bracket reaches SB10AD's value."""
    from lmi_gimc.bilinear import bilinear_to_continuous, bilinear_to_discrete

    p = draw_problem(100142)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    # SB10AD on the bilinear continuous equivalent, as benchmarks/stress.py runs it (on
    # the discrete plant itself it runs for minutes)
    K, _, gam, _ = ct.hinfsyn(bilinear_to_continuous(p.plant), p.nmeas, p.ncon)
    K = bilinear_to_discrete(K, p.plant.dt)
    v = lg.verify_controller(p.plant, K, p.nmeas, p.ncon)
    assert v["stable"]
    assert d.gamma_opt + d.gamma_opt_accuracy >= min(gam, v["gamma"]) * (1 - 1e-9)
