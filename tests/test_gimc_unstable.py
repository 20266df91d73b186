"""GIMC on unstable plants: the coprime residual f = M̃ y − Ñ u (issue 18).

Reference values are independent computations: the plain mixed-sensitivity optimum of the
same plant and weights (a stable K0 makes the GIMC controllers every stabilising one),
the loop's own realisation (GimcLoop) against the closed-form maps, and the three design
methods against each other.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import lmi_gimc as lg

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "unstable_nmp_gimc.toml"
W = np.logspace(-3, 3, 61)


def _static(M):
    M = np.atleast_2d(np.asarray(M, dtype=float))
    return ct.ss(np.zeros((0, 0)), np.zeros((0, M.shape[1])), np.zeros((M.shape[0], 0)), M)

#: relative agreement of two exact optima from two methods (the LMI's stated accuracy
#: on this problem is ~1e-6; the Riccati optimum is good to 1e-8)
GAMMA_RTOL = 1e-5
#: exact norms on the robust constraint (the gridded route meets its bounds to 1e-6)
BOUND_RTOL = 1e-6

G_SISO = ct.tf([1.0, -2.0], [0.2, 0.9, -0.5])  # (s − 2)/((s − 0.5)(0.2 s + 1))
G_MIMO = ct.ss(ct.tf([[[1.0], [0.5]], [[0.2], [2.0]]],
                     [[[1.0, -1.0], [1.0, 2.0]], [[1.0, 1.0], [1.0, 3.0]]]))


def _resp(sys, w=W):
    return lg.frequency_response(sys, w)


G_BIPROPER = ct.ss(ct.tf([2.0, 1.0, 3.0], [1.0, 1.0, -2.0]))  # D = 2, poles 1 and −2
G_WIDE = ct.ss(np.array([[0.5, 1.0], [0.0, -3.0]]), np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]),
               np.array([[1.0, 0.0], [1.0, 1.0]]), np.array([[0.0, 0.5, 0.0], [1.0, 0.0, 0.0]]))


def _on_circle(G, n=40):
    return np.linspace(0.01, 0.99 * np.pi / G.dt, n)


@pytest.mark.parametrize("G", [G_SISO, G_MIMO, G_BIPROPER, G_WIDE,
                               ct.c2d(ct.ss(G_SISO), 0.05), ct.c2d(G_BIPROPER, 0.1),
                               ct.c2d(G_WIDE, 0.02)],
                         ids=["siso", "mimo", "biproper", "2x3", "siso-zoh", "biproper-zoh",
                              "2x3-zoh"])
def test_left_coprime_factors(G):
    """M̃, Ñ stable, M̃^{-1} Ñ = G and normalised (M̃ M̃* + Ñ Ñ* = I on the axis or the
    unit circle), with feedthrough and in discrete time."""
    f = lg.left_coprime(G)
    assert lg.is_stable(f.M) and lg.is_stable(f.N)
    w = W if G.dt in (0, None) else _on_circle(G)
    M, N, Gw = _resp(f.M, w), _resp(f.N, w), _resp(ct.ss(G), w)
    np.testing.assert_allclose(np.linalg.solve(M, N), Gw, rtol=1e-8, atol=1e-10)
    MMh = M @ np.conj(np.swapaxes(M, 1, 2)) + N @ np.conj(np.swapaxes(N, 1, 2))
    np.testing.assert_allclose(MMh, np.broadcast_to(np.eye(M.shape[1]), MMh.shape),
                               atol=1e-9)


def test_left_coprime_of_stable_and_of_unfactorable_plants():
    # a stable plant keeps the paper's open-loop internal model: M̃ = I, Ñ = G_N
    stable = lg.left_coprime(ct.tf([9000.0], [1.0, 30.0, 700.0, 1000.0]))
    assert not stable.L.any() and stable.M.nstates == 0
    # an integrator the input does not reach stays on the axis: no stable residual
    hidden = ct.ss(np.diag([0.0, 1.0]), [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    with pytest.raises(lg.LinearSystemError, match="boundary"):
        lg.left_coprime(hidden)


@pytest.fixture(scope="module")
def designs():
    p = lg.load_problem(PROBLEM)
    return {m: lg.design_gimc(p, m) for m in ("lmi", "riccati", "youla")}


def test_problem_file_three_methods_agree(designs):
    """Every method's Q verified, the implementation internally stable, and the optima
    agree (LMI and Riccati to 1e-5, Youla within 1 %)."""
    ref = designs["riccati"].design.gamma_opt
    for m, g in designs.items():
        assert g.design.verified and g.loop.is_stable(), m
        assert g.design.gamma >= ref * (1 - GAMMA_RTOL), m  # no delivered norm below γ_opt
        json.dumps(g.summary())
    assert designs["lmi"].design.gamma_opt == pytest.approx(ref, rel=GAMMA_RTOL)
    assert designs["youla"].design.gamma == pytest.approx(ref, rel=1e-2)


def test_interpolation_limits_hold(designs):
    """The file's [paper] limits (‖S‖∞, ‖T‖∞ ≥ (z + p)/(z − p) = 5/3 for the RHP pole
    and zero) hold for every delivered loop: exact norms of the loops' own maps."""
    paper = lg.load_problem(PROBLEM).paper
    for m, g in designs.items():
        S = lg.hinf_norm(g.loop.maps()["yd"])
        T = lg.hinf_norm(g.loop.complementary_sensitivity())
        assert S >= paper["S_peak_lower_bound"] * (1 - 1e-9), m
        assert T >= paper["T_peak_lower_bound"] * (1 - 1e-9), m


def test_loop_maps_are_the_coprime_formulas(designs):
    """T_yd = S0 (1 − Ñ Q) and T_yr = K0 G S0 (independent of Q) on the loop's own
    realisation; the PI loop alone and the GIMC loop both internally stable."""
    g = designs["lmi"]
    G, K0 = ct.ss(g.problem.plant), ct.ss(g.problem.K0)
    N = lg.left_coprime(G).N
    S0 = ct.feedback(_static(1.0), K0 * G)
    maps = g.loop.maps()
    np.testing.assert_allclose(_resp(maps["yd"]), _resp(S0 * (1 - N * g.Q)), rtol=1e-8,
                               atol=1e-12)
    np.testing.assert_allclose(_resp(maps["yr"]), _resp(ct.feedback(K0 * G, 1)),
                               rtol=1e-8, atol=1e-12)
    assert g.tracking_deviation < 1e-8 and g.pi_loop.is_stable()
    # the reported improvement is the ratio of the two loops' disturbance responses
    imp = g.rejection_improvement_db[1.0]
    pi, gimc = (abs(_resp(lp.maps()["yd"], [1.0])[0, 0, 0]) for lp in (g.pi_loop, g.loop))
    assert imp == pytest.approx(20 * np.log10(pi / gimc), abs=1e-9)


@pytest.mark.parametrize("G, K0", [(G_SISO, ct.tf([-0.5], [1.0])),
                                   (G_MIMO, _static(np.diag([3.0, 1.0])))],
                         ids=["siso", "mimo"])
def test_closed_form_with_stable_k0_is_the_plain_optimum(G, K0):
    """With a stable K0, the closed-form GIMC design ranges over every stabilising
    controller: its optimum is the plain S/KS optimum of the same plant and weights."""
    n = ct.ss(G).noutputs
    W1 = ct.ss(ct.tf([0.5, 0.1], [1.0, 1e-3])) * _static(np.eye(n))
    W2 = _static(0.1 * np.eye(n))
    assert lg.is_stable(ct.feedback(ct.ss(G) * ct.ss(K0), _static(np.eye(n))))
    P = lg.gimc_plant(G, K0, W1, W2, None, form="closed")
    gimc = lg.hinfsyn(P, n, n, method="riccati")
    plain = lg.hinfsyn(lg.mixed_sensitivity_plant(G, W1, W2, None), n, n, method="riccati")
    assert gimc.verified and plain.verified
    assert gimc.gamma_opt == pytest.approx(plain.gamma_opt, rel=1e-7)
    loop = lg.GimcLoop(ct.ss(G), ct.ss(K0), lg.q_from_controller(gimc.controller))
    assert loop.is_stable()


def test_robust_design_on_the_unstable_plant():
    """‖W_Δ T‖∞ ≤ 1 for the file's uncertainty (0.5), closed form: met exactly by the
    gridded Youla route and by the SGC LMIs; the nominal loop is not robustly stable
    without it. The open form (Q designed on Ñ acting on d) is refused for it."""
    p = lg.load_problem(PROBLEM)
    with pytest.raises(lg.OptionError, match="form 'closed'"):
        lg.design_gimc(p, "youla", robust_stability=True)
    free = lg.design_gimc(p, "youla", form="closed")
    assert not free.robust_stability["GIMC"].holds
    for method, opts in (("youla", {"youla_program": "grid"}), ("lmi", {})):
        g = lg.design_gimc(p, method, form="closed", robust_stability=True, **opts)
        assert g.multiobjective.verified and g.loop.is_stable(), method
        assert g.robust_stability["GIMC"].peak <= 1 + BOUND_RTOL, method
        assert g.design.gamma >= free.design.gamma * (1 - 1e-2), method


def test_integral_action_spec_uses_the_factor():
    """``integral_action`` on an unstable plant: Q(0) = Ñ(0)^{-1}, so the inner factor
    1 − Ñ Q vanishes at DC."""
    p = lg.load_problem(PROBLEM)
    p = dataclasses.replace(p, design={**p.design, "youla": {"integral_action": True}})
    g = lg.design_gimc(p, "youla")
    N0 = _resp(lg.left_coprime(p.plant).N, [0.0])[0, 0, 0]
    Q0 = _resp(g.Q, [0.0])[0, 0, 0]
    assert abs(1 - N0 * Q0) < 1e-6
    assert g.design.verified and g.loop.is_stable()


def test_perturbed_plants_and_simulation(designs):
    g = designs["youla"]
    plants = lg.simulate.sample_perturbed_plants(g.problem.plant, 9, 0.5, seed=3)
    assert len(plants) == 9 and all(pp.delta_norm < 0.5 for pp in plants)
    responses, unstable = lg.simulate.monte_carlo(g.loop, g.problem.scenario, plants)
    assert len(responses) + unstable == 9
    r = g.responses["GIMC"]
    assert np.all(np.isfinite(r.Y)) and abs(r.y[-1] - 1.0) < 0.05  # PI: tracks the step


def test_cli_designs_the_unstable_problem(capsys):
    from lmi_gimc.cli import main

    assert main(["design", str(PROBLEM), "--method", "riccati"]) == 0
    out = capsys.readouterr().out
    assert "unstable_nmp_gimc" in out and "verified" in out


def test_export_writes_the_residual_factors(designs, tmp_path):
    """An unstable G_N's controller files include M̃ and Ñ (f = M y − N u): reloaded,
    M^{-1} N is the plant."""
    files = lg.export_design(designs["riccati"], tmp_path)
    names = {f.name for f in files}
    assert {"M.json", "N.json", "Q.json", "manifest.json"} <= names
    M, N = (lg.load_controller(tmp_path / f"{k}.json") for k in ("M", "N"))
    G = ct.ss(designs["riccati"].problem.plant)
    np.testing.assert_allclose(_resp(N) / _resp(M), _resp(G), rtol=1e-9)
    manifest = json.loads((tmp_path / "manifest.json").read_text(encoding="utf-8"))
    assert "f = M y − N u" in manifest["convention"] and "M" in manifest["systems"]


# --------------------------------------------------------------------------------------
# a seeded population of unstable plants
# --------------------------------------------------------------------------------------
def _unstable_plant(rng, size: int):
    """An unstable plant (one real pole in 0.1–5 rad/s; SISO sometimes with a RHP zero),
    order 2–4, with a textbook S/KS weight set."""
    order = int(rng.integers(max(2, size), 5))
    poles = [-10 ** rng.uniform(-1, 1.3) for _ in range(order - 1)] + [10 ** rng.uniform(-1, 0.7)]
    if size == 1:
        zeros = [10 ** rng.uniform(0.3, 1.3)] if rng.random() < 0.3 else []
        G = ct.ss(ct.zpk(zeros, poles, 10 ** rng.uniform(-0.5, 1)))
    else:
        A = np.diag(poles)
        G = ct.ss(A, rng.standard_normal((order, size)), rng.standard_normal((size, order)),
                  np.zeros((size, size)))
    wb = 10 ** rng.uniform(-2, 0.5)
    W1 = ct.ss(ct.tf([1 / rng.uniform(1.2, 2.5), wb], [1.0, wb * rng.choice([1e-4, 1e-2])]))
    W1 = W1 if size == 1 else ct.append(*[W1] * size)
    W2 = _static(10 ** rng.uniform(-2, 0) * np.eye(size))
    return G, W1, W2


POPULATION = [np.random.default_rng([k, 18]) for k in range(24)]


@pytest.mark.parametrize("k", range(len(POPULATION)))
def test_population_closed_form_is_a_restriction_of_the_plain_problem(k):
    """On 24 seeded unstable plants (SISO and 2×2, a third discrete): K0 is the plain
    problem's H2 controller (its H∞ one where the H2 Riccati refuses). The closed-form
    GIMC optimum is never below the plain S/KS optimum and equals it when K0 is stable
    (every stabilising controller
    is then a GIMC one); the delivered Q gives an internally stable implementation with
    ``T_yd = S0 − S0 G Q M̃``. Tolerance: the sum of the two stated accuracies plus 1e-9
    relative (both from the Riccati method, accurate to ~1e-8 here)."""
    rng = np.random.default_rng([k, 18])
    size = 1 if k % 3 else 2
    G, W1, W2 = _unstable_plant(rng, size)
    if k % 3 == 1:  # discrete time: ZOH at a fifth of the fastest time constant
        fastest = max(np.abs(ct.poles(G)).max(), np.abs(ct.poles(W1)).max())
        dt = min(0.01, 0.2 / fastest)
        G, W1, W2 = (ct.c2d(X, dt, method="zoh") for X in (G, W1, W2))
    plain = lg.hinfsyn(lg.mixed_sensitivity_plant(G, W1, W2, None), size, size,
                       method="riccati")
    try:
        K0 = lg.h2syn(lg.mixed_sensitivity_plant(G, W1, W2, None), size, size).controller
    except lg.AssumptionError:  # a weight pole at z ≈ 1: the H∞ controller instead
        K0 = plain.controller
    gimc = lg.hinfsyn(lg.gimc_plant(G, K0, W1, W2, None, form="closed"), size, size,
                      method="riccati")
    assert plain.verified and gimc.verified
    tol = plain.gamma_opt_accuracy + gimc.gamma_opt_accuracy + 1e-9 * plain.gamma_opt
    assert gimc.gamma_opt >= plain.gamma_opt - tol
    if lg.is_stable(K0):
        assert gimc.gamma_opt <= plain.gamma_opt + tol
    Q = lg.q_from_controller(gimc.controller)
    loop = lg.GimcLoop(ct.ss(G), ct.ss(K0), Q)
    assert loop.is_stable()
    # K0 from its coprime factors: every stabilising controller, stable K0 or not
    coprime = lg.hinfsyn(lg.gimc_plant(G, K0, W1, W2, None, form="closed", k0_coprime=True),
                         size, size, method="riccati")
    tol_c = plain.gamma_opt_accuracy + coprime.gamma_opt_accuracy + 1e-9 * plain.gamma_opt
    assert abs(coprime.gamma_opt - plain.gamma_opt) <= tol_c
    assert lg.GimcLoop(ct.ss(G), ct.ss(K0), lg.q_from_controller(coprime.controller),
                       k0_coprime=True).is_stable()
    M = lg.left_coprime(G).M
    S0 = ct.feedback(_static(np.eye(size)), ct.ss(G) * ct.ss(K0))
    w = np.logspace(-2, 1, 9) if G.dt in (0, None) else np.logspace(-2, 1, 9) * 0.1 / G.dt
    np.testing.assert_allclose(_resp(loop.maps()["yd"], w),
                               _resp(S0 - S0 * ct.ss(G) * Q * M, w), rtol=1e-6, atol=1e-9)


def test_disturbance_envelope_on_the_unstable_plant():
    """The envelope channel ``S0 + S0 G_N Qy M̃`` has a stable realisation for an
    unstable plant; the delivered loop's own step response meets the band."""
    p = lg.load_problem(PROBLEM)
    env = {"settling_time": 15.0, "band": 0.05, "horizon": 30.0, "n_points": 301}
    p = dataclasses.replace(p, design={**p.design, "youla": {"disturbance_envelope": env}})
    g = lg.design_gimc(p, "youla")
    assert g.design.verified and g.loop.is_stable()
    t = np.linspace(0.0, 30.0, 301)
    y = ct.step_response(g.loop.maps()["yd"], t).outputs.ravel()
    assert np.all(np.abs(y[t >= 15.0]) <= 0.05 * (1 + 1e-3))


def test_mimo_integrator_plant_summary():
    """A 2×2 plant with an integrator: M̃(0) is singular, the rejection at ω = 0 is
    undefined (null in the summary) and every other figure is finite."""
    p = lg.problem_from_dict({
        "plant": {"num": [[[1.0], [0.5]], [[0.2], [2.0]]],
                  "den": [[[1.0, 0.0], [1.0, 2.0]], [[1.0, 1.0], [1.0, 3.0]]]},
        "K0": {"diag": [3.0, 1.0]}, "W1": {"num": [0.5, 0.1], "den": [1.0, 1e-3]},
        "W2": 0.1})
    g = lg.design_gimc(p, "lmi")
    s = g.summary()
    assert s["rejection_improvement_db"]["0.0"] is None
    assert all(v is not None for k, v in s["rejection_improvement_db"].items() if k != "0.0")
    json.dumps(s)
    assert g.design.verified and g.loop.is_stable()


def test_perturbed_plants_without_stable_poles():
    plants = lg.simulate.sample_perturbed_plants(ct.tf([1.0], [1.0, -1.0]), 6, 0.5, seed=1)
    assert len(plants) == 6 and {pp.kind for pp in plants} == {"gain", "lag"}
    with pytest.raises(lg.OptionError, match="poles"):
        lg.simulate.sample_perturbed_plants(ct.tf([1.0], [1.0, -1.0]), 2, kinds=("poles",))


def test_discrete_closed_form_youla():
    """Discrete closed form with a PI K0: P12 = S0 G_N vanishes at z = 1 (K0's
    integrator), so the H2 central loop of the Youla method lands on the unit circle
    unless regularised; the design is then verified and within 1 % of the LMI optimum."""
    dt = 0.05
    G = ct.c2d(ct.ss(G_SISO), dt, method="zoh")
    K0 = ct.c2d(ct.ss(ct.tf([-0.5, -0.1], [1.0, 0.0])), dt, method="tustin")
    W1 = ct.c2d(ct.ss(ct.tf([0.5, 0.1], [1.0, 1e-5])), dt, method="tustin")
    P = lg.gimc_plant(G, K0, W1, _static(0.1), None, form="closed")
    lmi = lg.hinfsyn(P, 1, 1, method="lmi")
    youla = lg.hinfsyn(P, 1, 1, method="youla")
    assert lmi.verified and youla.verified
    assert youla.info["central_regularization"] > 0
    assert youla.gamma >= lmi.gamma_opt - lmi.gamma_opt_accuracy
    assert youla.gamma <= lmi.gamma_opt * 1.01


def _coprime_problem():
    p = lg.load_problem(PROBLEM)
    return dataclasses.replace(p, design={"form": "closed", "k0_factors": "coprime"})


def test_k0_from_its_coprime_factors():
    """``[design] k0_factors = "coprime"`` (Zhou & Ren's GIMC: ``Ṽ u = Ũ e − Q f``): the
    PI's integrator no longer restricts Q, so the closed-form optimum is the plain S/KS
    optimum (Riccati now applies: P12 has no zero at s = 0), every method's loop is
    internally stable, T_yr is still K0's, and the implemented loop's weighted maps are
    the design plant's."""
    p = _coprime_problem()
    plain = lg.hinfsyn(lg.mixed_sensitivity_plant(p.plant, p.W1, p.W2, p.W3), 1, 1,
                       method="riccati")
    w = np.logspace(-3, 2, 11)
    for m in ("riccati", "lmi", "youla"):
        g = lg.design_gimc(p, m)
        assert g.design.verified and g.loop.is_stable(), m
        assert g.tracking_deviation < 1e-8, m
        S = _resp(g.loop.maps()["yd"], w)[:, 0, 0]
        KS = _resp(g.loop.maps()["ud"], w)[:, 0, 0]
        z = np.hypot(np.abs(_resp(ct.ss(p.W1), w)[:, 0, 0] * S),
                     np.abs(_resp(ct.ss(p.W2), w)[:, 0, 0] * KS))
        Hd = _resp(lg.lft(g.design.plant, g.design.controller, 1, 1), w)[:, :, 0]
        np.testing.assert_allclose(z, np.linalg.norm(Hd, axis=1), rtol=1e-8)
        s = g.summary()
        assert s["k0_factors"] == "coprime" and s["rejection_improvement_db"]["1.0"] is not None
        json.dumps(s)
    riccati = lg.design_gimc(p, "riccati").design
    assert riccati.gamma_opt == pytest.approx(plain.gamma_opt, rel=1e-7)


def test_k0_coprime_export_and_refusals(tmp_path):
    p = _coprime_problem()
    g = lg.design_gimc(p, "riccati")
    names = {f.name for f in lg.export_design(g, tmp_path)}
    assert {"V.json", "U.json", "M.json", "N.json"} <= names
    V, U = (lg.load_controller(tmp_path / f"{k}.json") for k in ("V", "U"))
    w = np.logspace(-2, 2, 9)
    np.testing.assert_allclose(_resp(U, w) / _resp(V, w), _resp(ct.ss(p.K0), w), rtol=1e-9)
    with pytest.raises(lg.ProblemError, match="design.k0_factors"):
        lg.design_gimc(p, "lmi", form="open")
    with pytest.raises(lg.ProblemError, match="design.youla"):
        dataclasses.replace(p, design={**p.design, "youla": {"integral_action": True}})
    with pytest.raises(lg.ProblemError, match='form = "closed"'):
        dataclasses.replace(p, design={"k0_factors": "coprime"})
    with pytest.raises(lg.ProblemError, match="need a"):
        lg.problem_from_dict({"plant": {"num": [1.0], "den": [1.0, 1.0]}, "W1": 1.0,
                              "design": {"form": "closed", "k0_factors": "coprime"}})
    again = lg.problem_from_dict(p.to_dict())  # the key survives the round trip
    assert again.k0_coprime and again.with_params({}).k0_coprime
    robust = lg.design_gimc(p, "youla", robust_stability=True, youla_program="grid")
    assert robust.multiobjective.verified and robust.loop.is_stable()
    assert robust.robust_stability["GIMC"].peak <= 1 + BOUND_RTOL
    data = {"plant": {"num": [1.0], "den": [1.0, 1.0]}, "K0": 1.0, "W1": 1.0,
            "design": {"k0_factors": "left"}}
    with pytest.raises(lg.ProblemError, match="design.k0_factors"):
        lg.problem_from_dict(data)


@pytest.mark.parametrize("dt", [0, 0.02], ids=["ct", "zoh"])
def test_k0_coprime_loop_is_the_closed_form_plant(dt):
    """The implemented loop (K0 from its coprime factors) and the closed-form design plant
    close to the same S and KS for an arbitrary stable Q: 2×2 unstable plant, a diagonal
    PI K0 (unstable: its factors are not Ṽ = I), continuous and discrete (Tustin K0)."""
    G = G_MIMO if not dt else ct.c2d(G_MIMO, dt, method="zoh")
    Wi = _static(np.eye(2))
    K0 = ct.append(ct.ss(ct.tf([4.0, 2.0], [1.0, 0.0])), ct.ss(ct.tf([1.0, 0.5], [1.0, 0.0])))
    if dt:
        K0 = ct.c2d(K0, dt, method="tustin")
    assert lg.left_coprime(K0).L.any()
    Q = ct.ss(ct.tf([[[1.0], [0.5]], [[0.0], [2.0]]], [[[1.0, 1.0], [1.0, 2.0]],
                                                      [[1.0], [1.0, 3.0]]]))
    if dt:
        Q = ct.c2d(Q, dt, method="zoh")
    P = lg.gimc_plant(G, K0, Wi, Wi, None, form="closed", k0_coprime=True)
    w = W if not dt else _on_circle(G, 12)
    H = _resp(lg.lft(P, -Q, 2, 2), w)
    loop = lg.GimcLoop(ct.ss(G), ct.ss(K0), Q, k0_coprime=True)
    np.testing.assert_allclose(H[:, :2], _resp(loop.maps()["yd"], w), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(H[:, 2:4], _resp(loop.maps()["ud"], w), rtol=1e-8, atol=1e-10)
    assert loop.is_stable()


def test_marginal_central_check_keeps_a_genuine_slow_pole():
    """A leaky PI (pole at −1e-9) in the closed form: the H2 central loop's slow pole is
    genuine, not rounding, and the regular central design is kept."""
    G = ct.tf([9000.0], [1.0, 30.0, 700.0, 1000.0])
    P = lg.gimc_plant(G, ct.tf([0.5, 0.1], [1.0, 1e-9]), ct.tf([0.5, 0.1], [1.0, 1e-2]), 0.1,
                      None, form="closed")
    d = lg.hinfsyn(P, 1, 1, method="youla")
    assert d.verified and d.info["central_regularization"] == 0.0


def test_discrete_problem_analysis_stays_below_nyquist():
    """A discrete GIMC problem (dt = 0.5 s: Nyquist 6.28 rad/s) is analysed below the
    Nyquist frequency: the default grid ends there, the largest improvement is found
    below it, and the rejection at 10 rad/s (above it) is null."""
    dt = 0.5

    def tf(sys):
        t = ct.tf(ct.c2d(ct.ss(sys), dt, method="tustin"))
        return {"num": np.ravel(t.num[0][0]).tolist(), "den": np.ravel(t.den[0][0]).tolist(),
                "dt": dt}

    p = lg.problem_from_dict({"plant": tf(G_SISO), "K0": tf(ct.tf([-0.5, -0.1], [1.0, 0.0])),
                              "W1": tf(ct.tf([0.5, 0.1], [1.0, 1e-3])),
                              "W2": tf(ct.tf([0.1], [1.0])),
                              "scenario": {"horizon": 40.0, "n_points": 81,
                                           "disturbance_time": 20.0}})
    g = lg.design_gimc(p, "lmi")
    nyquist = np.pi / dt
    assert g.omega[-1] < nyquist and g.max_rejection_improvement[1] < nyquist
    s = g.summary()
    assert s["rejection_improvement_db"]["10.0"] is None
    assert s["rejection_improvement_db"]["1.0"] is not None
    assert g.design.verified and g.loop.is_stable()
