"""The conic layer (lmi_gimc.synthesis.conic): both SDP paths, the Clarabel runner, the
status mapping and the option checks.

Reference values are closed-form optima of tiny programs (stated beside each), solved to
Clarabel's default tolerances (1e-8), so 1e-6 is asserted.
"""

from __future__ import annotations

import clarabel
import numpy as np
import pytest
import scipy.sparse as sp

from lmi_gimc import InfeasibleError, OptionError, SolverError
from lmi_gimc.synthesis import conic


def _lmi_data(c: float):
    """minimise x s.t. [[x, c], [c, 1]] ⪰ 0: optimum x = c² (Schur complement)."""
    G0 = np.array([[0.0, c], [c, 1.0]])
    Gk = np.zeros((1, 2, 2))
    Gk[0, 0, 0] = 1.0
    return [(G0, Gk)]


@pytest.mark.parametrize("solver", [conic.DIRECT_CLARABEL, "CLARABEL"])
def test_both_sdp_paths_reach_the_closed_form_optimum(solver):
    sdp, cached = conic.get_sdp((2,), 1, use_cache=False, solver=solver)
    assert not cached
    res = sdp.solve(_lmi_data(3.0), solver, {})
    assert res["status"] == "optimal"
    assert abs(res["x"][0] - 9.0) <= 1e-6 * 9.0
    # the dual of the PSD block is a symmetric PSD matrix with ⟨G_1, Z⟩ = 1 (the objective)
    Z = res["duals"][0]
    assert np.allclose(Z, Z.T) and np.linalg.eigvalsh(Z)[0] >= -1e-8
    assert abs(Z[0, 0] - 1.0) <= 1e-6


def test_second_order_cone_block():
    # minimise t s.t. ‖(1, 2) − 0‖ ≤ t as the cone (t, 1, 2): optimum √5
    G0 = np.array([0.0, 1.0, 2.0])
    Gk = np.array([[1.0, 0.0, 0.0]])
    for solver in (conic.DIRECT_CLARABEL, "CLARABEL"):
        sdp, _ = conic.get_sdp((-3,), 1, use_cache=False, solver=solver)
        res = sdp.solve([(G0, Gk)], solver, {})
        assert abs(res["x"][0] - np.sqrt(5.0)) <= 1e-6


def test_cache_returns_the_same_compiled_problem():
    conic.clear_cache()
    a, cached_a = conic.get_sdp((2,), 1, solver=conic.DIRECT_CLARABEL)
    b, cached_b = conic.get_sdp((2,), 1, solver=conic.DIRECT_CLARABEL)
    assert a is b and not cached_a and cached_b
    assert conic.cached_sdps() == [a]
    conic.clear_cache()
    assert conic.cached_sdps() == []


def _infeasible_lp() -> conic.ConicData:
    # x ≥ 1 and x ≤ 0 as A x + s = b, s ≥ 0: rows −x + s = −1, x + s = 0
    return conic.ConicData(sp.csc_matrix((1, 1)), np.array([1.0]),
                           sp.csc_matrix(np.array([[-1.0], [1.0]])), np.array([-1.0, 0.0]),
                           [clarabel.NonnegativeConeT(2)])


def test_runner_stops_on_infeasibility_and_the_error_says_so():
    run = conic.run_clarabel(_infeasible_lp(), [{}, {"max_iter": 50}])
    assert run.status == "infeasible" and run.x is None and run.attempt == 0
    err = conic.status_error({"status": run.status, "report": run.report}, "test LP",
                             "CLARABEL")
    assert isinstance(err, InfeasibleError)


def test_runner_retries_until_a_solution():
    # max_iter=1 cannot finish; the retry with the default limit does: x = 2 at min x, x ≥ 2
    data = conic.ConicData(sp.csc_matrix((1, 1)), np.array([1.0]),
                           sp.csc_matrix(np.array([[-1.0]])), np.array([-2.0]),
                           [clarabel.NonnegativeConeT(1)])
    run = conic.run_clarabel(data, [{"max_iter": 1}, {}])
    assert run.attempt == 1 and run.status == "optimal"
    assert abs(run.x[0] - 2.0) <= 1e-6
    again, extra = conic.retry(
        lambda opts: {"run": conic.run_clarabel(data, [opts])}, {"max_iter": 1},
        [{"max_iter": 1}, {"max_iter": 200}], lambda r: r["run"].x is not None)
    assert extra == {"max_iter": 200} and again["run"].status == "optimal"


def test_bad_options_name_the_setting():
    with pytest.raises(SolverError, match="no_such_setting"):
        conic.clarabel_settings({"no_such_setting": 1})
    with pytest.raises(SolverError, match="max_iter"):
        conic.run_clarabel(_infeasible_lp(), [{"max_iter": -1}])
    with pytest.raises(SolverError, match="not an installed"):
        conic.check_solver("NO_SUCH_SOLVER")


def test_solve_cvxpy_reports_and_maps_statuses():
    import cvxpy as cp

    x = cp.Variable()
    ok = cp.Problem(cp.Minimize(x), [cp.bmat([[x, 1], [1, 1]]) >> 0])
    stats = conic.solve_cvxpy(ok, "CLARABEL", {}, "tiny SDP")
    assert stats["status"] in conic.SOLVED and stats["attempt"] == 0
    assert float(x.value) == pytest.approx(1.0, abs=1e-6)
    assert stats["iterations"] > 0 and stats["total_time"] >= stats["solve_time"] >= 0
    y = cp.Variable()
    bad = cp.Problem(cp.Minimize(y), [y >= 1, y <= 0])
    with pytest.raises(InfeasibleError, match="tiny LP: the LMIs are infeasible"):
        conic.solve_cvxpy(bad, "CLARABEL", {}, "tiny LP")
    with pytest.raises(OptionError, match="rejects them"):
        conic.solve_cvxpy(ok, "CLARABEL", {"no_such_option": 1}, "tiny SDP")


def test_faer_settings_solve_or_fall_back():
    """faer_settings() is faer on one thread where the installed Clarabel solves with it,
    else empty (Clarabel's default factorisation); either way a program solves with it."""
    opts = conic.faer_settings()
    assert opts in ({}, {"direct_solve_method": "faer", "max_threads": 1})
    data = conic.ConicData(sp.csc_matrix((1, 1)), np.array([1.0]),
                           sp.csc_matrix(np.array([[-1.0]])), np.array([-2.0]),
                           [clarabel.NonnegativeConeT(1)])  # min x s.t. x >= 2
    run = conic.run_clarabel(data, [opts])
    assert run.status == "optimal" and abs(run.x[0] - 2.0) <= 1e-6


def test_youla_factorisations_agree():
    """The Youla SOCP with the default factorisation (faer when available) and with
    Clarabel's qdldl: the same exact norm to the method's grid tolerance."""
    import lmi_gimc as lg
    from lmi_gimc.population import draw_problem

    p = draw_problem(100003)  # a 2×2 S/KS problem: one LMI per frequency
    a = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="youla")
    b = lg.hinfsyn(p.plant, p.nmeas, p.ncon, method="youla",
                   solver_options={"direct_solve_method": "qdldl"})
    assert a.verified and b.verified
    assert abs(a.gamma - b.gamma) <= 1e-3 * b.gamma
