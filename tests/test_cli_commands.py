"""Every subcommand with every option on every shipped problem file, as a user runs them.

Each command runs in its own process (``python -m lmi_gimc.cli`` with this worktree on
PYTHONPATH), so what is checked is what a user sees: the exit code, the output, and never
a Python traceback -- also for Ctrl-C during a sweep and for a closed output pipe. Options
are combined so that each (subcommand, option, file) is exercised at least once, the values
of choice options spread over the files; the Youla designs of the two MIMO problems (the
slowest commands) are marked ``slow`` (``-m "not slow"`` leaves them out).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import lmi_gimc as lg
from lmi_gimc.gimc_design import problem_plant
from lmi_gimc.report import GIMC_FIGURES, PLAIN_FIGURES

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"

# Per shipped file: a parameter substitution, a two-value sweep axis and a sample time
# (the problem's time unit: seconds, minutes for the distillation column) for --dt.
FILES = {
    "hydraulic_actuator": {"param": "W2.constant=0.1", "axis": "W1.dc_gain=50,100",
                           "dt": "1e-5"},
    "sp_distillation_lv": {"param": "W1.scale=1.0", "axis": "K0.gain=0.5,1", "dt": "0.05"},
    "sp_example_2_11_siso": {"param": "W2.constant=0.5", "axis": "W2.constant=0.3,1",
                             "dt": "0.005"},
    "sp_example_3_8_mimo": {"param": "W2.constant=1.5", "axis": "W2.constant=1,3",
                            "dt": "0.01"},
    "unstable_nmp_gimc": {"param": "W2.constant=0.2", "axis": "W2.constant=0.1,0.3",
                          "dt": "0.01"},
}
#: shipped files whose [design] table constrains the design (robust GIMC): designed with
#: the methods that take constraints, in their own tests below
CONSTRAINED = ("hydraulic_actuator_robust",)
SLOW = pytest.mark.slow


def _env(**extra) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "100", **extra}


def cli(*args: str, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "lmi_gimc.cli", *args], capture_output=True,
                          text=True, env=env or _env(), timeout=timeout, cwd=ROOT)


def assert_clean(proc: subprocess.CompletedProcess, code: int) -> None:
    """The exit code, and no traceback or internal error anywhere in the output."""
    both = proc.stdout + proc.stderr
    assert proc.returncode == code, both[-3000:]
    assert "Traceback" not in both and "internal error" not in both, both[-3000:]


def _file(name: str) -> str:
    return str(PROBLEMS / f"{name}.toml")


def _form(name: str) -> list[str]:
    """--form for the GIMC problems (the plain ones refuse it, see test_cli.py)."""
    return ["--form", "open"] if lg.load_problem(_file(name)).K0 is not None else []


def _substituted(name: str):
    key, value = FILES[name]["param"].split("=")
    return lg.load_problem(_file(name)).with_params({key: float(value)})


def test_every_shipped_problem_file_is_covered():
    assert sorted([*FILES, *CONSTRAINED]) == sorted(p.stem for p in PROBLEMS.glob("*.toml"))


def test_design_of_the_constrained_file():
    proc = cli("design", _file("hydraulic_actuator_robust"), "--method", "youla", "--json")
    assert_clean(proc, 0)
    data = json.loads(proc.stdout)
    assert data["verified"] and data["constraints"]["verified"]
    assert data["robust_stability"]["GIMC"]["peak"] <= 1 + 1e-6
    assert data["control_gain"]["GIMC"] <= 10 * (1 + 1e-6)
    refused = cli("design", _file("hydraulic_actuator_robust"), "--method", "riccati")
    assert refused.returncode != 0 and "Traceback" not in refused.stderr
    assert "need method 'lmi' or 'youla'" in refused.stderr


@pytest.mark.parametrize("name", sorted(FILES))
def test_check(name):
    proc = cli("check", _file(name), "--param", FILES[name]["param"], *_form(name))
    P, nmeas, ncon, _ = problem_plant(_substituted(name))
    failed = lg.failed_assumptions(P, nmeas, ncon)
    assert_clean(proc, 1 if failed else 0)
    assert proc.stdout.count("[ok  ]") + proc.stdout.count("[FAIL]") == len(
        lg.check_assumptions(P, nmeas, ncon))
    assert "method='" not in proc.stdout  # options are spelt as on the command line


@pytest.mark.parametrize("name", sorted(FILES))
def test_design_with_every_option(name, tmp_path):
    spec = FILES[name]
    proc = cli("design", _file(name), "--method", "riccati", "--backoff", "0.02",
               "--regularize", "1e-3", "--param", spec["param"], *_form(name), "--json",
               "--save", str(tmp_path), "--dt", spec["dt"], "--discretize", "tustin",
               "--prewarp", "peak")
    assert_clean(proc, 0)
    data = json.loads(proc.stdout)
    gimc = lg.load_problem(_file(name)).K0 is not None
    part = "Q" if gimc else "K"
    assert set(data["state_space"]) == {"K", part, f"{part}_discrete"} if gimc else \
        set(data["state_space"]) == {"K", "K_discrete"}
    assert data["verified"] and data["discrete"]["stable"]
    assert data["state_space"][f"{part}_discrete"]["dt"] == float(spec["dt"])
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted(Path(f).name for f in data["files"])
    assert "manifest.json" in written and f"{part}_discrete.mat" in written


@pytest.mark.parametrize("name", sorted(FILES))
def test_report_with_every_option(name, tmp_path):
    spec = FILES[name]
    # zero-order hold for two files, Tustin with an explicit prewarping for the other two
    sampling = ["--discretize", "zoh"] if name < "sp_e" else ["--discretize", "tustin",
                                                              "--prewarp", "1.0"]
    proc = cli("report", _file(name), "--method", "riccati", "--backoff", "0.05",
               "--regularize", "1e-3", "--param", spec["param"], *_form(name), "--dt",
               spec["dt"], *sampling, "--samples", "2", "--out", str(tmp_path))
    assert_clean(proc, 0)
    figures = GIMC_FIGURES if _form(name) else PLAIN_FIGURES
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(figures)
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "## Implementability" in md and "Parameters substituted" in md
    assert all(f"({f})" in md for f in figures)  # every figure is referenced
    assert ("ZOH, T = " if name < "sp_e" else "Tustin prewarped at 1 rad/s, T = ") in md


@pytest.mark.parametrize("name", sorted(FILES))
def test_compare_with_every_option(name):
    proc = cli("compare", _file(name), "--methods", "lmi", "riccati", "--backoff", "0.02",
               "--regularize", "1e-3", "--param", FILES[name]["param"], *_form(name), "--json")
    assert_clean(proc, 0)
    rows = json.loads(proc.stdout)
    assert [r["base_method"] for r in rows][:2] == ["lmi", "riccati"]
    assert rows[0]["status"] == "ok"


def test_compare_markdown_footnotes_speak_cli():
    proc = cli("compare", _file("hydraulic_actuator"), "--methods", "lmi", "riccati", "youla")
    assert_clean(proc, 0)
    notes = [line for line in proc.stdout.splitlines() if re.match(r"\d+\. ", line)]
    assert len(notes) == 1 and notes[0].count("D12 full column rank") == 1
    assert "--regularize EPS" in notes[0] and "regularize=" not in notes[0]


def _summary_line(stdout: str) -> re.Match:
    match = re.search(r"^(\d+) rows in (.+): (\d+) resumed, (\d+) computed now$", stdout, re.M)
    assert match, stdout
    return match


@pytest.mark.parametrize("name, executor", [
    ("hydraulic_actuator", "local"), ("sp_distillation_lv", "serial"),
    ("sp_example_2_11_siso", "serial"), ("sp_example_3_8_mimo", "serial")])
def test_sweep_with_every_option_resumes(name, executor, tmp_path):
    out = tmp_path / "sweep.csv"
    argv = ["sweep", _file(name), "--param", FILES[name]["axis"], "--methods", "lmi",
            "riccati", "--backoff", "0.02", "--regularize", "1e-3", *_form(name), "--out",
            str(out), "--executor", executor, "--no-progress"]
    if executor == "local":
        argv += ["--workers", "1"]
    first = cli(*argv)
    assert_clean(first, 0)
    m = _summary_line(first.stdout)
    assert (int(m[1]), int(m[3]), int(m[4])) == (4, 0, 4)
    if executor == "local":  # a second run finds every row in the file
        again = cli(*argv)
        assert_clean(again, 0)
        m = _summary_line(again.stdout)
        assert (int(m[1]), int(m[3]), int(m[4])) == (4, 4, 0)


@SLOW
def test_sweep_over_the_control_bound_draws_the_trade_off(tmp_path):
    out, fig = tmp_path / "cb.csv", tmp_path / "cb.png"
    proc = cli("sweep", _file("hydraulic_actuator_robust"), "--param",
               "design.control_bound=3,100", "--method", "youla", "--out", str(out),
               "--figure", str(fig), "--executor", "serial", "--no-progress")
    assert_clean(proc, 0)
    assert fig.stat().st_size > 10_000 and "figure written" in proc.stdout
    t = lg.sweep.read_results(out).sort_values("design.control_bound")
    assert list(t["status"]) == ["ok", "ok"]
    assert (t["rs_peak"] <= 1 + 1e-6).all()  # robustly stable at every bound
    assert (t["control_gain"] <= t["design.control_bound"] * (1 + 1e-6)).all()
    low, high = t["rejection_100mrad_db"]
    assert 0 < low < high  # a looser bound on the control buys rejection


def test_sweep_figure_needs_one_axis():
    proc = cli("sweep", _file("sp_example_2_11_siso"), "--param", "W2.constant=0.3,1",
               "--param", "W1.scale=1,2", "--figure", "x.png", "--no-progress")
    assert_clean(proc, 2)
    assert "--figure draws a sweep over one axis" in proc.stderr


def test_sweep_on_a_local_dask_cluster_to_parquet(tmp_path):
    out = tmp_path / "sweep.parquet"
    proc = cli("sweep", _file("sp_example_2_11_siso"), "--param", "W2.constant=0.3,1",
               "--methods", "riccati", "--executor", "dask", "--workers", "1", "--out",
               str(out), "--no-progress")
    assert_clean(proc, 0)
    assert _summary_line(proc.stdout)[4] == "2"
    assert len(lg.sweep.read_results(out)) == 2


def test_sweep_unreachable_scheduler_is_one_line():
    env = _env(DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="2s")
    proc = cli("sweep", _file("sp_example_2_11_siso"), "--param", "W2.constant=0.3,1",
               "--methods", "riccati", "--executor", "dask", "--scheduler",
               "tcp://127.0.0.1:9", env=env)
    assert_clean(proc, 2)
    assert proc.stderr.strip().count("\n") == 0
    assert "cannot connect to the Dask scheduler 'tcp://127.0.0.1:9'" in proc.stderr


def _rows_on_disk(path: Path) -> int:
    if not path.exists():
        return 0
    return max(0, len(path.read_text(encoding="utf-8").splitlines()) - 1)


def test_sigint_during_a_sweep_keeps_the_rows_and_says_so(tmp_path):
    out = tmp_path / "sweep.csv"
    argv = [sys.executable, "-m", "lmi_gimc.cli", "sweep", _file("hydraulic_actuator"),
            "--param", "W1.dc_gain=10:1000:log6", "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env(), cwd=ROOT, start_new_session=True)
    deadline = time.monotonic() + 120
    while _rows_on_disk(out) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole process group
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stdout + stderr
    m = re.fullmatch(r"lmi-gimc: interrupted: (\d+) rows kept in (.+); rerun the same "
                     r"command to resume", stderr.strip())
    assert m, stderr
    kept = int(m[1])
    assert m[2] == str(out) and kept == _rows_on_disk(out) >= 1
    total = 6
    again = cli(*argv[3:])
    assert_clean(again, 0)
    m = _summary_line(again.stdout)
    assert (int(m[1]), int(m[3]), int(m[4])) == (total, kept, total - kept)


def test_closed_output_pipe_is_quiet():
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written (as `| head` that quit)
    try:
        proc = subprocess.run([sys.executable, "-m", "lmi_gimc.cli", "design",
                               _file("hydraulic_actuator"), "--method", "riccati", "--param",
                               "W2.constant=0.1"], stdout=write, stderr=subprocess.PIPE,
                              text=True, env=_env(), cwd=ROOT, timeout=300)
    finally:
        os.close(write)
    assert proc.returncode == 141
    assert proc.stderr == ""


def test_head_of_the_output():
    shell = (f"set -o pipefail; {sys.executable} -m lmi_gimc.cli check "
             f"{_file('sp_example_2_11_siso')} | head -4")
    proc = subprocess.run(["bash", "-c", shell], capture_output=True, text=True, env=_env(),
                          cwd=ROOT, timeout=300)
    assert proc.returncode in (0, 141)  # 141 when head closed the pipe before the end
    assert len(proc.stdout.splitlines()) == 4 and "Traceback" not in proc.stderr


def test_version():
    proc = cli("--version")
    assert_clean(proc, 0)
    assert proc.stdout.strip() == f"lmi-gimc {lg.__version__}"


@pytest.mark.parametrize("name", ["hydraulic_actuator", "sp_example_2_11_siso"])
def test_youla_design(name):
    assert_clean(cli("design", _file(name), "--method", "youla"), 0)


@SLOW
@pytest.mark.parametrize("name", ["sp_distillation_lv", "sp_example_3_8_mimo"])
def test_youla_design_slow(name):
    assert_clean(cli("design", _file(name), "--method", "youla"), 0)
