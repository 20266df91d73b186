"""Tests of lmi_gimc.problem: loading, validation, parameters, round trips."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lmi_gimc.errors import ProblemError
from lmi_gimc.problem import (
    PARAMETERS,
    Problem,
    Scenario,
    SweepAxis,
    UncertaintySpec,
    load_problem,
    problem_from_dict,
)

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
SEED = PROBLEMS / "hydraulic_actuator.toml"
PROBLEM_FILES = sorted(PROBLEMS.glob("*.toml"))
SEED_TEXT = SEED.read_text()

HYP = settings(max_examples=200, deadline=None,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def seed_dict() -> dict:
    return tomllib.loads(SEED_TEXT)


def base(**extra) -> dict:
    """A minimal valid problem (the seed plant) plus extra keys."""
    data = {"plant": {"num": [9000.0], "den": [1.0, 30.0, 700.0, 1000.0]}}
    data.update(extra)
    return data


def freq(tf, w):
    """Frequency response as an array (len(w), ny, nu)."""
    r = np.asarray(tf(1j * np.asarray(w)))
    if r.ndim == 1:
        r = r[:, None, None]
    else:
        r = np.moveaxis(r, -1, 0)
    return r


def siso_value(tf, s):
    num = np.asarray(tf.num[0][0], float)
    den = np.asarray(tf.den[0][0], float)
    return np.polyval(num, s) / np.polyval(den, s)


def expect_error(data, key, *fragments, file=None):
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, file=file)
    err = info.value
    assert err.key == key, f"key {err.key!r} != {key!r}: {err}"
    for frag in fragments:
        assert frag in str(err), f"{frag!r} not in {err}"
    return err


# --------------------------------------------------------------------------------------
# the problem files
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", PROBLEM_FILES, ids=lambda p: p.name)
def test_every_problem_file_loads(path):
    p = load_problem(path)
    assert isinstance(p, Problem)
    assert p.path == str(path)
    assert p.source.strip(), "every problem states its source"
    assert p.paper, "every problem records reported values"
    # round trip through plain data and pickle
    q = problem_from_dict(p.to_dict(), file=p.path)
    r = pickle.loads(pickle.dumps(p))
    w = np.logspace(-3, 3, 50)
    for other in (q, r):
        assert other.name == p.name
        for key in ("plant", "K0", "W1", "W2", "W3"):
            a, b = getattr(p, key), getattr(other, key)
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(freq(a, w), freq(b, w))
        assert other.sweep == p.sweep
        assert other.scenario == p.scenario
        assert other.paper == p.paper


def test_at_least_three_problem_files():
    assert SEED in PROBLEM_FILES
    assert len(PROBLEM_FILES) >= 3


def test_seed_values():
    p = load_problem(SEED)
    assert p.is_siso and p.ny == 1 and p.nu == 1 and p.dt == 0
    assert siso_value(p.plant, 0.0) == pytest.approx(9.0)
    # K0 = 0.6458 (s + 1.516)/s: pole at 0, zero at -1.516
    np.testing.assert_allclose(np.asarray(p.K0.den[0][0], float), [1.0, 0.0])
    np.testing.assert_allclose(np.asarray(p.K0.num[0][0], float), [0.6458, 0.6458 * 1.516])
    assert p.param_value("K0.zero") == pytest.approx(1.516)
    assert abs(siso_value(p.W1, 0.0)) == pytest.approx(100.0)
    assert p.param_value("W1.hf_gain") == pytest.approx(0.1111)
    assert p.param_value("W3.corner") == pytest.approx(math.sqrt(10 * 300), rel=1e-9)
    assert p.W2 is None
    assert p.require_stable_plant is False
    assert p.uncertainty == UncertaintySpec(kind="multiplicative", bound=1.0, weight=None)
    sc = p.scenario
    assert (sc.reference_time, sc.reference_amplitude) == (0.0, 1.0)
    assert (sc.disturbance_time, sc.disturbance_amplitude, sc.horizon) == (10.0, 0.5, 20.0)
    assert sc.disturbance_at == "output"
    assert p.paper["gamma"] == 0.9593
    assert p.paper["disturbance_rejection_db"] == 50
    assert p.paper["Q_order"] == 8
    assert len(p.paper["Q_num"]) == 8 and len(p.paper["Q_den"]) == 9
    assert p.design["form"] == "open"
    axes = {a.param: a for a in p.sweep}
    np.testing.assert_allclose(axes["W1.dc_gain"].values, [10, 10**1.5, 100, 10**2.5, 1000])
    assert axes["W1.dc_gain"].scale == "log"
    assert "W3.corner" in axes
    assert len(p.sweep_points()) == 5 * len(axes["W3.corner"].values)


def test_literature_values():
    siso = load_problem(PROBLEMS / "sp_example_2_11_siso.toml")
    assert siso.K0 is None and siso.require_stable_plant is False
    assert siso_value(siso.plant, 0.0) == pytest.approx(200.0)
    assert siso.paper["gamma"] == 1.37
    mimo = load_problem(PROBLEMS / "sp_example_3_8_mimo.toml")
    assert (mimo.ny, mimo.nu) == (2, 2)
    np.testing.assert_allclose(freq(mimo.plant, [0.0])[0], [[1, 1], [1, 2]])
    assert mimo.paper["gamma"] == 2.80
    dist = load_problem(PROBLEMS / "sp_distillation_lv.toml")
    g0 = freq(dist.plant, [0.0])[0].real
    sigma = np.linalg.svd(g0, compute_uv=False)
    np.testing.assert_allclose(sigma, dist.paper["sigma_G0"], rtol=2e-3)
    # inverse-based controller: L = G K0 = 0.7/s I
    w = np.array([0.01, 0.1, 1.0])
    L = freq(dist.plant, w) @ freq(dist.K0, w)
    np.testing.assert_allclose(L, (0.7 / (1j * w))[:, None, None] * np.eye(2), rtol=1e-9,
                               atol=1e-9)


# --------------------------------------------------------------------------------------
# error cases
# --------------------------------------------------------------------------------------


def test_toml_syntax_error(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[plant\nnum = [1]\n")
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert info.value.file == str(f)
    assert "TOML syntax error" in str(info.value) and str(f) in str(info.value)


def test_missing_file_and_bad_encoding(tmp_path):
    with pytest.raises(ProblemError, match="cannot read"):
        load_problem(tmp_path / "absent.toml")
    f = tmp_path / "latin1.toml"
    f.write_bytes(b"name = '\xff'\n")
    with pytest.raises(ProblemError, match="UTF-8"):
        load_problem(f)


def test_error_names_file(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[plant]\nnum = [1.0]\nden = [1.0, 1.0]\n[W1]\nnum = [1.0]\ndem = [1.0, 1.0]\n")
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    err = info.value
    assert err.file == str(f) and err.key == "W1.dem"
    assert str(f) in str(err) and "[W1.dem]" in str(err)


def test_missing_plant():
    expect_error({}, "plant", "missing required key 'plant'")
    expect_error({"W1": 1.0}, "plant", "missing")


def test_typo_did_you_mean():
    expect_error(base(W1={"num": [1.0], "dem": [1.0, 1.0]}), "W1.dem",
                 "unknown key 'dem'", "did you mean 'den'?")
    expect_error(base(k0=1.0), "k0", "did you mean 'K0'?")
    expect_error(base(scenario={"horizn": 1.0}), "scenario.horizn", "did you mean 'horizon'?")
    expect_error(base(uncertainty={"bund": 1.0}), "uncertainty.bund", "did you mean 'bound'?")
    expect_error(base(sweep=[{"parm": "W1.scale", "values": [1.0]}]), "sweep[0].parm",
                 "did you mean 'param'?")


@pytest.mark.parametrize("bad, fragment", [
    ("x", "got a string"),
    (float("nan"), "finite"),
    (float("inf"), "finite"),
    (True, "boolean"),
    ([1.0], "got a list"),
    ({"a": 1}, "got a table"),
    (10**400, "not a finite number"),
])
def test_non_numeric_coefficients(bad, fragment):
    expect_error(base(W1={"num": [1.0, bad], "den": [1.0, 1.0]}), "W1.num",
                 "coefficient 1", fragment)
    expect_error(base(W3={"num": [1.0], "den": [1.0, bad]}), "W3.den", fragment)


def test_bool_as_number_elsewhere():
    expect_error(base(W2=True), "W2", "got a boolean")
    expect_error(base(scenario={"horizon": True}), "scenario.horizon", "boolean")
    expect_error(base(K0={"zeros": [], "poles": [0.0], "gain": False}), "K0.gain", "boolean")


def test_zero_denominator():
    expect_error(base(W1={"num": [1.0], "den": [0.0, 0.0]}), "W1.den", "denominator is zero")
    expect_error(base(W1={"num": [1.0], "den": [0]}), "W1.den", "zero")
    expect_error({"plant": {"num": [[[1.0]]], "den": [[[0.0]]]}}, "plant.den", "zero")


def test_empty_coefficients():
    expect_error(base(W1={"num": [], "den": [1.0]}), "W1.num", "empty")


def test_improper():
    expect_error(base(W1={"num": [1.0, 0.0, 0.0], "den": [1.0, 1.0]}), "W1",
                 "improper", "weights must be proper")
    expect_error(base(K0={"num": [1.0, 1.0], "den": [1.0]}), "K0", "improper",
                 "the controller K0 must be proper")
    expect_error({"plant": {"num": [1.0, 0.0], "den": [1.0]}}, "plant", "improper")


def test_unstable_weight():
    expect_error(base(W1={"num": [1.0], "den": [1.0, -1.0]}), "W1", "unstable",
                 "weights must be stable")
    expect_error(base(W1={"num": [1.0], "den": [1.0, 0.0]}), "W1", "unstable")  # integrator
    expect_error(base(W3={"zeros": [], "poles": [[0.0, 1.0], [0.0, -1.0]]}), "W3",
                 "unstable")
    expect_error(base(uncertainty={"weight": {"num": [1.0], "den": [1.0, -2.0]}}),
                 "uncertainty.weight", "unstable")


def test_zero_weight():
    expect_error(base(W2=0.0), "W2", "identically zero")


def test_unstable_plant_with_k0():
    unstable = {"num": [1.0], "den": [1.0, -1.0]}
    # GIMC takes an unstable plant (coprime residual) when K0 stabilises it
    p = problem_from_dict({"plant": unstable, "K0": 10.0})
    assert p.K0 is not None and p.require_stable_plant is False
    expect_error({"plant": unstable, "K0": 0.5}, "K0", "does not stabilise")
    p = problem_from_dict({"plant": unstable, "W1": 1.0})
    assert p.require_stable_plant is False
    # the check on demand
    expect_error({"plant": unstable, "K0": 10.0, "require_stable_plant": True}, "plant",
                 "unstable", "require_stable_plant")
    expect_error({"plant": unstable, "require_stable_plant": True}, "plant", "unstable")


def test_k0_not_stabilising():
    err = expect_error(base(K0=-10), "K0", "does not stabilise the plant",
                       "closed-loop poles")
    assert "left half-plane" in err.cause
    # a too large gain destabilises the seed loop too
    expect_error(base(K0=100.0), "K0", "does not stabilise")
    # an integrator alone with an unstable pole-zero cancellation
    expect_error({"plant": {"num": [1.0, -1.0], "den": [1.0, 2.0, 1.0]},
                  "K0": {"num": [1.0], "den": [1.0, -1.0]}, "require_stable_plant": False},
                 "K0", "does not stabilise")


def test_k0_ill_posed():
    expect_error({"plant": 1.0, "K0": -1.0}, "K0", "ill-posed")
    expect_error({"plant": {"diag": [1.0, 2.0]}, "K0": {"diag": [-1.0, 0.1]}}, "K0",
                 "ill-posed")


def test_k0_mimo_not_stabilising():
    data = tomllib.loads((PROBLEMS / "sp_distillation_lv.toml").read_text())
    problem_from_dict(data)
    for row in data["K0"]["matrix"]:
        for cell in row:
            cell["num"] = [-c for c in cell["num"]]
    expect_error(data, "K0", "does not stabilise")


def test_wrong_types():
    expect_error({"plant": "abc"}, "plant", "expected a transfer function", "got a string")
    expect_error({"plant": [1.0, 2.0]}, "plant", "matrix = ")
    expect_error(base(scenario=3), "scenario", "expected a table")
    expect_error(base(uncertainty="big"), "uncertainty", "expected a table")
    expect_error(base(sweep={"param": "W1.scale"}), "sweep", "array of tables")
    expect_error(base(sweep=[3]), "sweep[0]", "expected a table")
    expect_error(base(name=3), "name", "expected a string")
    expect_error(base(paper=[1]), "paper", "expected a table")
    expect_error(base(require_stable_plant="yes"), "require_stable_plant", "true or false")
    expect_error(["plant"], None, "must be a table")
    expect_error(base(W1={"num": [1.0], "den": [1.0, 1.0], "zeros": []}), "W1", "mixes")
    expect_error(base(W1={"num": [1.0]}), "W1.den", "missing")
    expect_error(base(W1={"dt": 0.0}), "W1", "missing num/den")


def test_complex_roots():
    ok = problem_from_dict(base(W3={"zeros": [[-1.0, 2.0], [-1.0, -2.0]],
                                    "poles": [-5.0, -5.0], "gain": 2.0}))
    np.testing.assert_allclose(np.asarray(ok.W3.num[0][0], float), [2.0, 4.0, 10.0])
    expect_error(base(W3={"zeros": [[-1.0, 2.0]], "poles": [-5.0, -5.0]}), "W3.zeros",
                 "no conjugate")
    expect_error(base(W3={"zeros": ["-1+2j", "-1-2j"], "poles": [-5.0, -5.0]}), "W3.zeros",
                 "[re, im] pairs", "not strings")
    expect_error(base(W3={"zeros": [[-1.0, 2.0, 3.0]], "poles": [-5.0]}), "W3.zeros", "pair")


def test_sizes():
    expect_error(base(W1={"diag": [1.0, 1.0]}), "W1", "must be SISO or ny x ny")
    mimo = {"num": [[[1.0], [1.0]], [[2.0, 1.0], [2.0]]], "den": [0.2, 1.2, 1.0]}
    expect_error({"plant": mimo, "W2": {"diag": [1.0, 1.0, 1.0]}}, "W2", "nu x nu")
    expect_error({"plant": mimo, "K0": 1.0}, "K0", "must be nu x ny = 2x2")
    expect_error({"plant": mimo, "W1": {"matrix": [[1.0, 0.0], [0.0]]}}, "W1.matrix[1]",
                 "has 1 entries")
    expect_error({"plant": {"num": [[[1.0], [1.0]]], "den": [[[1.0, 1.0]]]}}, "plant.den",
                 "1x1 but num is 1x2")
    p = problem_from_dict({"plant": mimo, "W1": 2.0, "W2": {"diag": [1.0, 3.0]}})
    assert (p.W1.noutputs, p.W2.noutputs) == (1, 2)


def test_scenario_errors():
    expect_error(base(scenario={"horizon": -1.0}), "scenario.horizon", "must be > 0")
    expect_error(base(scenario={"horizon": 0.0}), "scenario.horizon", "must be > 0")
    expect_error(base(scenario={"horizon": 10.0, "disturbance_time": 12.0}),
                 "scenario.disturbance_time", "beyond the horizon")
    expect_error(base(scenario={"horizon": 10.0, "reference_time": -1.0}),
                 "scenario.reference_time", "negative")
    expect_error(base(scenario={"disturbance_amplitude": 1.0}),
                 "scenario.disturbance_amplitude", "without disturbance_time")
    expect_error(base(scenario={"n_points": 1}), "scenario.n_points", "between 2")
    expect_error(base(scenario={"n_points": 2.5}), "scenario.n_points", "integer")
    expect_error(base(scenario={"noise_std": -0.1}), "scenario.noise_std", ">= 0")
    expect_error(base(scenario={"reference_amplitude": [1.0, 2.0]}),
                 "scenario.reference_amplitude", "expected 1")
    expect_error(base(scenario={"disturbance_at": "inptu"}), "scenario.disturbance_at",
                 "did you mean 'input'?")


def test_uncertainty_errors():
    expect_error(base(uncertainty={}), "uncertainty", "bound")
    expect_error(base(uncertainty={"bound": -1.0}), "uncertainty.bound", "> 0")
    expect_error(base(uncertainty={"kind": "additive", "bound": 1.0}), "uncertainty.kind",
                 "must be one of")
    p = problem_from_dict(base(uncertainty={"weight": {"num": [1.0, 0.2], "den": [0.5, 1.0]}}))
    assert p.uncertainty.bound == 1.0 and p.uncertainty.weight is not None


def test_sweep_errors():
    expect_error(base(W1=1.0, sweep=[{"param": "W1.dc_gian", "values": [1.0]}]),
                 "sweep[0].param", "unknown parameter", "did you mean 'W1.dc_gain'?")
    expect_error(base(sweep=[{"param": "W1.scale", "values": [2.0]}]), "sweep[0].values",
                 "W1 is not given")
    expect_error(base(W1={"num": [1.0], "den": [1.0, 1.0]},
                      sweep=[{"param": "W1.hf_gain", "values": [1.0]}]),
                 "sweep[0].values", "strictly proper")
    expect_error(base(K0=0.1, sweep=[{"param": "K0.zero", "values": [1.0]}]),
                 "sweep[0].values", "PI controller")
    expect_error(base(W1=1.0, sweep=[{"param": "W1.dc_gain", "values": [-1.0]}]),
                 "sweep[0].values", "must be > 0")
    expect_error(base(W1=1.0, sweep=[{"param": "W1.scale", "values": []}]),
                 "sweep[0].values", "non-empty")
    expect_error(base(W1=1.0, sweep=[{"param": "W1.scale", "start": 1.0, "stop": 2.0}]),
                 "sweep[0].num", "missing")
    expect_error(base(W1=1.0, sweep=[{"param": "W1.scale", "start": 0.0, "stop": 2.0,
                                      "num": 3, "scale": "log"}]), "sweep[0]", "log sweep")
    expect_error(base(W1=1.0, sweep=[{"param": "W1.scale", "values": [1.0], "num": 3}]),
                 "sweep[0]", "not both")
    expect_error(base(W1=1.0, sweep=[{"param": "W1.scale", "values": [1.0]},
                                     {"param": "W1.scale", "values": [2.0]}]),
                 "sweep[1].param", "swept twice")


def test_dt_mismatch_and_discrete():
    expect_error(base(W1={"num": [1.0], "den": [1.0, 0.5], "dt": 0.1}), "W1.dt", "differs")
    expect_error(base(W1={"num": [1.0], "den": [1.0, 0.5], "dt": -1.0}), "W1.dt", ">= 0")
    p = problem_from_dict({"plant": {"num": [0.5], "den": [1.0, -0.5], "dt": 0.1},
                           "W1": {"num": [1.0], "den": [1.0, 0.5]}, "K0": 0.5})
    assert p.dt == 0.1 and p.W1.dt == 0.1
    expect_error({"plant": {"num": [0.5], "den": [1.0, -0.5], "dt": 0.1},
                  "W1": {"num": [1.0], "den": [1.0, -2.0]}}, "W1", "unit disc")
    expect_error({"plant": {"num": [0.5], "den": [1.0, -0.5], "dt": 0.1},
                  "W1": {"num": [1.0, 0.0], "den": [1.0, 0.5]},
                  "sweep": [{"param": "W1.corner", "values": [1.0]}]},
                 "sweep[0].values", "continuous-time")


def test_design_and_paper():
    expect_error(base(design={"form": "opn"}), "design.form", "did you mean 'open'?")
    expect_error(base(paper={"x": object()}), "paper.x", "plain data")
    deep: list = [1]
    for _ in range(40):
        deep = [deep]
    with pytest.raises(ProblemError, match="nested") as info:
        problem_from_dict(base(paper={"a": deep}))
    assert info.value.key.startswith("paper.a[0]")
    p = problem_from_dict(base(paper={"anything": {"goes": [1, "two", 3.0, float("nan")]}}))
    assert p.paper["anything"]["goes"][1] == "two"


def test_deep_nesting_never_escapes():
    deep: list = [1.0]
    for _ in range(50_000):
        deep = [deep]
    with pytest.raises(ProblemError):
        problem_from_dict(base(W1={"num": deep, "den": [1.0]}))
    with pytest.raises(ProblemError):
        problem_from_dict(base(paper={"a": deep}))


def test_direct_construction_is_validated():
    p = load_problem(SEED)
    with pytest.raises(ProblemError) as info:
        Problem(name="x", description="", source="", plant=p.plant,
                K0=p.K0 * -20, W1=p.W1)
    assert info.value.key == "K0"
    with pytest.raises(ProblemError, match="Scenario"):
        Problem(name="x", description="", source="", plant=p.plant, scenario={"horizon": 1})
    q = Problem(name="x", description="", source="", plant=p.plant, W1=p.W1,
                sweep=[SweepAxis("W1.scale", (1.0, 2.0))], scenario=Scenario(horizon=5.0))
    assert isinstance(q.sweep, tuple) and q.require_stable_plant is False


# --------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------


def test_with_params_dc_hf_corner():
    p = load_problem(SEED)
    q = p.with_params({"W1.dc_gain": 10.0})
    assert abs(siso_value(q.W1, 0.0)) == pytest.approx(10.0)
    assert q.param_value("W1.dc_gain") == pytest.approx(10.0)
    assert p.param_value("W1.dc_gain") == pytest.approx(100.0)  # original untouched
    q = p.with_params({"W1.hf_gain": 0.5})
    assert abs(siso_value(q.W1, 1e9j)) == pytest.approx(0.5, rel=1e-6)
    # corner: poles and zeros all move by the same factor, gains are kept
    q = p.with_params({"W3.corner": 30.0})
    factor = 30.0 / math.sqrt(10 * 300)
    np.testing.assert_allclose(np.sort(np.abs(q.W3.poles())), [300 * factor], rtol=1e-9)
    np.testing.assert_allclose(np.sort(np.abs(q.W3.zeros())), [10 * factor], rtol=1e-9)
    assert q.param_value("W3.corner") == pytest.approx(30.0, rel=1e-9)
    assert abs(siso_value(q.W3, 0.0)) == pytest.approx(abs(siso_value(p.W3, 0.0)))
    assert abs(siso_value(q.W3, 1e9j)) == pytest.approx(abs(siso_value(p.W3, 1e9j)), rel=1e-6)
    old = np.sort(np.abs(np.concatenate([p.W1.poles(), p.W1.zeros()])))
    q = p.with_params({"W1.corner": 2.0 * p.param_value("W1.corner")})
    new = np.sort(np.abs(np.concatenate([q.W1.poles(), q.W1.zeros()])))
    np.testing.assert_allclose(new, 2.0 * old, rtol=1e-6)


def test_with_params_several_and_others():
    p = load_problem(SEED)
    q = p.with_params({"W1.dc_gain": 10.0, "W3.corner": 30.0, "K0.gain": 0.5,
                       "uncertainty.bound": 0.5})
    assert q is not p and isinstance(q, Problem)
    assert q.param_value("W1.dc_gain") == pytest.approx(10.0)
    assert q.uncertainty.bound == 0.5
    np.testing.assert_allclose(np.asarray(q.K0.num[0][0], float),
                               0.5 * np.asarray(p.K0.num[0][0], float))
    q = p.with_params({"K0.zero": 2.0})
    assert q.param_value("K0.zero") == pytest.approx(2.0)
    assert q.K0.poles() == pytest.approx([0.0])
    q = p.with_params({"W3.scale": 3.0})
    assert siso_value(q.W3, 1.0) == pytest.approx(3.0 * siso_value(p.W3, 1.0))
    q = p.with_params({"W3.constant": 0.2})
    assert q.W3.poles().size == 0 and q.param_value("W3.constant") == 0.2
    assert q.sweep == () and q.paper == p.paper and q.design == p.design
    # a derived problem round-trips (plain data and pickle)
    assert problem_from_dict(q.to_dict()).param_value("W3.constant") == 0.2
    assert pickle.loads(pickle.dumps(q)).param_value("W3.constant") == 0.2
    # putting the axes back re-checks them: W3.corner does not apply to a constant W3
    with pytest.raises(ProblemError) as info:
        dataclasses.replace(q, sweep=p.sweep)
    assert info.value.key == "sweep[1].values" and "corner" in str(info.value)


def test_with_params_errors():
    p = load_problem(SEED)
    with pytest.raises(ProblemError) as info:
        p.with_params({"W1.dc_gian": 1.0})
    assert info.value.key == "W1.dc_gian" and "did you mean 'W1.dc_gain'?" in str(info.value)
    with pytest.raises(ProblemError, match="W2 is not given"):
        p.with_params({"W2.scale": 1.0})
    with pytest.raises(ProblemError) as info:
        p.with_params({"K0.gain": -1.0})
    assert info.value.key == "K0" and "does not stabilise" in str(info.value)
    with pytest.raises(ProblemError, match="> 0"):
        p.with_params({"W1.dc_gain": 0.0})
    with pytest.raises(ProblemError, match="boolean"):
        p.with_params({"W1.scale": True})
    with pytest.raises(ProblemError, match="mapping"):
        p.with_params([("W1.scale", 1.0)])
    with pytest.raises(ProblemError, match="unknown parameter"):
        p.param_value("W9.scale")
    hp = problem_from_dict(base(W3={"num": [1.0, 0.0], "den": [1.0, 1.0]}))
    with pytest.raises(ProblemError, match="zero at s = 0"):
        hp.with_params({"W3.dc_gain": 1.0})
    full = problem_from_dict({"plant": {"num": [[[1.0], [1.0]], [[2.0, 1.0], [2.0]]],
                                        "den": [0.2, 1.2, 1.0]},
                              "W1": {"matrix": [[1.0, 0.5], [0.0, 1.0]]}})
    with pytest.raises(ProblemError, match="diagonal"):
        full.with_params({"W1.dc_gain": 2.0})


def test_with_params_mimo_diagonal():
    p = load_problem(PROBLEMS / "sp_example_3_8_mimo.toml")
    q = p.with_params({"W1.dc_gain": 100.0, "W2.constant": 0.5})
    g0 = freq(q.W1, [0.0])[0]
    np.testing.assert_allclose(np.abs(np.diag(g0)), [100.0, 100.0])
    assert g0[0, 1] == 0 and g0[1, 0] == 0
    assert q.param_value("W2.constant") == 0.5


def test_parameters_list():
    assert "W1.dc_gain" in PARAMETERS and "K0.zero" in PARAMETERS
    assert len(set(PARAMETERS)) == len(PARAMETERS)


# --------------------------------------------------------------------------------------
# property-based: the contract (Problem or ProblemError, nothing else)
# --------------------------------------------------------------------------------------

_KEYS = ["plant", "K0", "W1", "W2", "W3", "num", "den", "zeros", "poles", "gain", "matrix",
         "diag", "dt", "scenario", "horizon", "disturbance_time", "reference_amplitude",
         "uncertainty", "bound", "weight", "kind", "sweep", "param", "values", "start", "stop",
         "scale", "paper", "design", "form", "name", "require_stable_plant", "n_points"]

_leaf = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-10, max_value=10),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.just(10**400),
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from(["W1.dc_gain", "K0.zero", "log", "open", "multiplicative", "nan"]),
)
_key = st.one_of(st.sampled_from(_KEYS), st.text(max_size=6))
_tomlish = st.recursive(
    _leaf,
    lambda children: st.one_of(st.lists(children, max_size=5),
                               st.dictionaries(_key, children, max_size=5)),
    max_leaves=30,
)


def _check_outcome(fn, *args, **kwargs):
    try:
        result = fn(*args, **kwargs)
    except ProblemError as err:
        assert isinstance(str(err), str)
        return None
    assert isinstance(result, Problem)
    return result


@HYP
@given(st.dictionaries(_key, _tomlish, max_size=6))
def test_random_dicts_only_problem_error(data):
    _check_outcome(problem_from_dict, data)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


_SEED_PATHS = [p for p in _paths(seed_dict()) if p]


@HYP
@given(st.lists(st.tuples(st.sampled_from(_SEED_PATHS), _tomlish), min_size=1, max_size=3))
def test_mutated_seed_dicts_only_problem_error(mutations):
    data = seed_dict()
    for path, value in mutations:
        node = data
        try:
            for step in path[:-1]:
                node = node[step]
            node[path[-1]] = copy.deepcopy(value)
        except (KeyError, IndexError, TypeError):
            continue
    _check_outcome(problem_from_dict, data)


@st.composite
def _mutated_text(draw):
    text = SEED_TEXT
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["delete", "insert", "replace_line", "dup_line",
                                     "number"]))
        if not text:
            break
        i = draw(st.integers(0, len(text) - 1))
        if kind == "delete":
            j = draw(st.integers(i, min(len(text), i + 40)))
            text = text[:i] + text[j:]
        elif kind == "insert":
            piece = draw(st.one_of(st.text(max_size=10),
                                   st.sampled_from(["[", "]", "=", '"', "nan", "inf", "true",
                                                    "1e999", "-", "\n[W1]\n", "{", "}", ","])))
            text = text[:i] + piece + text[i:]
        else:
            lines = text.split("\n")
            k = draw(st.integers(0, len(lines) - 1))
            if kind == "replace_line":
                lines[k] = draw(st.sampled_from(
                    ["num = [nan]", "den = [0.0]", "den = [1.0, -1.0]", "gain = -100.0",
                     "horizon = -1", "dem = [1.0]", "num = [1, 2, 3, 4, 5]", "[W2]",
                     "values = []", "param = \"W1.bogus\"", "kind = \"x\"", "x = 1"]))
            elif kind == "dup_line":
                lines.insert(k, lines[k])
            else:
                lines[k] = lines[k].replace("1.0", draw(st.sampled_from(
                    ["-1.0", "0.0", "1e308", "true", "\"1\"", "[1.0]"])))
            text = "\n".join(lines)
    return text


@pytest.fixture(scope="module")
def text_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("mutated")


@HYP
@given(st.one_of(_mutated_text(), st.text(max_size=200),
                 st.binary(max_size=100).map(lambda b: b.decode("latin-1"))))
def test_random_text_only_problem_error(text_dir, text):
    f = text_dir / "p.toml"
    f.write_text(text, encoding="utf-8", errors="surrogateescape")
    _check_outcome(load_problem, f)


# --------------------------------------------------------------------------------------
# property-based: valid random problems round-trip
# --------------------------------------------------------------------------------------

_root = st.floats(min_value=0.05, max_value=50.0)


@st.composite
def _stable_tf(draw, strictly_proper: bool = False, max_order: int = 3):
    order = draw(st.integers(1 if strictly_proper else 0, max_order))
    poles = [-draw(_root) for _ in range(order)]
    den = np.poly(poles) if poles else np.ones(1)
    n_num = order - 1 if strictly_proper else order
    coeff = st.one_of(st.just(0.0), st.floats(min_value=0.01, max_value=10),
                      st.floats(min_value=-10, max_value=-0.01))
    num = [draw(coeff) for _ in range(n_num + 1)]
    if not any(num):
        num[-1] = 1.0
    return {"num": num, "den": [float(c) for c in den]}


@st.composite
def _valid_problem(draw):
    data = {"name": "random", "plant": draw(_stable_tf(strictly_proper=True))}
    for key in ("W1", "W2", "W3"):
        if draw(st.booleans()):
            data[key] = draw(_stable_tf(max_order=2))
    if draw(st.booleans()):
        data["uncertainty"] = {"bound": draw(st.floats(min_value=0.1, max_value=2.0))}
    horizon = draw(st.floats(min_value=0.5, max_value=100.0))
    data["scenario"] = {"horizon": horizon,
                        "disturbance_time": draw(st.floats(0.0, 0.99)) * horizon}
    if "W1" in data and draw(st.booleans()):
        data["sweep"] = [{"param": "W1.scale", "values": [0.5, 2.0]}]
    return data


@HYP
@given(_valid_problem())
def test_valid_random_problems_round_trip(data):
    p = problem_from_dict(data)
    q = problem_from_dict(p.to_dict())
    r = pickle.loads(pickle.dumps(q))
    w = np.logspace(-2, 2, 7)
    for key in ("plant", "W1", "W2", "W3"):
        a = getattr(p, key)
        assert (a is None) == (key not in data)
        for other in (q, r):
            b = getattr(other, key)
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(freq(a, w), freq(b, w))
    assert q.scenario == p.scenario and q.sweep == p.sweep and q.uncertainty == p.uncertainty


@HYP
@given(_stable_tf(max_order=3), st.floats(min_value=0.01, max_value=1000.0))
def test_random_weight_corner_and_gains(spec, target):
    p = problem_from_dict(base(W1=spec))
    num = np.trim_zeros(np.asarray(spec["num"], float), "f")
    den = np.asarray(spec["den"], float)
    has_roots = len(num) > 1 or len(den) > 1
    roots = np.abs(np.concatenate([np.roots(num) if len(num) > 1 else [],
                                   np.roots(den) if len(den) > 1 else []]))
    if has_roots and np.all(roots > 1e-6) and np.ptp(np.log(roots)) < 8:
        q = p.with_params({"W1.corner": target})
        assert q.param_value("W1.corner") == pytest.approx(target, rel=1e-5)
    if abs(np.polyval(num, 0.0)) > 1e-6:
        q = p.with_params({"W1.dc_gain": target})
        assert abs(siso_value(q.W1, 0.0)) == pytest.approx(target, rel=1e-9)
    if len(num) == len(den):
        q = p.with_params({"W1.hf_gain": target})
        assert q.param_value("W1.hf_gain") == pytest.approx(target, rel=1e-9)


def test_robust_design_constraints_are_named_parameters():
    p = load_problem(PROBLEMS / "hydraulic_actuator_robust.toml")
    q = p.with_params({"design.control_bound": 20.0, "design.pole_radius": 500.0})
    assert q.design["control_bound"] == 20.0 and q.param_value("design.pole_radius") == 500.0
    assert q.design["robust_stability"] is True  # the rest of [design] is kept
    with pytest.raises(ProblemError, match="design.control_bound must be positive"):
        p.with_params({"design.control_bound": -1.0})
    plain = load_problem(PROBLEMS / "hydraulic_actuator.toml")
    with pytest.raises(ProblemError, match="has no control_bound"):
        plain.param_value("design.control_bound")
