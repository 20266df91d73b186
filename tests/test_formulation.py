"""Generalized plants: augw equivalence, minimality, and the GIMC Q-design maps."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from conftest import G_N, K0, W1, W3

from lmi_gimc import (
    LinearSystemError,
    frequency_response,
    gimc_plant,
    lft,
    mixed_sensitivity_plant,
    q_from_controller,
)

W = np.logspace(-3, 4, 400)
# Frequency responses are compared entrywise, relative to the largest entry: two
# realisations of the same transfer matrix differ only by rounding (~1e-12 here).
RTOL = 1e-9


def close(A, B, rtol=RTOL):
    return np.max(np.abs(A - B)) <= rtol * max(1.0, np.max(np.abs(B)))


@pytest.mark.parametrize(
    "weights",
    [(W1, None, W3), (W1, ct.tf(0.1, 1), W3), (W1, ct.tf(0.1, 1), None),
     (None, ct.tf([1, 1], [0.01, 1]), W3), (W1, None, None)],
)
def test_seed_matches_augw(weights):
    P = mixed_sensitivity_plant(G_N, *weights)
    Pa = ct.augw(G_N, *weights)
    assert P.ninputs == Pa.ninputs and P.noutputs == Pa.noutputs
    assert close(frequency_response(P, W), frequency_response(Pa, W))
    # minimal: the plant's 3 states once, plus the weights' states
    n_weights = sum(ct.ss(w).nstates for w in weights if w is not None)
    assert P.nstates == 3 + n_weights


def test_mimo_matches_augw():
    np.random.seed(1)
    G = ct.rss(4, 2, 2)
    W2 = ct.tf([0.1, 1], [0.001, 1])
    P = mixed_sensitivity_plant(G, W1, W2, W3)
    Pa = ct.augw(G, W1, W2, W3)
    assert close(frequency_response(P, W), frequency_response(Pa, W))
    assert P.nstates == 4 + 2 * (2 + 1 + 1)


def test_mixed_sensitivity_closed_loop_is_weighted_sensitivities():
    # u = K y with y = e = w − G u: K acts as an ordinary negative-feedback controller
    K = ct.tf([2.0, 1.0], [1.0, 0.1])
    P = mixed_sensitivity_plant(G_N, W1, ct.tf(0.1, 1), W3)
    CL = lft(P, ct.ss(K), 1, 1)
    Kn = K
    S = 1 / (1 + G_N * Kn)
    expect = np.stack([frequency_response(W1 * S, W)[:, 0, 0],
                       frequency_response(0.1 * Kn * S, W)[:, 0, 0],
                       frequency_response(W3 * G_N * Kn * S, W)[:, 0, 0]], axis=1)
    got = frequency_response(CL, W)[:, :, 0]
    assert close(np.abs(got), np.abs(expect))


def _q():
    return ct.ss(ct.tf([2.0, 3.0], [1.0, 5.0, 6.0]))


def test_gimc_open_form_maps():
    Q = _q()
    P = gimc_plant(G_N, K0, W1, ct.tf(0.1, 1), W3, form="open")
    CL = lft(P, -Q, 1, 1)  # Q = −K
    got = frequency_response(CL, W)[:, :, 0]
    expect = np.stack([frequency_response(W1 * (1 - G_N * Q), W)[:, 0, 0],
                       frequency_response(-0.1 * Q, W)[:, 0, 0],
                       frequency_response(W3 * G_N * Q, W)[:, 0, 0]], axis=1)
    assert close(got, expect)
    assert P.nstates == 3 + 2 + 1  # G_N once, W1, W3


def test_gimc_closed_form_maps():
    Q = _q()
    P = gimc_plant(G_N, K0, W1, ct.tf(0.1, 1), W3, form="closed")
    CL = lft(P, -Q, 1, 1)
    S0 = ct.feedback(1, K0 * G_N)
    got = frequency_response(CL, W)[:, :, 0]
    expect = np.stack([frequency_response(W1 * S0 * (1 - G_N * Q), W)[:, 0, 0],
                       frequency_response(0.1 * S0 * (K0 + Q), W)[:, 0, 0],
                       frequency_response(W3 * S0 * G_N * (K0 + Q), W)[:, 0, 0]], axis=1)
    assert close(np.abs(got), np.abs(expect))


def test_gimc_residual_does_not_depend_on_inner_control():
    P = gimc_plant(G_N, K0, W1, None, W3, form="closed")
    H = frequency_response(P, W)
    assert np.max(np.abs(H[:, -1, -1])) == 0.0  # P22 = 0 exactly
    assert close(H[:, -1, 0], np.ones(len(W)))  # f = d


def test_q_from_controller_sign():
    Q = _q()
    assert close(frequency_response(q_from_controller(-Q), W), frequency_response(Q, W))


def test_gimc_plant_checks_its_plant_and_weights():
    unstable = ct.tf([1], [1, -1])
    # an unstable G_N needs, in the closed form, a K0 that stabilises it
    with pytest.raises(LinearSystemError, match="does not stabilise"):
        gimc_plant(unstable, K0, W1, None, W3, form="closed")
    with pytest.raises(LinearSystemError, match="needs the K0"):
        gimc_plant(unstable, None, W1, None, W3, form="closed")
    # an unstable mode the output does not see: no stable residual
    hidden = ct.ss(np.diag([1.0, -1.0]), [[1.0], [1.0]], [[0.0, 1.0]], [[0.0]])
    with pytest.raises(LinearSystemError, match="output does not see"):
        gimc_plant(hidden, K0, W1, None, W3)
    with pytest.raises(LinearSystemError, match="at least one"):
        gimc_plant(G_N, K0)
    with pytest.raises(LinearSystemError, match="form"):
        gimc_plant(G_N, K0, W1, form="half-open")
    with pytest.raises(LinearSystemError, match="W1"):
        mixed_sensitivity_plant(G_N, ct.rss(2, 2, 2))


def test_balance_plant_keeps_the_problem():
    # non-square [[A, B], [C, 0]] (3 outputs, 2 inputs) used to break matrix_balance
    from lmi_gimc.systems import balance_plant

    P = mixed_sensitivity_plant(G_N, W1, None, W3)
    Ps, Su, Sy = balance_plant(P, 1, 1)
    H, Hs = frequency_response(P, W), frequency_response(Ps, W)
    # (w -> z) unchanged; u and y channels scaled by the returned diagonal factors
    assert close(Hs[:, :2, :1], H[:, :2, :1])
    assert close(Hs[:, :2, 1:], H[:, :2, 1:] * Su[0, 0])
    assert close(Hs[:, 2:, :1], Sy[0, 0] * H[:, 2:, :1])


def test_tf_conversion_does_not_need_slycot():
    # MIMO transfer matrices are realised without slycot, minimally and identically
    # whether or not slycot is installed (designs must not depend on an optional package)
    from lmi_gimc.systems import tf_to_statespace

    G = ct.tf([[[87.8], [-86.4]], [[108.2], [-109.6]]],
              [[[75.0, 1.0], [75.0, 1.0]], [[75.0, 1.0], [75.0, 1.0]]])
    S = tf_to_statespace(G)
    assert S.nstates == 2  # a common first-order denominator: 4 entries, 2 states
    w = np.logspace(-4, 1, 50)
    assert close(frequency_response(S, w), frequency_response(G, w))
