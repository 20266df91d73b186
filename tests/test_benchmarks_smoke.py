"""Smoke test of benchmarks/run.py: it runs on tiny sizes and writes every section.

Benchmarks are never part of pass/fail on their numbers; this only checks that the script
runs end to end (``--quick``: one problem, one timed run, n = 6 only) and that its report
has the expected structure.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SECTIONS = (
    "# lmi_gimc benchmarks",
    "## Summary",
    "## End-to-end design time and γ reached",
    "## LMI compile/solve split",
    "## Scaling with the number of states",
    "## Youla SOCP build + solve time",
    "## Peak memory",
    "## Settings and notes",
)


def test_run_quick_writes_report(tmp_path):
    out = tmp_path / "RESULTS.md"
    # 120 s: the quick run takes ~15 s on 2 idle cores; the margin absorbs a loaded machine
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "--out", str(out)],
        capture_output=True, text=True, timeout=120, cwd=str(ROOT))
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = out.read_text(encoding="utf-8")
    for header in SECTIONS:
        assert header in text, f"missing section {header!r}"
    assert proc.stdout.strip() == text.strip()  # the same markdown goes to stdout
    # the machine header names the CPU and the package versions
    assert "- CPU:" in text and "cvxpy" in text and "numpy" in text
    # one row per method of the quick problem (a method's own failure is reported in its
    # row, not a failure of the benchmark: the methods have their own tests)
    lines = text.splitlines()
    for method in ("| lmi_gimc lmi (default", "| lmi_gimc riccati", "| control.hinfsyn",
                   "| dkpy."):
        assert any(line.startswith(method) for line in lines), f"no row {method!r}"
    # the n = 6 scaling row and a fitted-exponent row exist
    assert any(line.startswith("| 6 |") for line in lines)
    assert any(line.startswith("| fitted exponent") for line in lines)


def test_sweep_bench_runs_and_reports_ratios(tmp_path):
    # benchmarks/sweep_bench.py end to end on 3 points, one repetition: the table has the
    # synthesis / bare ratio of each method (a figure, not checked against the target:
    # timings are not pass/fail) and --out writes the same markdown
    out = tmp_path / "SWEEP.md"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "sweep_bench.py"), "--points", "3",
         "--repeat", "1", "--methods", "lmi,youla", "--out", str(out)],
        capture_output=True, text=True, timeout=300, cwd=str(ROOT))
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = out.read_text(encoding="utf-8")
    assert proc.stdout.strip() == text.strip()
    rows = [line for line in text.splitlines() if line.startswith(("| lmi |", "| youla |"))]
    assert len(rows) == 2
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == "3 / 3"  # every point designed and verified
        ratio = float(cells[4].strip("*").rstrip("×"))
        assert ratio >= 1.0  # the method's time includes the solver's


@pytest.mark.slow
def test_stress_campaign_runs_and_classifies(tmp_path):
    out, raw = tmp_path / "STRESS.md", tmp_path / "raw.jsonl"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "stress.py"), "6", "0", "--jobs", "1",
         "--methods", "riccati", "--timeout", "60", "--out", str(out), "--raw", str(raw)],
        capture_output=True, text=True, timeout=300, cwd=str(ROOT))
    assert proc.returncode == 0, proc.stderr[-2000:]
    text = out.read_text(encoding="utf-8")
    for header in ("## Population", "## Verdicts per method", "## Problems with a wrong"):
        assert header in text
    rows = [json.loads(line) for line in raw.read_text().splitlines()]
    assert len(rows) == 6
    for r in rows:
        v = r["verdicts"]["riccati"]
        assert v["status"] in ("ok", "refused")
        assert not v["wrong"]
    # the same raw results judged again give the same verdict table
    again = tmp_path / "again.md"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "stress.py"), "6", "0", "--methods",
         "riccati", "--reclassify", str(raw), "--out", str(again)],
        capture_output=True, text=True, timeout=300, cwd=str(ROOT))
    assert proc.returncode == 0, proc.stderr[-2000:]
    redone = again.read_text(encoding="utf-8")
    assert "re-judged from raw.jsonl" in redone

    def table(t):
        return t.split("## Verdicts per method")[1].split("##")[0]

    assert table(redone) == table(text)
    # results of a method taken from another raw file (here the same one) replace its own
    taken = tmp_path / "taken.md"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "stress.py"), "6", "0", "--methods",
         "riccati", "--reclassify", str(raw), "--take", f"{raw}:riccati", "--out",
         str(taken)], capture_output=True, text=True, timeout=300, cwd=str(ROOT))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "riccati from raw.jsonl" in taken.read_text(encoding="utf-8")
    assert table(taken.read_text(encoding="utf-8")) == table(text)


def _stress_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("stress", ROOT / "benchmarks" / "stress.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_youla_gap_on_a_singular_draw_is_measured_against_the_lmi_infimum():
    """No consensus reference on a singular draw (no Riccati, no slycot): the Youla norm
    is measured against the LMI's γ_opt, not against the best verified norm (its own)."""
    stress = _stress_module()
    res = {"lmi": {"status": "ok", "gamma_opt": 0.5, "accuracy": 1e-6, "gamma": 1.06,
                   "stable": True},
           "youla": {"status": "ok", "gamma_opt": 0.84, "accuracy": 0.01, "gamma": 0.85,
                     "stable": True},
           "riccati": {"status": "error", "refusal": True}}
    out = stress.classify(res, 0.0)
    assert out["reference"] is None and out["best_verified"] == 0.85
    assert out["verdicts"]["youla"]["gap"] == pytest.approx(0.85 / 0.5 - 1)
    assert not out["verdicts"]["lmi"]["wrong"]
