"""Warnings are kept beside the figures (compare rows, a sweep's ``warnings`` column), per
thread; Ctrl-C stops a local sweep cleanly and keeps its finished rows."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import warnings
from pathlib import Path

import pandas as pd
import pytest
from conftest import seed_plant

import lmi_gimc as lg
from lmi_gimc.outcome import record_warnings
from lmi_gimc.sweep import read_results

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
# One refinement pass on a 20-point grid: the Youla method stops before its grid bound
# meets the exact norm and says so with a RuntimeWarning.
UNREFINED = {"youla": {"max_iter": 1, "n_grid": 20}}
REFINEMENT = "RuntimeWarning: Youla grid refinement stopped"


@pytest.fixture(scope="module")
def regular():
    seed = lg.load_problem(ROOT / "problems" / "hydraulic_actuator.toml")
    return seed.with_params({"W2.constant": 0.1})


def test_record_warnings_keeps_each_threads_own():
    barrier = threading.Barrier(2)
    logs: dict[str, list[str]] = {}

    def work(name: str) -> None:
        with record_warnings() as log:
            barrier.wait()
            for i in range(50):
                warnings.warn(f"{name} {i}", UserWarning, stacklevel=1)
            barrier.wait()
        logs[name] = [str(w.message) for w in log]

    threads = [threading.Thread(target=work, args=(n,)) for n in ("a", "b")]
    with warnings.catch_warnings(record=True) as outside:
        warnings.simplefilter("default")
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    # every warning of a thread in its own log, once each, none in the other's or outside
    assert logs == {n: [f"{n} {i}" for i in range(50)] for n in ("a", "b")}
    assert outside == []


def test_compare_row_keeps_the_warnings_of_its_method():
    with warnings.catch_warnings(record=True) as outside:
        warnings.simplefilter("always")
        (row,) = lg.compare((seed_plant(0.1), 1, 1), ("youla",), options=UNREFINED)
    assert any(w.startswith(REFINEMENT) for w in row.warnings)
    assert row.to_dict()["warnings"] == row.warnings
    assert outside == []  # kept on the row, not printed


def test_sweep_rows_keep_the_warnings_of_each_point(regular):
    with warnings.catch_warnings(record=True) as outside:
        warnings.simplefilter("default")
        df = lg.run_sweep(regular, ["W1.dc_gain=10,100"], ("youla", "riccati"),
                          executor="serial", progress=False, options=UNREFINED)
    youla = df[df["method"] == "youla"]
    # the same warning from the same line at both points: recorded at each
    assert all(REFINEMENT in w for w in youla["warnings"])
    assert df[df["method"] == "riccati"]["warnings"].isna().all()
    assert outside == []


def test_dask_worker_with_threads_gives_the_serial_table(regular):
    from distributed import LocalCluster

    axes = ["W1.dc_gain=10,30,100,300"]
    serial = lg.run_sweep(regular, axes, ("youla", "riccati"), executor="serial",
                          progress=False, options=UNREFINED, analyse=False)
    with LocalCluster(n_workers=1, threads_per_worker=3, processes=True,
                      dashboard_address=":0") as cluster:
        dask = lg.run_sweep(regular, axes, ("youla", "riccati"), executor="dask",
                            scheduler=cluster.scheduler_address, progress=False,
                            options=UNREFINED, analyse=False)
    same = ["point", "W1.dc_gain", "method", "status", "reason", "gamma_claimed",
            "gamma_exact", "verified"]
    # threads share the process; each point's numbers are its own (equal to the serial
    # run's up to the BLAS rounding that test_sweep allows across executors)
    pd.testing.assert_frame_equal(dask[same], serial[same], check_exact=False, rtol=1e-9)
    # and so are its warnings (each names its point's own norms): the serial row's, or
    # none where another thread's problem parser had the process's warnings silenced at
    # that moment (docs/sweep.md, "Warnings")
    for mine, ref in zip(dask["warnings"], serial["warnings"], strict=True):
        assert pd.isna(mine) or mine == ref


INTERRUPTED_SWEEP = textwrap.dedent("""
    import signal
    import sys
    import threading
    import time
    import lmi_gimc as lg
    from lmi_gimc.sweep import SweepInterrupted, run_sweep

    def interrupt_a_helper_thread():
        # once the main thread waits on the workers again, SIGINT to one of the pool's
        # own threads, as the kernel may deliver a terminal's Ctrl-C
        time.sleep(0.5)
        me, main = threading.current_thread(), threading.main_thread()
        other = next(t for t in threading.enumerate() if t not in (me, main))
        signal.pthread_kill(other.ident, signal.SIGINT)

    if __name__ == "__main__":
        problem = lg.load_problem(sys.argv[1]).with_params({"W2.constant": 0.1})
        rows = []

        def on_row(row):
            print("row", row["point"], row["status"], flush=True)
            rows.append(row)
            if len(rows) == 2 and sys.argv[3] == "thread":
                threading.Thread(target=interrupt_a_helper_thread, daemon=True).start()

        try:
            run_sweep(problem, ["W1.dc_gain=10,10000,100"],
                      ("sweep_helpers:slow_on_large_w1",), executor="local", workers=2,
                      out=sys.argv[2], analyse=False, progress=False, on_row=on_row)
        except SweepInterrupted as err:
            print("interrupted", len(err.table), flush=True)
            sys.exit(130)
        print("finished", flush=True)
""")


@pytest.mark.parametrize("target", ["group", "thread"])
def test_ctrl_c_stops_a_local_sweep_and_keeps_its_finished_rows(tmp_path, target):
    # points 0 and 2 are quick, point 1 sleeps (sweep_helpers.slow_on_large_w1, 120 s):
    # after the two quick rows one worker waits idle for work and the other is inside
    # point 1. "group": SIGINT to the process group, as a terminal sends it; "thread": to
    # a helper thread of the sweep process only (the kernel may pick any thread)
    script = tmp_path / "sweep_script.py"
    script.write_text(INTERRUPTED_SWEEP)
    out = tmp_path / "rows.csv"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(TESTS)])}
    # a session of its own: the signal goes to the whole process group, as a terminal's
    # Ctrl-C reaches the parent and its workers alike
    proc = subprocess.Popen([sys.executable, str(script),
                             str(ROOT / "problems" / "hydraulic_actuator.toml"), str(out), target],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)
    try:
        lines = [proc.stdout.readline().strip() for _ in range(2)]
        assert all(ln.startswith("row ") for ln in lines), (lines, proc.stderr.read())
        if target == "group":
            os.killpg(proc.pid, signal.SIGINT)
        rest, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    lines += rest.splitlines()
    assert proc.returncode == 130, (lines, err)
    assert lines == ["row 0 ok", "row 2 ok", "interrupted 2"]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    # the finished rows are on disk; the interrupted point is not recorded (as failed or
    # otherwise), so running the sweep again computes just that one
    kept = read_results(out)
    assert list(kept["point"]) == [0, 2] and set(kept["status"]) == {"ok"}


def test_sequential_recorders_restore_showwarning():
    """After two recorders in a row the process's showwarning is the original again, and
    a warning outside any recorder reaches it (no self-referential chain)."""
    seen = []
    saved = warnings.showwarning
    warnings.showwarning = lambda message, *args, **kwargs: seen.append(str(message))
    try:
        mine = warnings.showwarning
        for _ in range(2):
            with record_warnings() as log:
                warnings.warn("inside", UserWarning)
            assert [str(m.message) for m in log] == ["inside"]
        assert warnings.showwarning is mine
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.warn("outside", UserWarning)
        assert seen == ["outside"]
    finally:
        warnings.showwarning = saved
