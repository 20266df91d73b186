"""The structured interior-point method (lmi_gimc.synthesis.ipm) against Clarabel on the
same data, on random strictly feasible SDPs with every kind of variable and block."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lmi_gimc import errors as lg_errors
from lmi_gimc.errors import OptionError
from lmi_gimc.synthesis import conic, ipm


def _random_sdp(seed: int) -> tuple[ipm.StructuredSDP, np.ndarray]:
    """Blocks with terms in a symmetric and a general matrix variable, two scalars and
    one dense 2 × 2 block; G0 puts a known x0 strictly inside and q = 𝒜*(Y0) with
    Y0 ≻ 0, so primal and dual are strictly feasible and the optimum is finite."""
    rng = np.random.default_rng(seed)
    m, r, p, q_ = 9, 4, 2, 3
    shapes = ((r,), (p, q_))
    nvar = r * (r + 1) // 2 + p * q_ + 2

    def terms():
        return (ipm.Term(0, rng.standard_normal((r, m)), rng.standard_normal((r, m)), 0.8),
                ipm.Term(1, rng.standard_normal((p, m)), rng.standard_normal((q_, m)), -1.2),
                ipm.Term(0, rng.standard_normal((r, m)), rng.standard_normal((r, m)), 0.5))

    def scalars(k):
        D = rng.standard_normal((2, k, k))
        return D + D.transpose(0, 2, 1)

    dense = rng.standard_normal((nvar, 2, 2))
    dense = dense + dense.transpose(0, 2, 1)
    raw = [ipm.Block(np.zeros((m, m)), terms(), scalars(m)) for _ in range(2)]
    raw.append(ipm.Block(np.zeros((2, 2)), (), np.zeros((2, 2, 2)), dense))
    sdp0 = ipm.StructuredSDP(shapes, 2, tuple(raw))
    x0 = rng.standard_normal(nvar)
    blocks = []
    for blk, (_, Gk) in zip(raw, ipm.dense_data(sdp0), strict=True):
        k = blk.G0.shape[0]
        blocks.append(ipm.Block(np.eye(k) - np.einsum("k,kij->ij", x0, Gk), blk.terms,
                                blk.scalars, blk.dense))
    sdp = ipm.StructuredSDP(shapes, 2, tuple(blocks))
    q = np.zeros(nvar)
    for (_, Gk), blk in zip(ipm.dense_data(sdp), blocks, strict=True):
        k = blk.G0.shape[0]
        F = rng.standard_normal((k, k))
        q += np.einsum("kij,ij->k", Gk, F @ F.T / k + np.eye(k))
    return sdp, q


@pytest.mark.parametrize("seed", range(6))
def test_structured_ipm_agrees_with_clarabel_and_meets_its_kkt_conditions(seed):
    sdp, q = _random_sdp(seed)
    res = ipm.solve(sdp, q)
    assert res["status"] == "optimal"
    data = ipm.dense_data(sdp)
    sizes = tuple(G0.shape[0] for G0, _ in data)
    ref, _ = conic.get_sdp(sizes, sdp.nvar, False, conic.DIRECT_CLARABEL)
    cl = ref.solve(data, conic.DIRECT_CLARABEL, {}, q)
    assert cl["status"] == "optimal"
    opt = float(q @ res["x"])
    # both solvers stop at a relative gap of 1e-8 (Clarabel) and 1e-9 (here)
    assert abs(opt - float(q @ cl["x"])) <= 1e-6 * max(1.0, abs(opt))
    x, Y = res["x"], res["duals"]
    for (G0, Gk), y in zip(data, Y, strict=True):
        scale = np.linalg.norm(G0) + np.abs(x) @ np.linalg.norm(Gk, axis=(1, 2))
        assert np.linalg.eigvalsh(G0 + np.einsum("k,kij->ij", x, Gk))[0] >= -1e-8 * scale
        assert np.linalg.eigvalsh(y)[0] >= -1e-8 * np.abs(y).max()
    dual_value = -sum(float(np.sum(G0 * y)) for (G0, _), y in zip(data, Y, strict=True))
    assert abs(opt - dual_value) <= 1e-7 * max(1.0, abs(opt))
    lhs = sum(np.einsum("kij,ij->k", Gk, y) for (_, Gk), y in zip(data, Y, strict=True))
    assert np.abs(lhs - q).max() <= 1e-8 * max(1.0, np.abs(q).max())


def test_structured_ipm_reports_an_infeasible_program_without_a_solution():
    # x ≥ 1 and −x ≥ 1: no point satisfies both
    one = np.ones((1, 1))
    blocks = (ipm.Block(-one, (), np.ones((1, 1, 1))), ipm.Block(-one, (), -np.ones((1, 1, 1))))
    res = ipm.solve(ipm.StructuredSDP((), 1, blocks), np.ones(1))
    assert res["x"] is None and res["status"] not in conic.SOLVED


def test_structured_ipm_refuses_an_unknown_option():
    sdp, q = _random_sdp(0)
    with pytest.raises(OptionError, match="unknown option 'tolerance'"):
        ipm.solve(sdp, q, {"tolerance": 1e-3})


def test_structured_ipm_stays_within_the_library_errors_on_degenerate_programs():
    one = np.ones((1, 1))
    # the second scalar enters no block: a singular Newton system, no traceback
    blocks = (ipm.Block(one, (), np.array([[[1.0]], [[0.0]]])),)
    res = ipm.solve(ipm.StructuredSDP((), 2, blocks), np.array([1.0, 0.0]))
    assert res["status"] in conic.SOLVED + ("solver_error", "infeasible_inaccurate")
    nan_blocks = (ipm.Block(np.full((1, 1), np.nan), (), np.ones((1, 1, 1))),)
    res = ipm.solve(ipm.StructuredSDP((), 1, nan_blocks), np.ones(1))
    assert res["x"] is None
    with pytest.raises(lg_errors.SolverError, match="no block"):
        ipm.solve(ipm.StructuredSDP((), 1, ()), np.ones(1))


def test_primal_only_returns_a_primal_feasible_iterate_where_the_solve_does_not_converge():
    """Stopped early (``max_iter``), at an iterate whose primal residual is closed but whose
    gap is not: a failure by default, a primal feasible "optimal_inaccurate" point with
    ``primal_only``."""
    sdp, q = _random_sdp(0)
    for k in range(1, 40):
        plain = ipm.solve(sdp, q, {"max_iter": k})
        rep = plain["report"]
        if rep["primal_residual"] <= 1e-7 and plain["status"] == "solver_error":
            break
    else:
        pytest.fail("no early stop with the primal residual closed and the gap open")
    assert plain["x"] is None and rep["relative_gap"] > 1e-3
    res = ipm.solve(sdp, q, {"max_iter": k, "primal_only": True})
    assert res["status"] == "optimal_inaccurate"
    for G0, Gk in ipm.dense_data(sdp):
        S = G0 + np.einsum("k,kij->ij", res["x"], Gk)
        assert np.linalg.eigvalsh((S + S.T) / 2)[0] >= -1e-7 * max(1.0, np.abs(G0).max())


def _scaled(sdp: ipm.StructuredSDP, s: float) -> ipm.StructuredSDP:
    """The program with every coefficient (not the constants) multiplied by ``s``."""
    blocks = tuple(ipm.Block(b.G0, tuple(dataclasses.replace(t, c=t.c * s) for t in b.terms),
                             b.scalars * s, None if b.dense is None else b.dense * s)
                   for b in sdp.blocks)
    return ipm.StructuredSDP(sdp.shapes, sdp.nscalar, blocks)


@pytest.mark.parametrize("seed", range(3))
def test_structured_ipm_takes_the_same_path_when_the_coefficients_shrink(seed):
    """Coefficients times s make x ↦ x/s and the dual ↦ dual/s, and the dual start
    follows (the rescaled γ passes of the LMI method have γ coefficients of 1e-4;
    docs/lmi.md, "Structured interior point"): the iterations and the optimum are the
    same."""
    sdp, q = _random_sdp(seed)
    runs = [ipm.solve(_scaled(sdp, s), q) for s in (1e-2, 1e-3, 1e-4)]
    assert all(r["status"] == "optimal" for r in runs)
    assert len({r["report"]["iterations"] for r in runs}) == 1
    values = [float(q @ r["x"]) * s for r, s in zip(runs, (1e-2, 1e-3, 1e-4), strict=True)]
    assert max(values) - min(values) <= 1e-7 * max(1.0, abs(values[0]))
