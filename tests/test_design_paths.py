"""One path from a Problem to a design: design_problem (design_gimc), compare and run_sweep
give the same design of every shipped problem file, and apply its [design] table alike."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import lmi_gimc as lg
from lmi_gimc.gimc_robust import robust_spec

ROOT = Path(__file__).resolve().parents[1]
PROBLEM_FILES = sorted((ROOT / "problems").glob("*.toml"))


def regular(problem: lg.Problem) -> bool:
    """The Riccati method applies (every assumption it needs holds)."""
    P, nmeas, ncon, _ = lg.problem_plant(problem)
    return not lg.failed_assumptions(P, nmeas, ncon, needed_by="riccati")


def three_paths(problem: lg.Problem, method: str, **options):
    """``(design_problem, compare row, sweep row)`` of one problem and method."""
    try:
        direct = lg.design_problem(problem, method, **options).design
    except lg.AssumptionError:
        direct = None
    (row,) = lg.compare(problem, (method,), options={method: options} if options else None)
    table = lg.run_sweep(problem, [], (method,), executor="serial", progress=False,
                         options={method: options} if options else None)
    return direct, row, table.iloc[0]


def three_paths_rows(problem: lg.Problem, method: str):
    """``(compare row, sweep row)`` of one problem and method."""
    (row,) = lg.compare(problem, (method,))
    table = lg.run_sweep(problem, [], (method,), executor="serial", progress=False)
    return row, table.iloc[0]


# The three paths run the same code on the same numbers in one process (the sweep's point
# is the problem rebuilt from its plain data, which round-trips every float exactly), so
# γ_opt, the exact norm and the verdict agree exactly: no tolerance.
@pytest.mark.parametrize("path", PROBLEM_FILES, ids=lambda p: p.stem)
@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_every_problem_file_gives_one_design_on_every_path(path, method):
    problem = lg.load_problem(path)
    if robust_spec(problem).active:
        # a constrained [design] table that this method does not meet on the seed (lmi:
        # its strict LMIs cannot meet ||T|| <= 1, an AssumptionError, "not applicable";
        # riccati takes no constraints): the same library error on every path
        with pytest.raises(lg.LmiGimcError) as exc:
            lg.design_problem(problem, method)
        row, swept = three_paths_rows(problem, method)
        expected = "not applicable" if method == "lmi" else "failed"
        assert row.status == swept["status"] == expected
        assert row.reason == swept["reason"]
        # a failure names its error type; a refusal is the error's own message
        assert (type(exc.value).__name__ in row.reason if expected == "failed"
                else row.reason == str(exc.value))
        return
    if method == "riccati" and not regular(problem):
        # a singular problem: the same refusal on every path
        with pytest.raises(lg.AssumptionError):
            lg.design_problem(problem, method)
        direct, row, swept = three_paths(problem, method)
        assert row.status == swept["status"] == "not applicable"
        assert row.reason == swept["reason"]
        return
    direct, row, swept = three_paths(problem, method)
    assert direct.verified
    if problem.K0 is not None:
        gd = lg.design_gimc(problem, method)
        assert (gd.design.gamma_opt, gd.design.gamma) == (direct.gamma_opt, direct.gamma)
    assert row.gamma_claimed == swept["gamma_claimed"] == direct.gamma_opt
    assert row.gamma_exact == swept["gamma_exact"] == direct.gamma
    assert row.status == swept["status"] == "ok"
    assert bool(swept["verified"]) is True
    assert swept["kind"] == ("gimc" if problem.K0 is not None else "mixed_sensitivity")
    assert row.fastest_pole == swept["fastest_pole"] == direct.fastest_controller_pole


@pytest.fixture(scope="module")
def dc_gain_problem():
    """The regular seed (W2 = 0.1) with the Youla specification Q(0) = 0.05."""
    seed = lg.load_problem(ROOT / "problems" / "hydraulic_actuator.toml")
    data = seed.with_params({"W2.constant": 0.1}).to_dict()
    data.pop("sweep", None)
    data["design"]["youla"] = {"dc_gain": 0.05}
    return lg.problem_from_dict(data)


def test_youla_specifications_of_the_problem_file_apply_on_every_path(dc_gain_problem):
    basis = {"basis": lg.Laguerre(20.0, 8)}
    gd = lg.design_gimc(dc_gain_problem, "youla", **basis)
    (row,) = lg.compare(dc_gain_problem, ("youla",), options={"youla": basis})
    swept = lg.run_sweep(dc_gain_problem, [], ("youla",), executor="serial", progress=False,
                         options={"youla": {"basis": lg.Laguerre(20.0, 8)}}).iloc[0]
    assert row.gamma_claimed == swept["gamma_claimed"] == gd.design.gamma_opt
    assert row.gamma_exact == swept["gamma_exact"] == gd.design.gamma
    # the specification holds: an equality constraint of the SOCP (solver accuracy ~1e-8)
    q0 = lg.frequency_response(gd.Q, [0.0])[0, 0, 0]
    assert abs(q0 - 0.05) < 1e-6
    # and it costs: a constrained optimum over the same basis is no lower than the free one
    free = lg.hinfsyn(*lg.problem_plant(dc_gain_problem)[:3], method="youla", **basis)
    assert gd.design.gamma_opt >= free.gamma_opt * (1 - 1e-6)
    assert abs(lg.frequency_response(lg.q_from_controller(free.controller), [0.0])[0, 0, 0]
               - 0.05) > 1e-3


def test_youla_table_on_a_problem_without_k0_is_refused_on_every_path():
    problem = lg.load_problem(ROOT / "problems" / "sp_example_2_11_siso.toml")
    data = problem.to_dict()
    data["design"]["youla"] = {"dc_gain": 0.05}
    problem = lg.problem_from_dict(data)
    with pytest.raises(lg.ProblemError) as info:
        lg.design_problem(problem, "youla")
    assert info.value.key == "design.youla"
    (row,) = lg.compare(problem, ("youla",))
    swept = lg.run_sweep(problem, [], ("youla",), executor="serial", progress=False).iloc[0]
    assert row.status == swept["status"] == "failed"
    assert "[design.youla]" in row.reason and row.reason == swept["reason"]
    assert math.isnan(row.gamma_exact) and np.isnan(swept["gamma_exact"])


def test_problem_plant_is_typed_and_unpacks():
    problem = lg.load_problem(ROOT / "problems" / "hydraulic_actuator.toml")
    plant = lg.problem_plant(problem)
    P, nmeas, ncon, kind = plant
    assert (plant.P, plant.nmeas, plant.ncon, plant.kind) == (P, nmeas, ncon, kind)
    assert kind == "gimc" and plant[:3] == (P, nmeas, ncon)
    with pytest.raises(lg.ProblemError) as info:
        lg.problem_plant(problem, "half-open")
    assert info.value.key == "design.form"
    plain = lg.load_problem(ROOT / "problems" / "sp_example_2_11_siso.toml")
    assert lg.problem_plant(plain).kind == "mixed_sensitivity"
    with pytest.raises(lg.ProblemError, match="no \\[K0\\]"):
        lg.problem_plant(plain, "open")
