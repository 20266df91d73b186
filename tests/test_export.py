"""Controller files and sampled implementations (lmi_gimc.export).

The round trip is exact (the files keep every digit), so a loaded controller gives the
design's exact closed-loop norm to rounding of the norm computation (1e-9 relative). The
sampled implementation is checked against independent computations: the ZOH-sampled design
plant built here with python-control, the frequency response at the prewarping frequency,
the DC gain a ZOH keeps, and a dense evaluation of the sampled loop on the unit circle.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import control as ct
import numpy as np
import pytest
import scipy.io

import lmi_gimc as lg
from lmi_gimc.errors import LmiGimcError
from lmi_gimc.export import (
    CONTROLLER_SUFFIXES,
    discrete_implementation,
    load_controller,
    save_controller,
    statespace_to_dict,
)
from lmi_gimc.report import format_summary

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "problems" / "hydraulic_actuator.toml"


def _seed_plant(problem):
    return lg.gimc_plant(problem.plant, problem.K0, problem.W1, problem.W2, problem.W3)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """`lmi-gimc design problems/hydraulic_actuator.toml --save out/ --dt 1e-4`, run as a
    user runs it."""
    out = tmp_path_factory.mktemp("out")
    proc = subprocess.run([sys.executable, "-m", "lmi_gimc.cli", "design", str(SEED),
                           "--save", str(out), "--dt", "1e-4"], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT, timeout=300)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    return out, proc.stdout, json.loads((out / "manifest.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize("suffix", CONTROLLER_SUFFIXES)
def test_saved_q_gives_the_designs_exact_norm(saved, suffix):
    out, _, manifest = saved
    P = _seed_plant(lg.load_problem(SEED))
    Q = load_controller(out / f"Q{suffix}")
    K = load_controller(out / f"K{suffix}")
    assert Q.dt == 0 and K.dt == 0 and Q.nstates == manifest["systems"]["Q"]["states"]
    gamma = manifest["gamma_exact"]
    for controller in (lg.controller_from_q(Q), K):
        CL = lg.lft(P, controller, 1, 1)
        assert lg.is_stable(CL)
        assert abs(lg.hinf_norm(CL) - gamma) <= 1e-9 * gamma


def test_mat_file_opens_with_scipy_loadmat(saved):
    out, _, _ = saved
    for name in ("K", "Q", "Q_discrete"):
        data = scipy.io.loadmat(out / f"{name}.mat")
        assert {"A", "B", "C", "D", "Ts"} <= set(data)
        n = data["A"].shape[0]
        assert data["A"].shape == (n, n) and data["B"].shape == (n, 1)
        assert data["C"].shape == (1, n) and data["D"].shape == (1, 1)
        ts = float(data["Ts"].squeeze())
        assert ts == (1e-4 if name == "Q_discrete" else 0.0)


def test_json_file_is_plain_state_space(saved):
    out, _, _ = saved
    data = json.loads((out / "Q.json").read_text(encoding="utf-8"))
    assert set(data) == {"A", "B", "C", "D", "dt"} and data["dt"] == 0.0
    assert all(isinstance(x, float) for row in data["A"] for x in row)


def test_discrete_q_is_verified_and_its_loss_reported(saved):
    out, stdout, manifest = saved
    disc = manifest["discrete"]
    assert disc["method"] == "tustin" and disc["dt"] == 1e-4 and disc["stable"]
    Qd = load_controller(out / "Q_discrete.json")
    assert Qd.dt == 1e-4
    # independent: the design plant sampled by ZOH with python-control, the loop closed here
    P = _seed_plant(lg.load_problem(SEED))
    Pd = ct.sample_system(P, 1e-4, method="zoh")
    CL = lg.lft(Pd, lg.controller_from_q(Qd), 1, 1)
    assert lg.is_stable(CL)
    gamma_d = lg.hinf_norm(CL)
    assert abs(gamma_d - disc["gamma_discrete"]) <= 1e-9 * gamma_d
    # no grid point of the unit circle exceeds it, and the reported peak reaches it
    w = np.concatenate([np.logspace(-3, math.log10(math.pi / 1e-4), 4000),
                        [disc["peak_frequency"]]])
    sigma = np.linalg.svd(lg.frequency_response(CL, w), compute_uv=False)[:, 0]
    # σ̄ on this realisation is good to eps·cond(A) (hinf_norm's documented accuracy:
    # poles at |z| = 1 - 5e-5 and a high-gain Q make cond(A) ~ 1e11)
    rtol = max(1e-9, np.finfo(float).eps * np.linalg.cond(np.asarray(CL.A)))
    assert sigma.max() <= gamma_d * (1 + rtol)
    assert sigma[-1] >= gamma_d * (1 - rtol)
    loss = disc["gamma_discrete"] / disc["gamma_continuous"] - 1
    assert abs(disc["loss"] - loss) <= 1e-12 and abs(loss) < 1e-3
    assert f"loss {100 * loss:+.3g} %" in stdout


@pytest.fixture(scope="module")
def regular():
    problem = lg.load_problem(SEED).with_params({"W2.constant": 0.1})
    return lg.design_problem(problem, "riccati")


def test_tustin_prewarping_matches_at_the_prewarp_frequency(regular):
    for w0 in (1.0, 50.0, 300.0):
        di = discrete_implementation(regular, 1e-3, prewarp=w0)
        assert di.prewarp == w0
        hc = lg.frequency_response(regular.Q, [w0])[0, 0, 0]
        hd = lg.frequency_response(di.system, [w0])[0, 0, 0]
        assert abs(hd - hc) <= 1e-9 * abs(hc)


def test_zoh_keeps_the_dc_gain(regular):
    di = discrete_implementation(regular, 1e-3, method="zoh")
    assert di.prewarp is None and di.method == "zoh"
    hc = lg.frequency_response(regular.Q, [0.0])[0, 0, 0]
    hd = lg.frequency_response(di.system, [0.0])[0, 0, 0]
    assert abs(hd - hc) <= 1e-9 * abs(hc)


def test_the_loss_vanishes_as_the_sample_time_shrinks(regular):
    losses = [discrete_implementation(regular, dt).loss for dt in (1e-3, 1e-4, 1e-5)]
    assert all(math.isfinite(x) for x in losses)
    assert abs(losses[0]) > abs(losses[1]) > abs(losses[2]) and abs(losses[2]) < 1e-3


def test_plain_design_discretises_k(tmp_path):
    problem = lg.load_problem(ROOT / "problems" / "sp_example_2_11_siso.toml")
    md = lg.design_problem(problem, "riccati")
    di = discrete_implementation(md, 0.005)
    assert di.name == "K" and di.stable
    files = lg.export.export_design(md, tmp_path, discrete=di)
    assert sorted(p.name for p in files) == sorted(
        [f"{n}{s}" for n in ("K", "K_discrete") for s in CONTROLLER_SUFFIXES] + ["manifest.json"])
    K = load_controller(tmp_path / "K.npz")
    CL = lg.lft(md.design.plant, K, md.design.nmeas, md.design.ncon)
    assert abs(lg.hinf_norm(CL) - md.design.gamma) <= 1e-9 * md.design.gamma


def test_bad_discretisation_requests(regular):
    with pytest.raises(LmiGimcError, match="dt"):
        discrete_implementation(regular, 0.0)
    with pytest.raises(LmiGimcError, match="prewarp"):
        discrete_implementation(regular, 1e-3, prewarp=math.pi / 1e-3)
    with pytest.raises(LmiGimcError, match="method"):
        discrete_implementation(regular, 1e-3, method="euler")
    di = discrete_implementation(regular, 1e-3)
    sampled = lg.design_problem(lg.load_problem(SEED).with_params({"W2.constant": 0.1}),
                                "riccati")
    sampled.design.plant = ct.sample_system(sampled.design.plant, 1e-3)
    with pytest.raises(LmiGimcError, match="already in discrete time"):
        discrete_implementation(sampled, 1e-4)
    assert di.stable


def _random_system(rng, n, p, m, dt):
    return ct.ss(rng.standard_normal((n, n)), rng.standard_normal((n, m)),
                 rng.standard_normal((p, n)), rng.standard_normal((p, m)), dt)


@pytest.mark.parametrize("suffix", CONTROLLER_SUFFIXES)
@pytest.mark.parametrize("seed", range(4))
def test_round_trip_is_exact(tmp_path, suffix, seed):
    rng = np.random.default_rng(seed)
    n, p, m = int(rng.integers(0, 5)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    dt = [0, 0.01, 1e-6, 0][seed]
    sys_ = _random_system(rng, n, p, m, dt) * float(10.0 ** rng.integers(-8, 9))
    back = load_controller(save_controller(sys_, tmp_path / f"c{suffix}"))
    for a, b in zip(lg.systems.ss_matrices(sys_), lg.systems.ss_matrices(back), strict=True):
        assert a.shape == b.shape and np.array_equal(a, b)
    assert back.dt == sys_.dt


@pytest.mark.parametrize("data, key", [
    ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]]}, "[dt]"),
    ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]], "dt": 0}, "[D]"),
    ({"A": [[0.0, 1.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]], "dt": 0}, "[A]"),
    ({"A": [[0.0]], "B": [[1.0], [2.0]], "C": [[1.0]], "D": [[0.0]], "dt": 0}, "[B]"),
    ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0, 2.0]], "D": [[0.0]], "dt": 0}, "[C]"),
    ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0], [1.0, 2.0]], "dt": 0}, "[D]"),
    ({"A": [["x"]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]], "dt": 0}, "[A]"),
    ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]], "dt": -1}, "[dt]"),
    ({"A": [[0.0]], "B": [[1.0]], "C": [[1.0]], "D": [[0.0]], "dt": "fast"}, "[dt]"),
])
def test_malformed_controller_files_name_file_and_key(tmp_path, data, key):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(LmiGimcError) as err:
        load_controller(path)
    assert "bad.json" in str(err.value) and key in str(err.value)


def test_unreadable_or_unknown_files(tmp_path):
    (tmp_path / "x.json").write_text("{not json", encoding="utf-8")
    (tmp_path / "x.mat").write_bytes(b"not a mat file")
    (tmp_path / "x.npz").write_bytes(b"not a zip archive")
    for name, text in (("x.json", "cannot read"), ("x.mat", "cannot read"),
                       ("x.npz", "cannot read"),
                       ("missing.npz", "no such file"), ("x.txt", "controller files are")):
        with pytest.raises(LmiGimcError, match=text):
            load_controller(tmp_path / name)


def test_non_finite_systems_are_not_exported(tmp_path):
    with pytest.raises(LmiGimcError, match="NaN or infinite"):
        statespace_to_dict(ct.ss([[np.nan]], [[1.0]], [[1.0]], [[0.0]]))
    assert not list(tmp_path.iterdir())


# --------------------------------------------------------------------------------------
# the whole GIMC controller, sampled, on the sampled plant
# --------------------------------------------------------------------------------------
UNSTABLE = ROOT / "problems" / "unstable_nmp_gimc.toml"


def _loop_poles(Gd, Cd) -> np.ndarray:
    """Poles of ZOH(G) under u = C_d [r; y] at r = 0, by python-control's feedback
    (positive: u = C_y y), independently of lmi_gimc.gimc.feedback_loop."""
    Cy = ct.ss(Cd.A, np.asarray(Cd.B)[:, Gd.noutputs:], Cd.C, np.asarray(Cd.D)[:, Gd.noutputs:],
               Cd.dt)
    return ct.poles(ct.feedback(Gd, Cy, sign=+1))


def _design(path, method, k0_factors):
    p = lg.load_problem(path)
    if k0_factors == "coprime":
        p = dataclasses.replace(p, design={**p.design, "k0_factors": "coprime",
                                           "form": "closed"})
    return lg.design_gimc(p, method)


CASES = [(SEED, "lmi", "identity"), (UNSTABLE, "riccati", "identity"),
         (UNSTABLE, "riccati", "coprime")]


@pytest.mark.parametrize("path, method, k0_factors", CASES)
def test_gimc_controller_closes_the_loop_it_came_from(path, method, k0_factors):
    """u = C [r; y] (K0, internal model or observer, Q) on G_N gives GimcLoop's r → [y; u];
    the controller assembled from its three blocks is the same system."""
    g = _design(path, method, k0_factors)
    p = g.problem
    C = g.loop.controller()
    L = lg.gimc.feedback_loop(lg.systems.as_statespace(p.plant), C)
    w = np.logspace(-2, 3, 30)
    got = lg.frequency_response(L, w)[:, :, 0]
    ref = lg.frequency_response(g.loop.closed_loop(), w)[:, :2, 0]
    np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())
    blocks = lg.gimc.connect_gimc(*lg.gimc.gimc_blocks(p.plant, p.K0, g.Q,
                                                        k0_coprime=p.k0_coprime))
    a, b = lg.frequency_response(blocks, w), lg.frequency_response(C, w)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.abs(b).max())


@pytest.mark.parametrize("dt", [1e-3, 1e-2, 0.1])
def test_sampled_residual_generator_is_exact_at_the_samples(dt):
    """On the ZOH-sampled unstable plant, driven by any input sequence from rest, the
    sampled observer's residual is zero (python-control's own ZOH and simulation)."""
    G = lg.systems.as_statespace(lg.load_problem(UNSTABLE).plant)
    Gd = ct.sample_system(G, dt, method="zoh")
    R = lg.gimc.sampled_residual_generator(G, dt)
    u = np.random.default_rng(7).standard_normal(int(round(20.0 / dt)))  # 20 s
    y = ct.forced_response(Gd, U=u).outputs
    f = ct.forced_response(ct.ss(R.A, R.B, R.C, R.D, dt), U=np.vstack([u, y])).outputs
    assert np.max(np.abs(f)) <= 1e-9 * np.max(np.abs(y))
    assert np.max(np.abs(y)) > 100  # e^{0.5 t} grows: the residual is not of a quiet signal


@pytest.mark.parametrize("path, method, k0_factors", CASES)
@pytest.mark.parametrize("dt, how", [(1e-3, "tustin"), (1e-2, "zoh")])
def test_sampled_gimc_loop_keeps_the_reference_response(path, method, k0_factors, dt, how):
    """The digital GIMC controller on ZOH(G_N): stable (poles by python-control) and, the
    nominal residual being zero at the samples, T_yr equal to the sampled PI loop's."""
    g = _design(path, method, k0_factors)
    di = discrete_implementation(g, dt, method=how)
    Gd = ct.sample_system(lg.systems.as_statespace(g.problem.plant), dt, method="zoh")
    assert di.loop_stable and np.max(np.abs(_loop_poles(Gd, di.loop_controller))) < 1
    assert di.tracking_deviation <= 1e-6
    assert "stable, max |T_yr − T_yr,PI| on the analysis grid" in format_summary(g, di)


@pytest.mark.parametrize("path, method, dt, why", [
    (SEED, "lmi", 1.0, "pole on or outside"),          # K0 and Q at T = 1 s
    (UNSTABLE, "riccati", 1.0, "sampled observer of G_N is unstable")])
def test_sampled_gimc_loop_too_slow_is_reported_unstable(path, method, dt, why):
    """A sample time too long for the loop (or for the observer of an unstable G_N) gives
    loop_stable False with its reason, in the summary and in the manifest's data; the
    CLI prints it and exits 0 (the continuous design stands)."""
    g = lg.design_gimc(lg.load_problem(path), method)
    di = discrete_implementation(g, dt, method="zoh")
    assert di.loop_stable is False and why in di.loop_reason
    assert di.tracking_deviation == math.inf and di.to_dict()["tracking_deviation"] == "inf"
    assert f"the loop is UNSTABLE ({di.loop_reason})" in format_summary(g, di)
    if di.loop_controller is not None:
        Gd = ct.sample_system(lg.systems.as_statespace(g.problem.plant), dt, method="zoh")
        assert np.max(np.abs(_loop_poles(Gd, di.loop_controller))) >= 1
    proc = subprocess.run([sys.executable, "-m", "lmi_gimc.cli", "design", str(path),
                           "--method", method, "--dt", str(dt), "--discretize", "zoh"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "the loop is UNSTABLE" in proc.stdout


def test_gimc_blocks_refuse_bad_inputs():
    G = lg.systems.as_statespace(lg.load_problem(UNSTABLE).plant)
    with pytest.raises(lg.LinearSystemError, match="must be continuous"):
        lg.gimc.sampled_residual_generator(ct.c2d(G, 0.1), 0.1)
    for dt in (0.0, -1.0, math.nan, True):
        with pytest.raises(lg.LinearSystemError, match="dt must be a sample time"):
            lg.gimc.sampled_residual_generator(G, dt)
    R, K, Q = lg.gimc.gimc_blocks(G, ct.ss(ct.tf([1.0], [1.0])), None)
    assert Q.nstates == 0 and lg.gimc.connect_gimc(R, K, Q).ninputs == 2
    with pytest.raises(lg.LinearSystemError, match="connect_gimc: R must map"):
        lg.gimc.connect_gimc(R, K, ct.ss([], [], [], np.zeros((2, 2))))
    with pytest.raises(lg.LinearSystemError, match="one time base"):
        lg.gimc.connect_gimc(R, K, ct.ss([], [], [], [[0.0]], 0.1))
