"""Simulation: superposed step responses, metrics, perturbed-plant sampling."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from conftest import G_N, K0

from lmi_gimc import LinearSystemError, LmiGimcError, frequency_response
from lmi_gimc.errors import OptionError
from lmi_gimc.gimc import GimcLoop
from lmi_gimc.problem import Scenario
from lmi_gimc.simulate import monte_carlo, sample_perturbed_plants, simulate

SEED_SCENARIO = Scenario(horizon=20.0, disturbance_time=10.0, disturbance_amplitude=0.5,
                         n_points=4001)


@pytest.fixture
def pi():
    return GimcLoop(ct.ss(G_N), ct.ss(K0), None)


def test_simulation_matches_forced_response(pi):
    sc = Scenario(reference_time=0.0, disturbance_time=5.0, disturbance_amplitude=0.5,
                  horizon=10.0, n_points=10001)
    resp = simulate(pi, sc)
    # independent: forced_response with the step inputs as sampled signals (first-order
    # hold smears the disturbance edge over one sample, dt = 1e-3; error O(dt))
    CL = pi.closed_loop()
    U = np.vstack([resp.r, resp.d, np.zeros_like(resp.t)])
    ref = ct.forced_response(CL, T=resp.t, U=U).outputs[0]
    assert np.max(np.abs(ref - resp.y)) < 5e-3


def test_metrics_of_pi_loop(pi):
    resp = simulate(pi, SEED_SCENARIO)
    m = resp.metrics
    # integral action: zero steady-state error after both steps
    assert m["steady_state_error"] < 1e-6
    # an output disturbance step of 0.5 appears undiminished at first (strictly proper loop)
    assert m["disturbance_peak"] == pytest.approx(0.5, rel=1e-6)
    assert 0 <= m["overshoot_percent"] < 20
    assert 0 < m["settling_time"] < 5


def test_gimc_nominal_tracking_equals_pi(pi):
    Q = ct.ss(ct.tf([2.0, 3.0], [1.0, 5.0, 6.0]))
    sc = Scenario(horizon=20.0)  # no disturbance
    a = simulate(pi, sc)
    b = simulate(GimcLoop(pi.G_N, pi.K0, Q), sc)
    assert np.max(np.abs(a.y - b.y)) < 1e-9


@pytest.mark.slycot  # G_N(1 + Δ) is realised by python-control (slycot's TD04AD when present)
def test_sampled_plants_respect_bound():
    plants = sample_perturbed_plants(G_N, 9, bound=0.5, seed=1)
    assert {p.kind for p in plants} == {"gain", "lag", "poles"}
    w = np.concatenate([[0.0], np.logspace(-4, 5, 20001)])
    gn = frequency_response(G_N, w)[:, 0, 0]
    for p in plants:
        # independent of the sampler's own Δ: |G/G_N − 1| on a dense grid is a lower bound
        # of ‖Δ‖∞ that gets within 1e-3 of it (the peaks of these Δ are smooth)
        rel = np.abs(frequency_response(p.G, w)[:, 0, 0] / gn - 1)
        assert rel.max() <= p.delta_norm * (1 + 1e-9)
        assert rel.max() >= p.delta_norm * (1 - 1e-3)
        assert p.delta_norm < 0.5


@pytest.mark.parametrize("kwargs, error, fragment", [
    ({"G_N": ct.tf([[[1.0]], [[1.0]]], [[[1.0, 1.0]], [[1.0, 2.0]]])}, LinearSystemError,
     "SISO plants; G_N is 2x1"),
    ({"n": -1}, OptionError, "n must be"),
    ({"bound": 0.0}, OptionError, "bound must be"),
    ({"kinds": ("gain", "drift")}, OptionError, "kinds must be"),
    ({"kinds": ()}, OptionError, "kinds must be"),
])
def test_sampled_plants_refuse_bad_arguments(kwargs, error, fragment):
    args = {"G_N": G_N, "n": 3, **kwargs}
    with pytest.raises(error, match=fragment) as info:
        sample_perturbed_plants(args.pop("G_N"), args.pop("n"), **args)
    assert isinstance(info.value, LmiGimcError)
    assert "SystemError_" not in str(info.value)


def test_monte_carlo_counts(pi):
    plants = sample_perturbed_plants(G_N, 6, bound=0.9, seed=2)
    sc = Scenario(horizon=20.0, disturbance_time=10.0, n_points=501)
    responses, unstable = monte_carlo(pi, sc, plants)
    assert len(responses) + unstable == 6
    assert unstable == 0  # ‖T0‖∞ = 1 and ‖Δ‖∞ < 0.9: small gain guarantees stability


def test_input_disturbance_and_noise(pi):
    sc = Scenario(horizon=20.0, disturbance_time=10.0, disturbance_amplitude=0.1,
                  disturbance_at="input", n_points=2001)
    resp = simulate(pi, sc)
    # an input step reaches y through G_N: DC gain 9 → peak deviation below 0.9, and the
    # integrator removes it
    assert 0 < resp.metrics["disturbance_peak"] < 0.9
    assert resp.metrics["steady_state_error"] < 1e-4
    noisy = simulate(pi, Scenario(horizon=5.0, noise_std=0.01, n_points=1001), seed=3)
    clean = simulate(pi, Scenario(horizon=5.0, n_points=1001))
    dev = np.std(noisy.y - clean.y)
    assert 0 < dev < 0.05  # the noise shows, attenuated by the loop, and is reproducible
    again = simulate(pi, Scenario(horizon=5.0, noise_std=0.01, n_points=1001), seed=3)
    assert np.array_equal(noisy.y, again.y)


# -- exact step responses (systems.step_responses) -----------------------------------------
def _random_stable(n, m, p, seed, dt=0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    if dt:
        A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    else:
        A -= (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), \
        rng.standard_normal((p, m))


@pytest.mark.parametrize("seed", range(4))
def test_step_responses_match_control(seed):
    # independent references: control.step_response (scipy's ZOH discretisation, one input
    # at a time) on a uniform grid from 0, and the closed form
    # y(t) = C A^-1 (e^{At} - I) B + D on offset and nonuniform grids. All are exact for a
    # step, so they agree to rounding: 1e-9 relative to the response's size covers the
    # exponentials' ~1e-13 and 2000 recurrences.
    import scipy.linalg as sla

    from lmi_gimc.systems import step_responses

    A, B, C, D = _random_stable(7, 3, 2, seed)
    t = np.linspace(0.0, 8.0, 2001)
    ours = step_responses(A, B, C, D, 0, t)
    ref = np.asarray(ct.step_response(ct.ss(A, B, C, D), T=t, squeeze=False).outputs)
    assert ours.shape == (t.size, 2, 3)
    assert np.max(np.abs(np.moveaxis(ours, 0, -1) - ref)) < 1e-9 * np.max(np.abs(ref))
    for t in (np.linspace(0.5, 3.0, 37), np.sort(np.random.default_rng(seed).uniform(0, 5, 300))):
        ours = step_responses(A, B, C, D, 0, t)
        ref = np.array([C @ np.linalg.solve(A, (sla.expm(A * ti) - np.eye(7)) @ B) + D
                        for ti in t])
        assert np.max(np.abs(ours - ref)) < 1e-9 * np.max(np.abs(ref))


def test_step_responses_picosecond_grid_is_not_uniform():
    # a nonuniform grid whose spacings are all below 1e-12 s (an absolute uniformity
    # threshold would take it for uniform and use the mean step); closed form 1 − exp(−1e12 t)
    from lmi_gimc.systems import step_responses

    t = np.array([0.0, 1e-13, 2e-13, 1e-12])
    y = step_responses([[-1e12]], [[1e12]], [[1.0]], [[0.0]], 0, t)[:, 0, 0]
    assert np.allclose(y, 1 - np.exp(-1e12 * t), rtol=1e-12, atol=0)


def test_step_responses_discrete_and_static():
    from lmi_gimc.systems import step_responses

    A, B, C, D = _random_stable(5, 2, 3, 7, dt=0.1)
    t = np.arange(0, 301) * 0.1
    ours = step_responses(A, B, C, D, 0.1, t)
    ref = np.asarray(ct.step_response(ct.ss(A, B, C, D, 0.1), T=t, squeeze=False).outputs)
    assert np.max(np.abs(np.moveaxis(ours, 0, -1) - ref)) < 1e-10 * np.max(np.abs(ref))
    # a closed form: x[k] = sum_{j<k} A^j B, so the final value tends to C (I - A)^-1 B + D
    dc = C @ np.linalg.solve(np.eye(5) - A, B) + D
    long = step_responses(A, B, C, D, 0.1, [0.0, 1000.0])
    assert np.allclose(long[1], dc, rtol=1e-9, atol=1e-12)
    static = step_responses(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((3, 0)), D, 0,
                            [0.0, 1.0])
    assert np.array_equal(static, np.broadcast_to(D, (2, 3, 2)))
    with pytest.raises(LinearSystemError, match="multiples of dt"):
        step_responses(A, B, C, D, 0.1, [0.05])
    with pytest.raises(LinearSystemError, match="nondecreasing"):
        step_responses(A, B, C, D, 0, [1.0, 0.5])
