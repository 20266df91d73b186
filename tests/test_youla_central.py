"""Youla design around an observer-based central controller: every stabilisable plant.

Reference values
----------------
* The LMI method's ``gamma_opt`` (``lg.hinfsyn(..., method="lmi")``, with its stated
  accuracy) is the optimum over all stabilising controllers the Youla design is held to:
  computed here, as the comparison, never inside the Youla method.
* ``control.hinfsyn`` (slycot) on regular population draws: the Youla exact norm can
  never be below it (beyond the solver accuracy), the pointwise lower bound never above.
"""

from __future__ import annotations

import importlib.util
import math
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest

import lmi_gimc as lg
from lmi_gimc.bases import Laguerre, OrthonormalBasis
from lmi_gimc.population import draw_problem
from lmi_gimc.synthesis.youla import (
    BasisSearch,
    DCGain,
    PeakControl,
    StepEnvelope,
    hinfsyn_youla,
    parametrize,
    pointwise_lower_bound,
)
from lmi_gimc.systems import frequency_response, lft, statespace

requires_slycot = pytest.mark.skipif(importlib.util.find_spec("slycot") is None,
                                     reason="slycot (control.hinfsyn) not installed")

# The acceptance gap of the defaults: within 1 % of the optimum over all controllers.
GAP = 0.01
ROOT = Path(__file__).resolve().parents[1]
# Exact norms are certified to 2e-10 (hinf_norm); LMI gamma_opt carries its own stated
# accuracy. A Youla design "below the optimum" by more than this is an error.
BELOW = 1e-6


def _weights(wb=1.0, M=1.5, A=1e-3):
    return ct.tf([1 / M, wb], [1.0, wb * A])


def unstable_nmp_plant():
    """G = (s − 2)/((s − 0.5)(0.2 s + 1)), S/KS mixed sensitivity."""
    G = ct.tf([1.0, -2.0], np.polymul([1.0, -0.5], [0.2, 1.0]))
    return lg.mixed_sensitivity_plant(G, _weights(0.1), ct.tf([0.2], [1.0]))


def unstable_mimo_plant():
    """2×2 plant with an unstable pole at s = 1 in one channel, S/KS weights."""
    A = np.diag([1.0, -2.0, -3.0])
    B = np.array([[1.0, 0.3], [0.5, 1.0], [0.2, 0.7]])
    C = np.array([[1.0, 0.0, 1.0], [0.4, 1.0, 0.0]])
    G = statespace(A, B, C, np.zeros((2, 2)))
    W1 = ct.append(ct.ss(_weights(0.5)), ct.ss(_weights(0.5)))
    return lg.mixed_sensitivity_plant(G, W1, ct.tf([0.1], [1.0]))


def integrator_plant():
    """A rigid-body plant 1/(s² (s + 2)) with a near-integrating W1: poles at s = 0."""
    G = ct.tf([1.0], [1.0, 2.0, 0.0, 0.0])
    return lg.mixed_sensitivity_plant(G, _weights(0.2, A=1e-4), ct.tf([0.05], [1.0]))


@pytest.fixture(scope="module")
def lmi_reference():
    cache = {}

    def get(name, P, nmeas=1, ncon=1):
        if name not in cache:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                cache[name] = lg.hinfsyn(P, nmeas, ncon, method="lmi")
        return cache[name]
    return get


def _check_against(d, ref):
    """Stable, verified, not below the optimum, within GAP of it."""
    assert d.stable and d.verified
    assert d.gamma >= (ref.gamma_opt - ref.gamma_opt_accuracy) * (1 - BELOW)
    assert d.gamma <= ref.gamma_opt * (1 + GAP)
    # the sound lower bound over all controllers is below the optimum
    assert d.info["lower_bound"] <= (ref.gamma_opt + ref.gamma_opt_accuracy) * (1 + BELOW)


@pytest.mark.parametrize("name,make,size", [
    ("unstable-nmp", unstable_nmp_plant, 1),
    ("unstable-2x2", unstable_mimo_plant, 2),
    ("integrators", integrator_plant, 1),
])
def test_unstable_and_nmp_plants_reach_the_optimum(name, make, size, lmi_reference):
    P = make()
    assert not lg.is_stable(P)
    d = hinfsyn_youla(P, size, size)
    _check_against(d, lmi_reference(name, P, size, size))
    assert d.info["central"] == "h2"
    # the closed loop is T1 + T2 Q T3 around the central controller (independent check
    # through the realised controller)
    param = d.certificate["parametrization"]
    w = np.logspace(-2, 3, 80)
    affine = frequency_response(param.closed_loop.realize(d.certificate["Q"]), w)
    assert np.allclose(frequency_response(lft(P, d.controller, size, size), w), affine,
                       rtol=1e-7, atol=1e-9)


def test_discrete_unstable_plant(lmi_reference):
    P = ct.c2d(unstable_nmp_plant(), 0.02)
    d = hinfsyn_youla(P, 1, 1)
    assert d.controller.dt == 0.02
    _check_against(d, lmi_reference("unstable-nmp-zoh", P))


def test_the_search_space_contains_the_central_controller():
    P = unstable_nmp_plant()
    d = hinfsyn_youla(P, 1, 1)
    search = d.info["basis_search"]
    assert isinstance(search, BasisSearch)
    K0 = d.certificate["parametrization"].controller()
    central = lg.verify_controller(P, K0, 1, 1)
    assert central["stable"]
    assert search.central_gamma == pytest.approx(central["gamma"], rel=1e-9)
    assert d.gamma <= search.central_gamma * (1 + 1e-9)
    assert search.sizes == tuple(sorted(search.sizes)) and search.sizes[-1] > search.sizes[0]
    assert search.n_functions == d.certificate["basis"].n_functions
    assert "improved by less than" in search.stop_reason or "size limit" in search.stop_reason
    assert d.info["grid_bound_kind"].startswith("lower bound over this basis only")


def test_given_central_controller_is_the_starting_point(lmi_reference):
    """An explicit option: start from another method's controller; the result says so."""
    P = unstable_nmp_plant()
    ref = lmi_reference("unstable-nmp", P)
    d = hinfsyn_youla(P, 1, 1, central=ref.controller, basis=Laguerre(5.0, 4))
    assert d.info["central"] == "given"
    assert d.info["central_gamma"] == pytest.approx(ref.gamma, rel=1e-8)
    assert d.stable and d.gamma <= ref.gamma * (1 + 1e-3)
    with pytest.raises(lg.LinearSystemError, match="does not stabilise"):
        hinfsyn_youla(P, 1, 1, central=ct.ss([], [], [], [[0.0]]), basis=Laguerre(5.0, 2))


def test_parametrization_factors_are_stable_and_affine():
    P = unstable_mimo_plant()
    param = parametrize(P, 2, 2)
    for amap in (param.closed_loop, param.youla_map, param.control):
        for Z in (amap.Z0, amap.Z1, amap.Z2):
            assert lg.is_stable(Z)
    # any stable Q gives a stabilising controller with closed loop T1 + T2 Q T3
    Q = OrthonormalBasis([-1.0, -3.0]).realize(
        np.random.default_rng(1).normal(size=(3, 2, 2)))
    K = param.controller(Q)
    CL = lft(P, K, 2, 2)
    assert lg.is_stable(CL)
    w = np.logspace(-2, 2, 40)
    assert np.allclose(frequency_response(CL, w),
                       frequency_response(param.closed_loop.realize(Q), w),
                       rtol=1e-8, atol=1e-10)
    # R = K (I − P22 K)^{-1}
    Kw = frequency_response(K, w)
    P22 = frequency_response(P, w)[:, 4:, 2:]
    Rw = Kw @ np.linalg.inv(np.eye(2)[None] - P22 @ Kw)
    assert np.allclose(frequency_response(param.youla_map.realize(Q), w), Rw, rtol=1e-8,
                       atol=1e-10)


# ---------------------------------------------------------------------------------------
# specifications on unstable plants
# ---------------------------------------------------------------------------------------
T = np.linspace(0.0, 6.0, 301)


def _step(sys, t=T):
    """Unit-step response by control.forced_response (independent of the library)."""
    return np.asarray(ct.forced_response(sys, T=t, U=np.ones_like(t)).outputs)


def _with_control_output(P, nmeas, ncon):
    """P with the control u appended to z (outputs [z; u; y]), for simulating u."""
    b = lg.partition(P, nmeas, ncon)
    C = np.vstack([b.C1, np.zeros((ncon, b.n)), b.C2])
    D = np.block([[b.D11, b.D12], [np.zeros((ncon, b.nw)), np.eye(ncon)], [b.D21, b.D22]])
    return statespace(b.A, np.hstack([b.B1, b.B2]), C, D, b.dt)


def test_peak_control_and_step_envelope_on_an_unstable_plant():
    P = unstable_nmp_plant()
    free = hinfsyn_youla(P, 1, 1, basis=Laguerre(3.0, 8))
    Pu = _with_control_output(P, 1, 1)
    u_free = _step(lft(Pu, free.controller, 1, 1)[2, 0])
    bound = 0.6 * np.abs(u_free).max()
    # z1 = W1 S w: bound its step response from above by its unconstrained peak
    z_free = _step(free.closed_loop[0, 0])
    cap = 0.9 * z_free.max()
    specs = [PeakControl(bound, T), StepEnvelope(T, upper=cap, output=0, input=0)]
    d = hinfsyn_youla(P, 1, 1, basis=Laguerre(3.0, 8), specs=specs)
    assert d.stable
    u = _step(lft(Pu, d.controller, 1, 1)[2, 0])
    z = _step(d.closed_loop[0, 0])
    # enforced at the samples T; 1e-6 relative: Clarabel's feasibility tolerance
    assert np.abs(u).max() <= bound * (1 + 1e-6) + 1e-9
    assert z.max() <= cap * (1 + 1e-6) + 1e-9
    assert d.gamma >= free.gamma * (1 - BELOW)  # constraints cannot help the norm


def test_dc_gain_gives_integral_action_on_an_unstable_plant():
    """With y = w − G u (``mixed_sensitivity_plant``) and u = K y, R = K S and
    S = 1 − G R: ``R(0) = G(0)^{-1}`` makes the sensitivity vanish at DC."""
    G = ct.tf([1.0, -2.0], np.polymul([1.0, -0.5], [0.2, 1.0]))
    P = lg.mixed_sensitivity_plant(G, ct.tf([0.5, 0.1], [1.0, 0.01]), ct.tf([0.2], [1.0]))
    free = hinfsyn_youla(P, 1, 1, basis=Laguerre(3.0, 8))
    d = hinfsyn_youla(P, 1, 1, basis=Laguerre(3.0, 8), specs=[DCGain(1.0 / ct.dcgain(G))])
    assert d.stable and d.verified

    def sensitivity(K, w=1e-7):
        g = frequency_response(G, [w])[0, 0, 0]
        k = frequency_response(K, [w])[0, 0, 0]
        return abs(1.0 / (1.0 + g * k))

    assert sensitivity(free.controller) > 1e-2   # no integral action unconstrained
    assert sensitivity(d.controller) < 1e-5      # equality to the solver's accuracy


# ---------------------------------------------------------------------------------------
# seeded population: never below the optimum, lower bound sound, near the optimum
# ---------------------------------------------------------------------------------------
def _population(count: int, start: int = 300):
    out, s = [], start
    while len(out) < count:
        p = draw_problem(s)
        s += 1
        if p.regular and p.plant.dt in (0, None) and p.features["size"] == 1:
            out.append(p)
    return out


@requires_slycot
@pytest.mark.parametrize("p", _population(6), ids=lambda p: p.name)
def test_population_designs_are_near_the_slycot_optimum(p):
    d = hinfsyn_youla(p.plant, p.nmeas, p.ncon)
    gam = float(ct.hinfsyn(p.plant, p.nmeas, p.ncon)[2])
    assert d.stable and d.verified
    # slycot's γ is an optimum to ~1e-8 (its bisection): a design cannot be below it
    assert d.gamma >= gam * (1 - BELOW)
    assert d.gamma <= gam * (1 + GAP)
    assert d.info["lower_bound"] <= gam * (1 + BELOW)
    assert d.gamma_opt <= d.gamma * (1 + 1e-6)  # the grid bound is below the exact norm


def test_pointwise_lower_bound_is_below_every_verified_norm():
    P = unstable_mimo_plant()
    param = parametrize(P, 2, 2)
    bound, w = pointwise_lower_bound(param, np.logspace(-3, 3, 400))
    assert bound > 0 and math.isfinite(w)
    for seed in range(3):
        Q = OrthonormalBasis([-2.0]).realize(np.random.default_rng(seed).normal(size=(2, 2, 2)))
        v = lg.verify_controller(P, param.controller(Q), 2, 2)
        assert v["stable"] and v["gamma"] >= bound * (1 - 1e-9)


def test_bad_options_fail_clearly():
    P = unstable_nmp_plant()
    with pytest.raises(lg.ProblemError, match="central"):
        hinfsyn_youla(P, 1, 1, central="lqr")
    with pytest.raises(lg.ProblemError, match="basis"):
        hinfsyn_youla(P, 1, 1, basis="fourier")
    with pytest.raises(lg.ProblemError, match="basis_tol"):
        hinfsyn_youla(P, 1, 1, basis_tol=0.0)
    with pytest.raises(lg.ProblemError, match="max_variables"):
        hinfsyn_youla(P, 1, 1, max_variables=0)


def test_a_time_limit_stops_the_basis_growth_after_the_first_step_and_says_so():
    """Draw 200057 (SISO, singular, Tustin): the exact norm improves by more than the
    basis tolerance at every step for minutes (poles run to z = -1), so the default
    growth ends at the time limit; a tiny limit keeps the first step only."""
    p = draw_problem(200057)
    with pytest.warns(RuntimeWarning, match="basis growth stopped at .* time limit"):
        d = hinfsyn_youla(p.plant, p.nmeas, p.ncon, time_limit=1e-3)
    search = d.info["basis_search"]
    assert len(search.sizes) == 1
    assert search.stop_reason.startswith("time limit (0.001 s)")
    # the first step's design, or its least-norm polish (singular), no worse than tol
    assert d.stable
    if d.info["polished"]:
        assert d.gamma <= search.gammas[0] * (1 + d.info["tol"])
    else:
        assert d.gamma == pytest.approx(search.gammas[0], rel=1e-6)
    ver = lg.verify_controller(p.plant, d.controller, p.nmeas, p.ncon)
    assert ver["stable"] and ver["gamma"] == pytest.approx(d.gamma, rel=1e-9)


@pytest.mark.parametrize("bad", [0, -1.0, "10", True])
def test_a_bad_time_limit_names_the_option(bad):
    with pytest.raises(lg.ProblemError, match="time_limit"):
        hinfsyn_youla(unstable_nmp_plant(), 1, 1, time_limit=bad)


def test_no_youla_norm_below_the_lmi_optimum_on_a_singular_tustin_draw():
    """Draw 100450 (SISO, W2 none, Tustin): the Youla loop has poles within 4e-10 of
    z = -1, which the bilinear map sends beyond 1e12. On G(z) alone the exact norm came
    out 0.3966, below the LMI's certified lower end 0.4011 and below a dense grid's
    0.40415 next to Nyquist; hinf_norm also computes G(-z) there and reports the larger.
    The invariant: no verified controller beats the optimum."""
    p = draw_problem(100450)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        d = hinfsyn_youla(p.plant, p.nmeas, p.ncon)
        ref = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="lmi")
    assert d.gamma >= (ref.gamma_opt - ref.gamma_opt_accuracy) * (1 - 1e-9)
    CL = lft(p.plant, d.controller, p.nmeas, p.ncon)
    nyquist = math.pi / p.plant.dt
    w = np.concatenate([np.geomspace(1e-6, nyquist, 4001),
                        nyquist - np.geomspace(1e-9, 1e-2, 4001)])
    grid = np.linalg.norm(frequency_response(CL, w), 2, axis=(1, 2)).max()
    assert grid <= d.gamma * (1 + 1e-6)


def test_a_step_whose_grid_bound_leaves_nothing_to_gain_is_not_refined():
    """SP 3.8 (2x2): the second basis step's first grid bound already lies within
    FUTILE_SHARE·basis_tol of the first step's exact norm, and a grid bound is a lower
    bound over its basis, so the growth stops there without refining that grid."""
    from lmi_gimc.synthesis.youla import DEFAULT_BASIS_TOL, FUTILE_SHARE

    problem = lg.load_problem(ROOT / "problems" / "sp_example_3_8_mimo.toml")
    d = lg.design_problem(problem, method="youla").design
    search = d.info["basis_search"]
    assert len(search.sizes) == 2 and "leaves less than" in search.stop_reason
    assert search.grid_bounds[1] >= search.gammas[0] * (1 - FUTILE_SHARE * DEFAULT_BASIS_TOL)
    # the delivered design is the better of the two verified steps
    assert d.gamma == pytest.approx(min(search.gammas), rel=1e-9)
    ref = lg.design_problem(problem, method="lmi").design
    assert d.gamma <= ref.gamma_opt * (1 + GAP)
