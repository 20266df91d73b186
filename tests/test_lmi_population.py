"""The LMI method on a seeded random population and on published reference cases.

Invariants checked on every draw of :func:`lmi_gimc.population.draw_population` (the
textbook mixed-sensitivity class: slow W1 poles, unstable and non-minimum-phase plants,
MIMO, ZOH and Tustin discretisations, singular W2-empty variants), regular or singular:

* a controller is delivered (no exception), closed-loop stable, exact norm at most its
  target;
* ``gamma_opt − accuracy`` is not above the exact norm of the delivered controller, nor
  ``gamma_opt + accuracy`` below the sound lower bound of
  :func:`lmi_gimc.synthesis.riccati.gamma_lower_bound` (1e-9 relative slack: the
  accuracy of ``hinf_norm`` on these loops);
* against slycot's SB10AD (``control.hinfsyn``, on the Tustin equivalent of a discrete
  plant; regular draws only, SB10AD's class): ``gamma_opt − accuracy`` is not above the
  exact norm of SB10AD's controller whenever that controller stabilises, and where
  SB10AD's γ is evidence (its controller verifies at that γ, and the γ is not below the
  sound lower bound) γ_opt is within the stated accuracy of it, and within 1e-5
  relative wherever the stated accuracy is that tight.

The family is the first 40 draws of seed 12 with at most 6 states (continuous and
discrete, SISO and 2×2, stable, unstable and non-minimum-phase, regular and singular);
larger draws take seconds each, and the campaign of ``benchmarks/stress.py`` covers
them.
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
import pytest
from conftest import sp_example_2_11_plant, sp_example_3_8_plant

import lmi_gimc as lg
from lmi_gimc.bilinear import bilinear_to_continuous, bilinear_to_discrete, tustin_alpha
from lmi_gimc.population import draw_population, draw_problem
from lmi_gimc.synthesis.riccati import gamma_lower_bound

POPULATION = [p for p in draw_population(80, 12) if p.plant.nstates <= 6][:40]
SLACK = 1e-9
#: the value requirement of the issue: γ_opt within 1e-5 relative of the optimum
REL_TOL = 1e-5
#: SB10AD's γ stops its bisection above the optimum; measured up to 2.5e-6 relative on this
#: population (s1200008: 1.0682380 where the Riccati bracket is 1.06823527 ± 5e-10)
SB10AD_TOL = 5e-6


@pytest.fixture(scope="module")
def designs():
    """LMI designs of the population, computed once per module (name -> Design)."""
    out = {}

    def get(p):
        if p.name not in out:
            with warnings.catch_warnings():
                # a backoff that could not be reached is reported with a warning; the
                # delivered controller is verified against the level it reached
                warnings.simplefilter("ignore", UserWarning)
                out[p.name] = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
        return out[p.name]

    return get


#: SB10AD can loop for minutes on a regular draw (seen: 13 min): it runs in a worker
#: process, abandoned (and replaced) after this many seconds: no evidence either way then
SLYCOT_TIMEOUT = 5.0


def _sb10ad_worker(conn):
    while True:
        task = conn.recv()
        if task is None:
            return
        (A, B, C, D), nmeas, ncon = task
        try:
            K, _, gam, _ = ct.hinfsyn(ct.ss(A, B, C, D), nmeas, ncon)
            conn.send((float(gam), ct.ssdata(K)))
        except Exception:  # SB10AD's own refusals (its rank tests)
            conn.send(None)


@pytest.fixture(scope="module")
def sb10ad():
    """``sb10ad(Pc, nmeas, ncon)`` -> (γ, (A, B, C, D) of K) or None, in a worker process
    (spawned: a forked BLAS can deadlock) with a time limit."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    state = {}

    def start():
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_sb10ad_worker, args=(child,), daemon=True)
        proc.start()
        state.update(proc=proc, conn=parent)

    def call(Pc, nmeas, ncon):
        if "proc" not in state:
            start()
        state["conn"].send((ct.ssdata(Pc), nmeas, ncon))
        if state["conn"].poll(SLYCOT_TIMEOUT):
            return state["conn"].recv()
        state["proc"].kill()
        state["proc"].join()
        state.clear()
        return None

    yield call
    if "proc" in state:
        state["conn"].send(None)
        state["proc"].join(timeout=5)


def _slycot(p, sb10ad):
    """control.hinfsyn on P (or its Tustin equivalent): its γ and its verified norm."""
    Pc = p.plant
    discrete = p.plant.dt not in (0, None)
    if discrete:
        Pc = bilinear_to_continuous(p.plant, tustin_alpha(p.plant.dt))
    out = sb10ad(Pc, p.nmeas, p.ncon)
    if out is None:
        return math.nan, {"stable": False, "gamma": math.inf}
    gam, (A, B, C, D) = out
    K = ct.ss(A, B, C, D)
    if discrete:
        try:
            K = bilinear_to_discrete(K, p.plant.dt, tustin_alpha(p.plant.dt))
        except lg.LmiGimcError:  # SB10AD's controller has a pole at s = 2/dt: not causal
            return gam, {"stable": False, "gamma": math.inf}
    return gam, lg.verify_controller(p.plant, K, p.nmeas, p.ncon)


@pytest.mark.parametrize("p", POPULATION, ids=lambda p: p.name)
def test_population_invariants(p, designs):
    d = designs(p)
    assert d.stable and d.verified
    acc = d.gamma_opt_accuracy
    assert acc is not None and acc >= 0
    assert d.gamma_opt - acc <= d.gamma * (1 + SLACK)
    lower = gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"]
    assert d.gamma_opt + acc >= lower * (1 - SLACK)
    check = d.certificate.check(p.plant, p.nmeas, p.ncon)  # bounded-real, from P and K
    assert check.ok, check.figures


@pytest.mark.slycot
@pytest.mark.parametrize("p", [p for p in POPULATION if p.regular], ids=lambda p: p.name)
def test_population_against_slycot(p, designs, sb10ad):
    pytest.importorskip("slycot")
    d = designs(p)
    gam, v = _slycot(p, sb10ad)
    if v["stable"]:
        assert d.gamma_opt - d.gamma_opt_accuracy <= v["gamma"] * (1 + SLACK)
    lower = gamma_lower_bound(p.plant, p.nmeas, p.ncon)["bound"]
    if not (v["stable"] and v["gamma"] <= gam * (1 + 1e-6) and gam >= lower):
        return  # SB10AD's γ is no evidence here
    assert d.gamma_opt - d.gamma_opt_accuracy <= gam * (1 + SLACK)  # SB10AD's γ is attained
    err = abs(d.gamma_opt - gam)
    assert err <= d.gamma_opt_accuracy + SB10AD_TOL * gam
    if d.gamma_opt_accuracy <= REL_TOL * d.gamma_opt:  # a tight bracket is a tight value
        assert err <= REL_TOL * gam


def test_population_has_the_intended_mix():
    kinds = {(p.features["size"], p.features["time"] != "ct") for p in POPULATION}
    assert {(1, False), (2, False), (1, True)} <= kinds
    assert len(POPULATION) >= 40
    assert any(not p.regular for p in POPULATION)
    assert any(p.features["plant"] == "unstable" for p in POPULATION)


# ---------------------------------------------------------------------------------------
# Published cases
# ---------------------------------------------------------------------------------------
def test_python_control_exact_solution_example():
    """python-control's robust_test.py: ss(-1, [1 1], [1; 1], [0 1; 1 0]); SB10AD gives
    K = −1/(s + 3), which cancels w exactly: γ_opt = 0."""
    P = ct.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]])
    d = lg.hinfsyn(P, 1, 1, method="lmi")
    assert d.verified
    assert d.gamma_opt - d.gamma_opt_accuracy <= 0.0 <= d.gamma_opt + d.gamma_opt_accuracy
    assert d.gamma_opt_accuracy < 1e-6
    assert d.gamma < 1e-6


def test_python_control_mixsyn_example():
    """python-control's robust_test.py mixsyn case: Skogestad–Postlethwaite example 2.11
    with ωB = 10, A = 1e-4, W2 = 1; the book gives γ ≈ 1.37, SB10AD 1.3659253."""
    P = sp_example_2_11_plant()
    d = lg.hinfsyn(P, 1, 1, method="lmi")
    assert d.verified
    assert abs(d.gamma_opt - 1.3659253) <= 0.5e-7 + d.gamma_opt_accuracy
    assert d.gamma_opt == pytest.approx(1.3659253, rel=REL_TOL)


@pytest.mark.parametrize("wb, gamma", [((0.25, 25.0), 2.91618), ((25.0, 0.25), 6.72285)],
                         ids=["design2", "design3"])
def test_sp_example_3_8_designs_2_and_3(wb, gamma):
    """problems/sp_example_3_8_mimo.toml [paper]: designs 2 and 3 (the book prints 2.92
    and 6.73; SB10AD gives 2.91618 and 6.72285 to the digits shown)."""
    d = lg.hinfsyn(sp_example_3_8_plant(*wb), 2, 2, method="lmi")
    assert d.verified
    assert abs(d.gamma_opt - gamma) <= 0.5e-5 + d.gamma_opt_accuracy
    assert d.gamma_opt == pytest.approx(gamma, rel=REL_TOL)


def test_stated_accuracy_is_a_certified_bracket_on_a_hard_draw():
    """A draw whose R solution spans 1e11 (a fast high-pass weight mode and a slow W1
    pole): the bracket comes from a verified lower bound (weak duality) and a verified
    feasible point, and it holds the optimum (SB10AD: 1.9892384)."""
    p = next(q for q in draw_population(60, 1) if q.seed == 100044)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    assert d.info["gamma_certified"]
    b = d.info["gamma_bounds"]
    assert b["lower"] <= 1.9892384 * (1 + 1e-7) and b["upper"] >= 1.9892384 * (1 - 1e-7)
    assert abs(d.gamma_opt - 1.9892384) <= d.gamma_opt_accuracy + 1e-7
    assert d.gamma_opt == pytest.approx(1.9892384, rel=REL_TOL)


def test_zero_infimum_not_attained_delivers_a_controller():
    """A Tustin S-only design whose infimum 0 needs unbounded gain (biproper
    minimum-phase plant, no control weight): a controller is delivered, with a warning
    that the backoff was not reached, and the accuracy covers 0."""
    p = next(q for q in draw_population(60, 1) if q.seed == 100036)
    with pytest.warns(UserWarning, match="could not be built"):
        d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    assert d.verified
    assert d.gamma_opt - d.gamma_opt_accuracy <= 0.0
    assert d.gamma < 1e-3
    assert np.isfinite(d.fastest_controller_pole)


#: campaign draws (benchmarks/STRESS.md, b23f7fc) where no controller could be
#: reconstructed on the scaled plant, with the campaign's smallest verified norm and its
#: sound lower bound: the controller stage falls back to the unscaled plant. Whether the
#: scaled plant fails depends on rounding (it did on the campaign's machine, and does not
#: on every machine): the design must deliver either way.
RESCUED = {100267: (0.7375189805068365, 0.6765445453040716),
           200022: (9.509607100249017, 9.492365549035677)}


@pytest.mark.slycot  # the draws' MIMO weights are realised by python-control (slycot's TD04AD)
@pytest.mark.parametrize("seed", sorted(RESCUED))
def test_campaign_draws_once_rescued_by_the_unscaled_plant_deliver(seed):
    p = draw_problem(seed)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    best, lower = RESCUED[seed]
    assert d.verified and d.gamma <= d.gamma_target * (1 + 1e-6)
    assert d.gamma_opt - d.gamma_opt_accuracy <= best * (1 + SLACK)
    assert d.gamma_opt + d.gamma_opt_accuracy >= lower * (1 - SLACK)


def test_controller_stage_falls_back_to_the_unscaled_plant_when_forced(monkeypatch):
    """The scaled plant's reconstruction made to fail (an injected reconstruction_failed
    on the first controller stage): the stage runs again on the plant as given, the
    design verifies, its γ_opt stays the scaled γ stage's, and info says which plant."""
    from lmi_gimc.synthesis.lmi.synthesizer import LmiSynthesizer

    real, calls = LmiSynthesizer._controller_stage, []

    def flaky(self, P, nmeas, ncon, dp, *args, **kw):
        calls.append(dp)
        if len(calls) == 1:
            raise lg.SolverError("forced", status="reconstruction_failed")
        return real(self, P, nmeas, ncon, dp, *args, **kw)

    p = draw_problem(100037)
    ref = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    monkeypatch.setattr(LmiSynthesizer, "_controller_stage", flaky)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    assert len(calls) == 2 and calls[0] is not calls[1]
    assert d.verified and d.gamma <= d.gamma_target * (1 + 1e-6)
    assert d.info["controller_stage_plant"].startswith("plant as given")
    assert abs(d.gamma_opt - ref.gamma_opt) <= d.gamma_opt_accuracy + ref.gamma_opt_accuracy


def test_gamma_stage_falls_back_to_the_unscaled_plant():
    """Campaign draw 100319: Clarabel ends the balanced plant's γ_opt pass in
    NumericalError; the design on the plant as given agrees with the Riccati optimum."""
    p = draw_problem(100319)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    assert d.verified and d.info["gamma_stage_plant"].startswith("plant as given")
    ric = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert abs(d.gamma_opt - ric.gamma_opt) <= d.gamma_opt_accuracy + ric.gamma_opt_accuracy
    assert d.gamma_opt_accuracy <= 1e-3 * d.gamma_opt


@pytest.mark.parametrize("seed", [100085, 100424])
def test_walk_restarts_when_every_level_fails(seed):
    """Campaign draws (fad7666) where both homotopy walks ended without a verified level
    (every reconstructed loop unstable): the fresh walk from 2·γ_opt delivers one. Whether
    the first walks fail depends on rounding (100085 needs no rescue on some machines):
    the design must deliver either way."""
    p = draw_problem(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # 100085: a backoff above 0.01
        d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    ric = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert d.verified and d.gamma <= d.gamma_target * (1 + 1e-6)
    assert d.gamma_opt - d.gamma_opt_accuracy <= ric.gamma * (1 + SLACK)
    assert d.gamma_target <= 1.05 * d.gamma_opt


@pytest.mark.parametrize("seed", [100225, 100445])
def test_a_candidate_just_below_the_certified_lower_bound_is_reported(seed):
    """Campaign draws whose converged pass lies 1e-8 … 4e-8 relative below a certified
    lower bound (its primal point is feasible to the solver's tolerance only): that pass
    is reported, clipped to the bound, and not a first pass 1.5e-3 … 4e-3 above the
    optimum."""
    p = draw_problem(seed)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    ric = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert d.info["gamma_certified"]
    assert abs(d.gamma_opt - ric.gamma_opt) <= REL_TOL * ric.gamma_opt
    assert d.gamma_opt - d.gamma_opt_accuracy <= ric.gamma * (1 + SLACK)


@pytest.mark.parametrize("seed", [100005, 100027, 100102])
def test_reported_gamma_is_the_lowest_candidate_in_the_bracket(seed):
    """Campaign draws (fad7666) where the candidate of the run with the narrower bracket
    lay 2.6e-5 to 5.5e-5 above the optimum while the first run's candidate, also inside
    the certified bracket, was within 1e-7: the lowest candidate inside is reported."""
    p = draw_problem(seed)
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    ric = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    assert d.info["gamma_certified"]
    assert abs(d.gamma_opt - ric.gamma_opt) <= REL_TOL * ric.gamma_opt
    assert abs(d.gamma_opt - ric.gamma_opt) <= d.gamma_opt_accuracy + ric.gamma_opt_accuracy
