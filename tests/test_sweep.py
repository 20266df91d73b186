"""Sweeps: axis grammar, resumable results, recorded failures, identical results on every
executor, worker crashes, plots."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

from lmi_gimc import LmiGimcError, ProblemError
from lmi_gimc.problem import SweepAxis, load_problem
from lmi_gimc.sweep import (
    RESULT_COLUMNS,
    parse_param_spec,
    parse_param_specs,
    point_key,
    read_results,
    run_sweep,
    sweep_points,
)

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]

# geomspace/linspace rounding: a few ulps
SPACING_RTOL = 1e-12
# Executors run the same code on the same plain data, the workers with single-threaded BLAS.
# The tolerance covers a BLAS that reorders floating-point reductions in the (multi-threaded)
# parent: rounding-level differences that the bisection of hinf_norm (tol 1e-10) turns into
# at most ~1e-10 relative.
EXECUTOR_RTOL = 1e-9
# A controller pole depends on the design level, which the Riccati search fixes to
# gtol = 1e-9: rounding differences that move one test decision move the level by up to
# 1e-9 and a fast pole of a near-optimal controller by ~40× that.
POLE_RTOL = 1e-6
COMPARED = ("gamma_claimed", "gamma_target", "gamma_exact", "fastest_pole",
            "rejection_max_db", "rs_margin", "iae")


@pytest.fixture(scope="module")
def seed():
    return load_problem(ROOT / "problems/hydraulic_actuator.toml")


@pytest.fixture(scope="module")
def regular(seed):
    # W2 = 0.1: a regular problem, designed fast by the Riccati method
    return seed.with_params({"W2.constant": 0.1})


# --------------------------------------------------------------------------------------
# axes
# --------------------------------------------------------------------------------------
def test_parse_param_spec_grammar():
    a = parse_param_spec("W1.dc_gain=10:1000:log3")
    assert a.param == "W1.dc_gain" and a.scale == "log"
    np.testing.assert_allclose(a.values, [10.0, 100.0, 1000.0], rtol=SPACING_RTOL)
    assert a.values[0] == 10.0 and a.values[-1] == 1000.0  # the ends are exact
    b = parse_param_spec(" W3.corner = 20:150:lin3 ")
    assert b.param == "W3.corner" and b.scale == "linear"
    np.testing.assert_allclose(b.values, [20.0, 85.0, 150.0], rtol=SPACING_RTOL)
    assert parse_param_spec("K0.gain=0.5:1.5:5").values == pytest.approx(
        [0.5, 0.75, 1.0, 1.25, 1.5], rel=SPACING_RTOL)
    assert parse_param_spec("W2.constant=0.1,0.01, 1e-3").values == (0.1, 0.01, 1e-3)
    assert parse_param_spec("uncertainty.bound=0.5").values == (0.5,)
    axes = parse_param_specs(["W1.dc_gain=1,2", "W3.corner=3"])
    assert [x.param for x in axes] == ["W1.dc_gain", "W3.corner"]


@pytest.mark.parametrize("spec, fragment", [
    ("W1.dc_gain", "expected NAME=VALUES"),
    ("W1.dcgain=1,2", "did you mean 'W1.dc_gain'"),
    ("W9.corner=1", "unknown parameter"),
    ("W1.dc_gain=", "no values"),
    ("W1.dc_gain=1,x", "'x' is not a number"),
    ("W1.dc_gain=1,nan", "not a finite number"),
    ("W1.dc_gain=10:1000", "START:STOP:logN"),
    ("W1.dc_gain=10:1000:log1", "number of values"),
    ("W1.dc_gain=10:1000:geo5", "logN or linN"),
    ("W1.dc_gain=0:1000:log5", "START > 0"),
])
def test_parse_param_spec_errors_name_the_spec(spec, fragment):
    with pytest.raises(ProblemError, match="bad parameter spec") as info:
        parse_param_spec(spec)
    assert isinstance(info.value, ValueError) and isinstance(info.value, LmiGimcError)
    assert repr(spec) in str(info.value)
    assert fragment in str(info.value)


def test_sweep_points_product_first_axis_slowest(regular):
    pts = sweep_points(regular, ["W1.dc_gain=10,100", "W3.corner=20,50,150"])
    assert len(pts) == 6
    assert pts[0] == {"W1.dc_gain": 10.0, "W3.corner": 20.0}
    assert pts[1] == {"W1.dc_gain": 10.0, "W3.corner": 50.0}
    assert pts[3] == {"W1.dc_gain": 100.0, "W3.corner": 20.0}
    assert sweep_points(regular, []) == [{}]
    # the problem file's own axes (5 x 3 points)
    assert len(sweep_points(load_problem(ROOT / "problems/hydraulic_actuator.toml"))) == 15
    with pytest.raises(ProblemError, match="swept twice"):
        sweep_points(regular, ["W1.dc_gain=1", "W1.dc_gain=2"])
    with pytest.raises(ProblemError, match="unknown sweep parameter"):
        sweep_points(regular, [SweepAxis("W1.gain", (1.0,))])


def test_point_key_is_stable_and_sensitive(regular):
    data = regular.to_dict()
    k = point_key(data, {"W1.dc_gain": 10.0}, "riccati", {}, None)
    assert k == point_key(regular.with_params({}).to_dict(), {"W1.dc_gain": 10.0},
                          "riccati", {}, None)
    assert len(k) == 20
    others = {
        point_key(data, {"W1.dc_gain": 11.0}, "riccati", {}, None),
        point_key(data, {"W1.dc_gain": 10.0}, "lmi", {}, None),
        point_key(data, {"W1.dc_gain": 10.0}, "riccati", {"backoff": 0.02}, None),
        point_key(data, {"W1.dc_gain": 10.0}, "riccati", {}, "closed"),
        point_key({**data, "W2": 0.2}, {"W1.dc_gain": 10.0}, "riccati", {}, None),
    }
    assert k not in others and len(others) == 5
    # descriptive text does not change what is computed
    assert k == point_key({**data, "description": "x"}, {"W1.dc_gain": 10.0}, "riccati")


# --------------------------------------------------------------------------------------
# running
# --------------------------------------------------------------------------------------
class Stop(Exception):
    pass


def test_resume_computes_only_missing_points(regular, tmp_path):
    out = tmp_path / "sweep.csv"
    axes = ["W1.dc_gain=10,100,1000"]
    seen = []

    def stop_after_two(row):
        seen.append(row["point"])
        if len(seen) == 2:
            raise Stop

    with pytest.raises(Stop):
        run_sweep(regular, axes, ("riccati",), out=out, executor="serial", on_row=stop_after_two)
    assert seen == [0, 1]
    on_disk = read_results(out)
    assert list(on_disk["point"]) == [0, 1] and set(on_disk["status"]) == {"ok"}
    # a crash in the middle of writing a line leaves a partial line: dropped, recomputed
    with open(out, "a", encoding="utf-8") as fh:
        fh.write("2,1000.0,riccati,ok,,gimc,0.12")
    computed = []
    df = run_sweep(regular, axes, ("riccati",), out=out, executor="serial",
                   on_row=lambda row: computed.append(row["point"]))
    assert computed == [2]
    assert df.attrs == {"computed": 1, "resumed": 2}
    assert list(df["point"]) == [0, 1, 2]
    assert list(df["W1.dc_gain"]) == [10.0, 100.0, 1000.0]
    assert list(df.columns) == ["point", "W1.dc_gain", *RESULT_COLUMNS]
    # the resumed table is the table of one uninterrupted run (floats round-trip exactly)
    fresh = run_sweep(regular, axes, ("riccati",), executor="serial")
    values = [c for c in df.columns if not c.endswith("_time")]
    pd.testing.assert_frame_equal(df[values], fresh[values])
    # nothing left to do; the file is whole and holds each point once
    again = run_sweep(regular, axes, ("riccati",), out=out, executor="serial")
    assert again.attrs == {"computed": 0, "resumed": 3}
    assert len(read_results(out)) == 3
    # a different option is a different computation
    other = run_sweep(regular, ["W1.dc_gain=10"], ("riccati",), out=out, executor="serial",
                      options={"riccati": {"backoff": 0.02}}, analyse=False)
    assert other.attrs == {"computed": 1, "resumed": 0}
    # a file of another sweep (other columns) is refused, not mixed
    with pytest.raises(LmiGimcError, match="another file"):
        run_sweep(regular, ["W3.corner=20"], ("riccati",), out=out, executor="serial")


def test_failing_points_are_recorded_and_the_sweep_goes_on(seed, regular):
    # K0.gain = 100 makes K0 destabilise G_N: the point is not a valid problem
    df = run_sweep(regular, ["K0.gain=1,100"], ("riccati",), executor="serial")
    assert list(df["status"]) == ["ok", "failed"]
    assert "does not stabilise" in df.loc[1, "reason"]
    assert df.loc[0, "gamma_exact"] > 0 and math.isnan(df.loc[1, "gamma_exact"])
    # the singular seed (W2 empty): Riccati does not apply, youla does
    df = run_sweep(seed, [], ("riccati", "youla"), executor="serial")
    assert list(df["method"]) == ["riccati", "youla"]
    assert df.loc[0, "status"] == "not applicable" and "D12" in df.loc[0, "reason"]
    assert df.loc[1, "status"] == "ok"
    # a method error inside the worker: an explicit γ below the optimum (about 0.875)
    df = run_sweep(regular, [], ("riccati",), executor="serial",
                   options={"riccati": {"gamma": 0.5}})
    assert df.loc[0, "status"] == "failed"
    assert df.loc[0, "reason"].startswith("InfeasibleError")


def test_gimc_and_mixed_sensitivity_rows(regular):
    df = run_sweep(regular, [], ("riccati",), executor="serial")
    row = df.iloc[0]
    assert row["kind"] == "gimc" and row["status"] == "ok" and row["verified"]
    # GIMC analysis columns are filled, and consistent: max improvement >= the value at 1 rad/s
    assert row["rejection_max_db"] >= row["rejection_1rad_db"] > 0
    assert row["rs_margin"] == pytest.approx(1 / row["rs_peak"], rel=1e-12)
    assert row["order"] >= 1 and row["settling_time"] > 0
    sp = load_problem(ROOT / "problems/sp_example_2_11_siso.toml")  # no K0
    df = run_sweep(sp, ["W2.constant=0.1"], ("riccati",), executor="serial")
    row = df.iloc[0]
    assert row["kind"] == "mixed_sensitivity" and row["status"] == "ok"
    for col in ("rejection_max_db", "rs_margin", "iae"):
        assert math.isnan(row[col])


def test_bad_sweep_arguments(regular, tmp_path):
    with pytest.raises(LmiGimcError, match="unknown executor"):
        run_sweep(regular, [], ("riccati",), executor="threads")
    with pytest.raises(LmiGimcError, match="unknown method"):
        run_sweep(regular, [], ("ricatti",), executor="serial")
    with pytest.raises(LmiGimcError, match="not run"):
        run_sweep(regular, [], ("riccati",), executor="serial", options={"lmi": {}})
    with pytest.raises(LmiGimcError, match=r"\.csv or \.parquet"):
        run_sweep(regular, [], ("riccati",), executor="serial", out=tmp_path / "x.txt")


def _values(df):
    return df[["point", "W1.dc_gain", "method", "status", *COMPARED]]


def _executor_rtol(col: str) -> float:
    return POLE_RTOL if col == "fastest_pole" else EXECUTOR_RTOL


def test_executors_give_identical_results(regular, tmp_path):
    from distributed import LocalCluster

    axes = ["W1.dc_gain=10,1000"]
    methods = ("riccati", "lmi")
    serial = run_sweep(regular, axes, methods, executor="serial")
    local = run_sweep(regular, axes, methods, executor="local", workers=2,
                      out=tmp_path / "local.csv")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        dask = run_sweep(regular, axes, methods, executor="dask",
                         scheduler=cluster.scheduler_address)
    assert list(serial["method"]) == [*methods, *methods]
    # whatever each method gives at these points (a solver failure included), every executor
    # must give the same; the Riccati rows at least are designs
    assert set(serial[serial["method"] == "riccati"]["status"]) == {"ok"}
    for other in (local, dask):
        pd.testing.assert_frame_equal(_values(other)[["point", "W1.dc_gain", "method",
                                                      "status"]],
                                      _values(serial)[["point", "W1.dc_gain", "method",
                                                       "status"]])
        for col in COMPARED:
            np.testing.assert_allclose(other[col], serial[col], rtol=_executor_rtol(col),
                                       atol=0, err_msg=col)
    # and what the local executor wrote reads back as the same table
    np.testing.assert_array_equal(read_results(tmp_path / "local.csv")["gamma_exact"],
                                  local.sort_values(["point", "method"])["gamma_exact"])


def test_killed_worker_loses_no_finished_row(regular, tmp_path):
    # sweep_helpers.crash_on_large_w1 kills its process (os._exit) at W1.dc_gain = 1e4
    out = tmp_path / "crash.csv"
    df = run_sweep(regular, ["W1.dc_gain=10,100,10000"], ("sweep_helpers:crash_on_large_w1",),
                   executor="local", workers=2, out=out, analyse=False)
    assert list(df["status"]) == ["ok", "ok", "failed"]
    assert "worker process died" in df.loc[2, "reason"]
    assert df.loc[0, "gamma_exact"] > 0 and df.loc[1, "gamma_exact"] > 0
    assert len(read_results(out)) == 3  # every row, the finished ones and the crash, on disk


def test_parquet_results(regular, tmp_path):
    pytest.importorskip("pyarrow")
    out = tmp_path / "sweep.parquet"
    a = run_sweep(regular, ["W1.dc_gain=10,100"], ("riccati",), executor="serial", out=out)
    assert out.exists() and not (tmp_path / "sweep.parquet.partial.csv").exists()
    b = run_sweep(regular, ["W1.dc_gain=10,100"], ("riccati",), executor="serial", out=out)
    assert b.attrs == {"computed": 0, "resumed": 2}
    np.testing.assert_array_equal(a["gamma_exact"], b["gamma_exact"])
    np.testing.assert_array_equal(read_results(out)["gamma_exact"], a["gamma_exact"])


# --------------------------------------------------------------------------------------
# plots
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def table(regular):
    return run_sweep(regular, ["W1.dc_gain=10,1000", "W3.corner=20,150"], ("riccati",),
                     executor="serial")


def test_plots(table, tmp_path):
    from lmi_gimc.plotting import plot_sweep_1d, plot_sweep_2d, plot_tradeoff

    one = table[table["W3.corner"] == 20.0]
    fig = plot_sweep_1d(one, "W1.dc_gain")
    ax = fig.axes[0]
    assert len(ax.lines) == 1  # one method
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), one["gamma_exact"])
    assert "γ" in ax.get_ylabel() and "W1" in ax.get_xlabel()
    assert ax.get_xscale() == "log"  # 10 to 1000
    fig.savefig(tmp_path / "sweep_1d.png")
    # with a second swept parameter in the table: one line per (method, corner)
    assert len(plot_sweep_1d(table, "W1.dc_gain").axes[0].lines) == 2

    fig = plot_sweep_2d(table, "W1.dc_gain", "W3.corner")
    ax = fig.axes[0]
    (mesh,) = ax.collections
    assert mesh.get_array().shape == (2, 2)
    assert len(fig.axes) == 2  # the map and its colour bar
    assert "rad/s" in ax.get_ylabel()
    assert len(ax.texts) == 4  # each cell annotated
    fig.savefig(tmp_path / "sweep_2d.png")

    fig = plot_tradeoff(one, annotate="W1.dc_gain")
    ax = fig.axes[0]
    assert len(ax.lines) == 2  # the method's curve and the small-gain limit
    assert "dB" in ax.get_ylabel() and "margin" in ax.get_xlabel()
    fig.savefig(tmp_path / "tradeoff.png")
    for name in ("sweep_1d.png", "sweep_2d.png", "tradeoff.png"):
        assert (tmp_path / name).stat().st_size > 10_000

    both = pd.concat([table, table.assign(method="other")])
    with pytest.raises(LmiGimcError, match="method="):
        plot_sweep_2d(both, "W1.dc_gain", "W3.corner")
