"""The command line: design summary, JSON, report files, clear errors with exit code 2."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lmi_gimc.cli import main

ROOT = Path(__file__).resolve().parents[1]
SEED = str(ROOT / "problems" / "hydraulic_actuator.toml")
# The regular variant (W2 = 0.1) with the Riccati method designs in ~0.1 s.
FAST = ["--method", "riccati", "--param", "W2.constant=0.1"]


def test_design_prints_summary(capsys):
    assert main(["design", SEED, *FAST]) == 0
    out = capsys.readouterr().out
    for text in ("gamma (exact H∞ norm)", "Q order", "robust stability", "disturbance rejection",
                 "verified"):
        assert text in out


def test_design_json(capsys):
    assert main(["design", SEED, *FAST, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["method"] == "riccati" and data["stable"] is True
    assert data["gamma_exact"] <= data["gamma_target"] * (1 + 1e-6)
    assert data["tracking_deviation"] < 1e-9


def test_singular_riccati_is_a_clear_error(capsys):
    assert main(["design", SEED, "--method", "riccati"]) == 2
    err = capsys.readouterr().err
    assert "D12" in err and "regularize" in err


def test_malformed_problem_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[plant]\nnum = [1.0]\nden = [0.0, 0.0]\n')
    assert main(["design", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "plant" in err and "bad.toml" in err


def test_bad_param_spec(capsys):
    assert main(["design", SEED, "--param", "W2.constant"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err


def test_check_lists_assumptions(capsys):
    assert main(["check", SEED]) == 0
    out = capsys.readouterr().out
    assert "[FAIL] D12 full column rank" in out


def test_report_writes_figures(tmp_path, capsys):
    assert main(["report", SEED, *FAST, "--out", str(tmp_path), "--samples", "3"]) == 0
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == ["fig07_robust_stability.png", "fig08_nominal_performance.png",
                     "fig09_time_response_pi.png", "fig10_time_response_gimc.png",
                     "fig11_comparison.png", "fig12_design_closed_loop.png"]
    assert all((tmp_path / n).stat().st_size > 10_000 for n in names)  # real images
    md = (tmp_path / "report.md").read_text()
    assert "| γ | 0.9593 |" in md and "Why the numbers differ" in md
    assert "Parameters substituted" in md


@pytest.mark.parametrize("argv", [["design"], ["nonsense", SEED]])
def test_usage_errors_exit(argv):
    with pytest.raises(SystemExit):
        main(argv)


def test_warnings_become_notes_after_the_output(capsys):
    # the singular seed cannot be designed at 0.1 % backoff: the LMI method warns, and the
    # CLI reports it once as a note on stderr rather than mid-output
    assert main(["design", SEED, "--backoff", "0.001"]) == 0
    captured = capsys.readouterr()
    assert "gamma (exact H∞ norm)" in captured.out
    notes = [line for line in captured.err.splitlines() if line.startswith("lmi-gimc: note:")]
    assert len(notes) == len(set(notes)) >= 1
    assert "backoff" in captured.err
