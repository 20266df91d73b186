"""GIMC loop: the maps the paper derives, robust stability by small gain, sampled plants."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from conftest import G_N, K0

from lmi_gimc import frequency_response, hinf_norm
from lmi_gimc.gimc import GimcLoop, disturbance_rejection_db, robust_stability
from lmi_gimc.simulate import sample_perturbed_plants

W = np.logspace(-3, 4, 500)
# Realisations of the same map agree to rounding; 1e-9 relative to the largest value leaves
# several orders of magnitude over double-precision rounding on these small loops.
RTOL = 1e-9
Q_TEST = ct.ss(ct.tf([2.0, 3.0], [1.0, 5.0, 6.0]))
S0 = ct.feedback(1, K0 * G_N)


def fr(sys):
    return frequency_response(sys, W)[:, 0, 0]


def assert_same(a, b):
    assert np.max(np.abs(a - b)) <= RTOL * max(1.0, np.max(np.abs(b)))


@pytest.fixture
def loop():
    return GimcLoop(ct.ss(G_N), ct.ss(K0), Q_TEST)


def test_nominal_reference_map_equals_pi_loop(loop):
    pi = GimcLoop(ct.ss(G_N), ct.ss(K0), None)
    assert_same(fr(loop.maps()["yr"]), fr(pi.maps()["yr"]))
    assert_same(fr(loop.maps()["yr"]), fr(K0 * G_N * S0))


def test_nominal_disturbance_map_is_S0_times_one_minus_GQ(loop):
    assert_same(fr(loop.maps()["yd"]), fr(S0 * (1 - G_N * Q_TEST)))
    assert_same(fr(loop.maps()["ud"]), -fr(S0 * (K0 + Q_TEST)))
    assert_same(fr(loop.maps()["ur"]), fr(K0 * S0))


def test_perturbed_maps_follow_paper_eqs_6_and_7(loop):
    G = ct.tf([9000 * 1.3], [1.0, 25.0, 700.0, 1000.0])
    den = 1 + K0 * G + (G - G_N) * Q_TEST
    maps = loop.maps(ct.ss(G))
    assert_same(fr(maps["yr"]), fr(K0 * G / den))
    assert_same(fr(maps["yd"]), fr((1 - G_N * Q_TEST) / den))


def test_residual_is_disturbance_at_nominal(loop):
    CL = loop.closed_loop()
    H = frequency_response(CL, W)
    f_row = 2  # outputs [y, u, f]
    assert np.max(np.abs(H[:, f_row, 0])) <= 1e-10  # f does not see r
    assert_same(H[:, f_row, 1], np.ones(len(W)))


def test_complementary_sensitivity(loop):
    assert_same(fr(loop.complementary_sensitivity()), fr(S0 * G_N * (K0 + Q_TEST)))


def test_disturbance_rejection_improvement(loop):
    pi = GimcLoop(ct.ss(G_N), ct.ss(K0), None)
    gain = disturbance_rejection_db(pi, W) - disturbance_rejection_db(loop, W)
    assert_same(gain, -20 * np.log10(np.abs(fr(1 - G_N * Q_TEST))))


def test_robust_stability_value_and_samples():
    # PI alone: ‖T0‖∞ = 1 (integral action: T0(0) = 1 and no resonance above it)
    pi = GimcLoop(ct.ss(G_N), ct.ss(K0), None)
    rs = robust_stability(pi, bound=1.0)
    assert rs.peak == pytest.approx(hinf_norm(ct.feedback(K0 * G_N, 1)), rel=1e-12)
    # A small Q keeps the loop robustly stable for a smaller uncertainty; every sampled
    # plant inside the certified ball must give a stable closed loop (small-gain theorem).
    loop = GimcLoop(ct.ss(G_N), ct.ss(K0), 0.2 * Q_TEST)
    rs = robust_stability(loop, bound=1.0)
    radius = rs.margin  # certified ‖Δ‖∞ < 1/‖T‖∞
    plants = sample_perturbed_plants(G_N, 30, bound=radius, seed=4)
    assert len(plants) == 30
    assert all(p.delta_norm < radius for p in plants)
    assert all(loop.is_stable(p.G) for p in plants)


def test_robust_stability_with_weight_uses_weighted_peak(loop):
    Wd = ct.tf([1.0, 1.0], [0.1, 10.0])
    rs = robust_stability(loop, weight=Wd)
    assert rs.peak == pytest.approx(hinf_norm(loop.complementary_sensitivity() * ct.ss(Wd)),
                                    rel=1e-12)
    assert rs.holds == (rs.peak <= 1)


def test_robust_stability_scales_the_weight_by_the_bound(loop):
    # W_Δ = bound · weight, the convention of gimc_robust.uncertainty_weight
    Wd = ct.tf([1.0, 1.0], [0.1, 10.0])
    one = robust_stability(loop, weight=Wd)
    two = robust_stability(loop, weight=Wd, bound=2.5)
    assert two.peak == pytest.approx(2.5 * one.peak, rel=1e-9)
    assert two.margin == pytest.approx(one.margin / 2.5, rel=1e-9)
