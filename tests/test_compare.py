"""compare(): methods side by side on one plant, rows for methods that do not apply."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import seed_plant

from lmi_gimc import LmiGimcError
from lmi_gimc.compare import CompareRow, compare, compare_table, lower_bound, rows_to_markdown
from lmi_gimc.errors import OptionError
from lmi_gimc.problem import load_problem

SEED_FILE = "problems/hydraulic_actuator.toml"

# Relative agreement asked of two methods' optimal γ on a regular problem: the Riccati
# bisection stops at gtol = 1e-6 (absolute, γ ~ 0.9) and the LMI states its own accuracy
# (about 1e-7 relative); 1e-5 leaves an order of magnitude over both.
GAMMA_RTOL = 1e-5
# Design.verified allows the exact norm to exceed the target by 1e-6 relative.
VERIFY_RTOL = 1e-6


@pytest.fixture(scope="module")
def seed_problem():
    from pathlib import Path

    return load_problem(Path(__file__).resolve().parents[1] / SEED_FILE)


def check_ok_row(row: CompareRow) -> None:
    """Properties of every verified row, whatever the method."""
    assert row.status == "ok", (row.method, row.reason)
    assert row.stable is True
    assert math.isfinite(row.gamma_exact)
    # the delivered controller meets its own target (exact norm, verified independently)
    assert row.gamma_exact <= row.gamma_target * (1 + VERIFY_RTOL)
    # and no stabilising controller can beat the method's optimum (by more than its accuracy)
    acc = row.gamma_opt_accuracy or 0.0
    assert row.gamma_exact >= row.gamma_claimed - acc - VERIFY_RTOL * row.gamma_claimed
    assert row.order is not None and row.order >= 0
    assert row.fastest_pole >= 0
    assert row.total_time > 0


def test_singular_seed_riccati_not_applicable_and_regularized(seed_problem):
    rows = compare(seed_problem, ("riccati", "youla"), regularize=1e-3)
    assert [r.method for r in rows] == ["riccati", "riccati (regularized ε=0.001)", "youla"]
    ric, reg, you = rows
    # the seed has W2 empty: D12 = 0, the Glover–Doyle formulas do not apply
    assert ric.status == "not applicable"
    assert "D12" in ric.reason
    assert math.isnan(ric.gamma_exact) and ric.design is None
    check_ok_row(reg)
    check_ok_row(you)
    # only the Youla pointwise bound (loose) is sound here: a gap, but no flag
    assert you.gap > 0 and lower_bound(rows)[1] == "youla"
    assert reg.regularized == pytest.approx(1e-3)
    assert "regularis" in reg.reason


def test_singular_seed_regularized_riccati_above_lmi_infimum(seed_problem):
    rows = compare(seed_problem, ("lmi", "riccati", "youla"), regularize=1e-3)
    assert [r.method for r in rows] == ["lmi", "riccati", "riccati (regularized ε=0.001)",
                                        "youla"]
    lmi, _, reg, you = rows
    check_ok_row(lmi)
    # The LMI value is the infimum of the singular problem. The regularised problem adds
    # penalties (ε·u in z, ε·w in y), so its optimum cannot be lower; and no controller,
    # the regularised one or the Youla one verified on the original (singular) plant, can
    # beat the infimum.
    for r in (reg, you):
        assert r.gamma_claimed >= lmi.gamma_claimed * (1 - GAMMA_RTOL)
        assert r.gamma_exact >= lmi.gamma_claimed * (1 - GAMMA_RTOL)


def test_regular_seed_methods_agree_from_plant_tuple():
    P = seed_plant(0.1)  # W2 = 0.1: D12 full rank, a regular problem
    rows = compare((P, 1, 1), ("riccati", "lmi", "youla"))
    assert [r.method for r in rows] == ["riccati", "lmi", "youla"]
    for r in rows:
        check_ok_row(r)
    ric, lmi, you = rows
    # two independent computations of the same optimum (Hamiltonians vs LMIs)
    assert lmi.gamma_claimed == pytest.approx(ric.gamma_claimed, rel=GAMMA_RTOL)
    # the Youla design optimises over a finite basis: an upper estimate of the optimum
    assert you.gamma_exact >= ric.gamma_claimed * (1 - GAMMA_RTOL)
    # condition figures: every 'cond*' key the method puts in Design.info
    assert set(ric.conditions) >= {"cond_Z", "cond_D12", "cond_D21"}
    assert all(k.startswith("cond") for r in rows for k in r.conditions)


def test_failed_method_becomes_a_row_with_the_reason():
    P = seed_plant(0.1)
    # an explicit γ far below the optimum (about 0.875 for this plant): infeasible
    rows = compare((P, 1, 1), ("riccati",), options={"riccati": {"gamma": 0.5}})
    (row,) = rows
    assert row.status == "failed"
    assert row.reason.startswith("InfeasibleError")
    assert math.isnan(row.gamma_claimed)


def test_regularize_is_ignored_for_a_regular_problem():
    rows = compare((seed_plant(0.1), 1, 1), ("riccati",), regularize=1e-3)
    assert [r.method for r in rows] == ["riccati"]


def test_table_dict_and_markdown():
    rows = compare((seed_plant(0.1), 1, 1), ("riccati",))
    rows.append(CompareRow(method="youla", base_method="youla", status="failed",
                           reason="a | b\nc", total_time=0.5))
    df = compare_table(rows)
    assert list(df["method"]) == ["riccati", "youla"]
    for col in ("gamma_claimed", "gamma_exact", "stable", "order", "fastest_pole", "cond_Z",
                "compile_time", "solve_time", "verify_time", "total_time", "status",
                "reason"):
        assert col in df.columns
    assert np.isnan(df.loc[1, "cond_Z"]) and df.loc[0, "cond_Z"] >= 1
    assert df["gamma_exact"].dtype == float
    # plain data, strict JSON (no NaN tokens)
    text = json.dumps([r.to_dict() for r in rows], allow_nan=False)
    back = json.loads(text)
    assert back[0]["gamma_exact"] == rows[0].gamma_exact
    assert back[1]["gamma_exact"] is None
    md = rows_to_markdown(rows)
    lines = md.splitlines()
    table = [ln for ln in lines if ln.startswith("|")]
    assert len(table) == 2 + len(rows)  # header, separator, one line per row
    # the same number of (unescaped) cells on every line
    ncells = {len(ln.replace("\\|", "").split("|")) for ln in table}
    assert len(ncells) == 1
    assert "a \\| b" not in md.split("\n\n")[0]  # reasons are notes, not cells
    assert "1. a | b c" in md


def test_bad_arguments():
    P = seed_plant(0.1)
    with pytest.raises(LmiGimcError, match="unknown method"):
        compare((P, 1, 1), ("lmi", "hinfsyn"))
    with pytest.raises(LmiGimcError, match="Problem or a tuple"):
        compare(P, ("riccati",))
    with pytest.raises(LmiGimcError, match="regularize"):
        compare((P, 1, 1), ("riccati",), regularize=-1.0)
    with pytest.raises(LmiGimcError, match="unknown method"):
        compare((P, 1, 1), ("riccati",), options={"ricatti": {}})


def test_bad_arguments_are_option_errors():
    P = seed_plant(0.1)
    for call in (lambda: compare((P, 1, 1), ("hinfsyn",)),
                 lambda: compare((P, 1, 1), ()),
                 lambda: compare(P, ("riccati",)),
                 lambda: compare((P, 1, 1), ("riccati",), regularize=math.inf)):
        with pytest.raises(OptionError) as info:
            call()
        assert isinstance(info.value, ValueError) and isinstance(info.value, LmiGimcError)


def test_error_rows_name_the_public_exception_class():
    # more measurements than the plant has outputs: the sizes are refused
    P = seed_plant(0.1)
    (row,) = compare((P, P.noutputs + 1, 1), ("lmi",))
    assert row.status == "failed"
    assert row.reason.startswith("LinearSystemError: ")
    assert "SystemError_" not in row.reason


def test_gaps_to_the_sound_lower_bound_and_the_far_flag():
    P = seed_plant(0.1)
    rows = compare((P, 1, 1), ("riccati", "lmi", "youla"))
    bound = max(r.gamma_claimed - r.gamma_opt_accuracy for r in rows[:2])
    assert lower_bound(rows)[0] == pytest.approx(bound, rel=1e-12)
    for r in rows:
        # no verified controller lies below a sound lower bound (VERIFY_RTOL: rounding)
        assert r.gap == pytest.approx(r.gamma_exact / bound - 1, rel=1e-12)
        assert r.gap >= -VERIFY_RTOL
        assert (r.status == "far") == (r.gap > 0.02)
    assert json.loads(json.dumps(rows[0].to_dict()))["gap"] == pytest.approx(rows[0].gap)
    assert "| gap |" in rows_to_markdown(rows)
    flagged = compare((P, 1, 1), ("riccati", "youla"), gap_flag=0.0)
    for r in flagged:
        assert r.status == ("far" if r.gap > 0 else "ok")
        if r.status == "far":
            assert "above the lower bound" in r.reason
    assert any(r.status == "far" for r in flagged)  # a 1 % backoff is a gap


def test_bad_gap_flag_is_an_option_error():
    with pytest.raises(OptionError, match="gap_flag"):
        compare((seed_plant(0.1), 1, 1), ("riccati",), gap_flag=-1)
