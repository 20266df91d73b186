"""The one result type: typed stats, warnings kept, standard JSON, certificates checked."""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest
from conftest import seed_plant

import lmi_gimc as lg
from lmi_gimc.population import draw_population


@pytest.mark.parametrize("method", ["riccati", "lmi"])
def test_stats_are_typed_and_match_info(method):
    d = lg.hinfsyn(seed_plant(0.1), 1, 1, method=method)
    s = d.stats
    assert isinstance(s, lg.SolveStats)
    assert s.status == d.info["status"] and s.iterations == d.info["iterations"]
    for key in ("compile_time", "solve_time", "verify_time"):
        value = getattr(s, key)
        assert value == d.info[key] and value >= 0


def test_to_dict_is_standard_json_and_carries_the_controller():
    d = lg.hinfsyn(seed_plant(0.1), 1, 1, method="riccati")
    d.gamma_opt_accuracy = math.nan  # NaN and inf must not reach the JSON text
    d.peak_frequency = math.inf
    data = d.to_dict()
    text = json.dumps(data, allow_nan=False)  # raises on NaN/inf: standard JSON only
    back = json.loads(text)
    K = back["controller"]
    A, B, C, D = (np.array(K[k], dtype=float).reshape(-1, len(K[k][0]) if K[k] else 0)
                  for k in "ABCD")
    w = np.logspace(-1, 2, 5)
    F = lg.frequency_response(ct.ss(A, B, C, D), w)
    assert np.allclose(F, lg.frequency_response(d.controller, w), rtol=1e-12, atol=0)
    assert back["gamma_exact"] == pytest.approx(d.gamma, rel=1e-15)
    assert back["gamma_opt_accuracy"] is None and back["peak_frequency"] == "inf"


def test_warnings_are_kept_on_the_design_and_still_emitted():
    # the singular seed's infimum is not attained: a backoff of 1e-6 cannot be built and
    # the LMI method delivers a higher verified level with a warning
    with pytest.warns(UserWarning) as record:
        d = lg.hinfsyn(seed_plant(None), 1, 1, method="lmi", backoff=1e-6)
    emitted = {str(w.message) for w in record}
    assert d.warnings and set(d.warnings) <= emitted
    assert d.verified

@pytest.mark.parametrize("p", [p for p in draw_population(30, 11) if p.regular][:12],
                         ids=lambda p: p.name)
def test_riccati_certificate_checks_from_the_plant(p):
    d = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="riccati")
    c = d.certificate.check(p.plant, p.nmeas, p.ncon)
    assert c.ok, c.figures
    assert c.figures["rho_over_gamma2"] < 1
    assert max(c.figures["residual_X"], c.figures["residual_Y"]) <= 1e-8


def test_a_certificate_does_not_pass_for_another_level():
    P = seed_plant(0.1)
    d = lg.hinfsyn(P, 1, 1, method="riccati")
    forged = type(d.certificate)({**d.certificate, "gamma": 0.5 * d.gamma_opt})
    c = forged.check(P, 1, 1)
    assert not c.ok  # the Riccati equations do not hold at another γ
    assert max(c.figures["residual_X"], c.figures["residual_Y"]) > 1e-8 or (
        c.figures["rho_over_gamma2"] >= 1)


@pytest.mark.parametrize("method", ["lmi", "youla"])
@pytest.mark.parametrize("dt", [None, 0.01], ids=["continuous", "discrete"])
def test_bounded_real_certificate_checks_from_the_plant(method, dt):
    P = seed_plant(0.1) if dt is None else ct.sample_system(seed_plant(0.1), dt)
    d = lg.hinfsyn(P, 1, 1, method=method)
    c = d.certificate.check(P, 1, 1)
    assert isinstance(d.certificate, lg.BoundedRealCertificate)
    assert c.ok, c.figures
    assert d.gamma < c.figures["gamma_riccati"] < c.figures["level"]
    assert c.figures["residual"] <= lg.synthesis.certificates.RESIDUAL_TOL
    assert c.figures["level"] >= d.gamma_target * (1 - 1e-12)  # the method's own claim


def test_a_bounded_real_certificate_fails_when_forged():
    P = seed_plant(0.1)
    d = lg.hinfsyn(P, 1, 1, method="lmi")
    cert = d.certificate
    below = type(cert)({**cert, "bounded_real_gamma": 0.9 * d.gamma,
                        "bounded_real_level": 0.95 * d.gamma})
    assert not below.check(P, 1, 1).ok  # X does not solve the equation at another level
    halved = type(cert)({**cert, "bounded_real_X": 0.5 * cert["bounded_real_X"]})
    assert halved.check(P, 1, 1).figures["residual"] > 1e-8
    other = seed_plant(1.0)  # another plant: the same K, a different loop
    assert not cert.check(other, 1, 1).ok
    assert cert.method_data().keys().isdisjoint(cert.KEYS)


def test_unknown_method_is_an_option_error():
    with pytest.raises(lg.OptionError, match="unknown method"):
        lg.hinfsyn(seed_plant(0.1), 1, 1, method="bogus")
    with pytest.raises(ValueError):  # OptionError is also a ValueError
        lg.hinfsyn(seed_plant(0.1), 1, 1, method="bogus")
