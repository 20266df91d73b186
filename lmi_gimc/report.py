"""Text summaries and the design report (figures + report.md + controller files).

This module, :mod:`lmi_gimc.export` and :mod:`lmi_gimc.cli` are the ones that write files;
the numbers all come from the design objects of :func:`lmi_gimc.pipeline.design_problem`
(:class:`~lmi_gimc.gimc_design.GimcDesign` or
:class:`~lmi_gimc.pipeline.MixedSensitivityDesign`) and their analysis.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from .errors import LmiGimcError
from .export import DiscreteImplementation, export_design
from .gimc import Implementability
from .gimc_design import GimcDesign, problem_plant
from .norms import hinf_norm
from .simulate import monte_carlo, sample_perturbed_plants
from .systems import is_stable, lft

__all__ = ["format_summary", "paper_comparison", "printed_q_check", "report_figures",
           "ReportFigures", "write_report", "GIMC_FIGURES", "PLAIN_FIGURES"]

#: Figure files of the report of a GIMC design (the paper's Figures 7–11, then ours).
GIMC_FIGURES = ("fig07_robust_stability.png", "fig08_nominal_performance.png",
                "fig09_time_response_pi.png", "fig10_time_response_gimc.png",
                "fig11_comparison.png", "fig12_design_closed_loop.png",
                "fig13_control_signal.png", "fig14_q_magnitude.png")
#: Figure files of the report of a plain mixed-sensitivity design.
PLAIN_FIGURES = ("fig01_closed_loop_maps.png", "fig02_time_response.png",
                 "fig03_control_signal.png", "fig04_k_magnitude.png",
                 "fig05_design_closed_loop.png")


def _fmt(x, spec=".4g") -> str:
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    if isinstance(x, float) and math.isinf(x):
        return "∞"
    return format(x, spec)


# --------------------------------------------------------------------------------------
# the text summary of `lmi-gimc design`
# --------------------------------------------------------------------------------------
def _gamma_lines(s: dict[str, Any]) -> list[str]:
    return [
        f"  gamma (method, optimum)     {_fmt(s['gamma_method'], '.6g')}"
        + (f"  ± {_fmt(s['gamma_opt_accuracy'], '.1e')}" if s["gamma_opt_accuracy"] else ""),
        f"  gamma (designed target)     {_fmt(s['gamma_target'], '.6g')}",
        f"  gamma (exact H∞ norm)       {_fmt(s['gamma_exact'], '.6g')}   "
        f"[closed loop {'stable' if s['stable'] else 'UNSTABLE'}, "
        f"{'verified' if s['verified'] else 'NOT verified'}]",
    ]


def _poles_text(pairs) -> str:
    return ", ".join(f"{re:.4g}{im:+.4g}j" if abs(im) > 0 else f"{re:.4g}"
                     for re, im in pairs) or "none (static)"


def _gimc_lines(gd: GimcDesign) -> list[str]:
    s = gd.summary()
    rs, tr = s["robust_stability"], s["tracking"]
    return [
        f"lmi_gimc design — problem {s['problem']!r}, GIMC, method {s['method']}, "
        f"form {s['form']}", "", *_gamma_lines(s),
        f"  Q order                     {s['Q_order']}",
        f"  Q poles                     {_poles_text(s['Q_poles'])}",
        f"  robust stability ‖W_Δ T‖∞   PI {_fmt(rs['PI']['peak'])} "
        f"({'holds' if rs['PI']['holds'] else 'fails'}), "
        f"GIMC {_fmt(rs['GIMC']['peak'])} ({'holds' if rs['GIMC']['holds'] else 'fails'}); "
        f"GIMC margin {_fmt(rs['GIMC']['margin'])}",
        "  disturbance rejection gain  " + ", ".join(
            f"{_fmt(v, '.1f')} dB @ {float(k):g} rad/s"
            for k, v in s["rejection_improvement_db"].items()),
        f"  tracking (nominal)          max|T_yr,GIMC − T_yr,PI| = "
        f"{s['tracking_deviation']:.1e};  overshoot "
        f"{_fmt(tr['GIMC'].get('overshoot_percent'), '.2f')} %,"
        f" settling {_fmt(tr['GIMC'].get('settling_time'), '.3g')} s",
        f"  disturbance step            peak |Δy| PI {_fmt(tr['PI'].get('disturbance_peak'))}, "
        f"GIMC {_fmt(tr['GIMC'].get('disturbance_peak'))}; "
        f"IAE PI {_fmt(tr['PI'].get('iae'))}, GIMC {_fmt(tr['GIMC'].get('iae'))}",
    ]


def _plain_lines(md) -> list[str]:
    s = md.summary()
    tr = s["tracking"]["K"]
    lines = [f"lmi_gimc design — problem {s['problem']!r}, plain mixed sensitivity (no K0), "
             f"method {s['method']}", "", *_gamma_lines(s),
             f"  K order                     {s['K_order']}",
             f"  K poles                     {_poles_text(s['K_poles'])}"]
    rs = s["robust_stability"]
    if rs is not None:
        lines.append(f"  robust stability ‖W_Δ T‖∞   {_fmt(rs['peak'])} "
                     f"({'holds' if rs['holds'] else 'fails'}); margin {_fmt(rs['margin'])}")
    lines.append(f"  tracking (nominal)          overshoot "
                 f"{_fmt(tr.get('overshoot_percent'), '.2f')} %, settling "
                 f"{_fmt(tr.get('settling_time'), '.3g')} s, IAE {_fmt(tr.get('iae'))}")
    return lines


def _row(label: str, text: str) -> str:
    return f"  {label:<28}{text}"


def _implementability_lines(f: Implementability) -> list[str]:
    ref = f" (K0 alone {_fmt(f.peak_control_reference, '.3g')})" \
        if f.peak_control_reference is not None else ""
    href = f" (K0 {_fmt(f.hf_gain_reference, '.3g')})" if f.hf_gain_reference is not None \
        else ""
    lines = [
        _row("peak control max|u(t)|", f"{_fmt(f.peak_control, '.3g')}{ref}"),
        _row(f"|{f.name}(j∞)|, ‖{f.name}‖∞", f"{_fmt(f.hf_gain, '.3g')}{href}, "
             f"{_fmt(f.peak_gain, '.3g')} at {_fmt(f.peak_gain_frequency, '.3g')} rad/s"),
        _row(f"fastest pole of {f.name}", f"{_fmt(f.fastest_pole, '.3g')} rad/s (design plant "
             f"{_fmt(f.plant_fastest_pole, '.3g')}); sample time ≤ "
             f"{_fmt(f.sample_time, '.2g')} s"),
    ]
    return lines + [_row("WARNING", w) for w in f.warnings]


def _discrete_line(di: DiscreteImplementation) -> str:
    how = "ZOH" if di.method == "zoh" else (
        f"Tustin prewarped at {di.prewarp:.4g} rad/s" if di.prewarp else "Tustin")
    if not di.stable:
        line = (f"  {di.name} discrete ({how}, T = {di.dt:g} s): the sampled closed loop is "
                "UNSTABLE")
    else:
        line = (f"  {di.name} discrete ({how}, T = {di.dt:g} s): exact sampled-loop norm "
                f"{di.gamma_discrete:.6g}, loss {100 * di.loss:+.3g} % against "
                f"{di.gamma_continuous:.6g} [stable, design plant sampled by ZOH]")
    if di.loop_stable is None:
        return line
    head = ("\n  GIMC controller (residual generator by ZOH, K0 and Q as above) on G_N "
            "sampled by ZOH: ")
    if not di.loop_stable:
        return line + head + f"the loop is UNSTABLE ({di.loop_reason})"
    return line + head + ("stable, max |T_yr − T_yr,PI| on the analysis grid "
                          f"{di.tracking_deviation:.3g}")


def format_summary(result, discrete: DiscreteImplementation | None = None) -> str:
    """A concise human-readable summary of a design (what ``lmi-gimc design`` prints).

    ``result``: a GimcDesign or a MixedSensitivityDesign; ``discrete``: its sampled
    implementation (:func:`lmi_gimc.export.discrete_implementation`), if any.
    """
    lines = _gimc_lines(result) if result.kind == "gimc" else _plain_lines(result)
    lines += _implementability_lines(result.implementability)
    if discrete is not None:
        lines.append(_discrete_line(discrete))
    d = result.design
    lines.append(f"  timings [s]                 compile {_fmt(d.info.get('compile_time'), '.3f')}"
                 f", solve {_fmt(d.info.get('solve_time'), '.3f')}, "
                 f"verify {_fmt(d.info.get('verify_time'), '.3f')}")
    note = d.info.get("note")
    if note:
        lines.append(f"  note                        {note}")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# the paper's values
# --------------------------------------------------------------------------------------
def printed_q_check(gd: GimcDesign) -> dict[str, Any] | None:
    """Evaluate the Q printed by the source (``[paper] Q_num/Q_den``) on the same
    Q-design plant: its stability and exact closed-loop norm, for the report."""
    paper = gd.problem.paper
    if gd.kind != "gimc" or "Q_num" not in paper or "Q_den" not in paper:
        return None
    P, nmeas, ncon, _ = problem_plant(gd.problem, gd.form)
    out = {}
    variants = {"as printed": paper["Q_num"]}
    if "Q_num_s2_alternative" in paper:
        alt = list(paper["Q_num"])
        alt[-3] = paper["Q_num_s2_alternative"]
        variants["s² coefficient read as the alternative"] = alt
    for label, num in variants.items():
        Q = ct.ss(ct.tf(num, paper["Q_den"]))
        CL = lft(P, -Q, nmeas, ncon)
        gamma, w = hinf_norm(CL, return_frequency=True)
        G = gd.problem.plant
        inner0 = 1 - complex(G(0)) * complex(ct.tf(num, paper["Q_den"])(0))
        q_poles = np.roots(paper["Q_den"])
        plant_poles = np.roots(np.atleast_1d(np.squeeze(G.den[0][0])))
        # relative distance of each plant pole to the nearest pole of the printed Q
        near = [float(np.min(np.abs(q_poles - p)) / abs(p)) for p in plant_poles]
        out[label] = {"stable": bool(is_stable(CL)), "gamma_exact": float(gamma),
                      "peak_frequency": float(w), "order": int(Q.nstates),
                      "rejection_dc_db": float(-20 * np.log10(abs(inner0))),
                      "plant_pole_match": max(near)}
    return out


def _regularized_evidence(result):
    """γ(ε) of the regularised Riccati problems when the design problem is singular."""
    from .assumptions import failed_assumptions
    from .synthesis.riccati import regularized_gamma_sequence

    d = result.design
    if not failed_assumptions(d.plant, d.nmeas, d.ncon, needed_by="riccati"):
        return []
    try:
        return regularized_gamma_sequence(d.plant, d.nmeas, d.ncon,
                                          eps=(1e-2, 1e-3, 1e-4, 1e-5, 1e-6))
    except LmiGimcError:
        return []


def paper_comparison(result) -> list[tuple[str, str, str, str]]:
    """Rows (quantity, paper, lmi_gimc, note) of the values the source reports."""
    paper = result.problem.paper
    s = result.summary()
    rows = []
    if "gamma" in paper:
        note = "see 'Why the numbers differ'" if printed_q_check(result) else \
            "optimum of the problem file's data"
        rows.append(("γ", _fmt(paper["gamma"]), f"{s['gamma_method']:.5g} (optimum, "
                     f"{s['method']}); exact norm of delivered loop "
                     f"{_fmt(s['gamma_exact'], '.5g')}", note))
    if result.kind != "gimc":
        return rows
    if "Q_order" in paper:
        rows.append(("order of Q", str(paper["Q_order"]), str(s["Q_order"]),
                     "full order = states of the Q-design plant (G_N, W1, W3)"))
    if "disturbance_rejection_db" in paper:
        imp = s["rejection_improvement_db"]
        rows.append(("disturbance rejection by Q", f"≈ {paper['disturbance_rejection_db']} dB",
                     ", ".join(f"{_fmt(v, '.1f')} dB @ {float(k):g} rad/s" for k, v in imp.items()),
                     "−20 log10 |1 − Ñ Q(jω)| at the nominal plant (Ñ = G_N if stable)"))
    rows.append(("tracking response", "same as PI", f"max |ΔT_yr| = {s['tracking_deviation']:.1e}",
                 "Q does not enter T_yr at the nominal plant"))
    return rows


# --------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------
@dataclass
class ReportFigures:
    """The report's figures (file name → matplotlib Figure) and the Monte-Carlo counts
    behind Figures 9–10 (GIMC): ``n_plants`` sampled, ``unstable`` per loop."""

    figures: dict[str, Any]
    n_plants: int = 0
    unstable: dict[str, int] = field(default_factory=dict)


def _magnitude_grid(result, f: Implementability) -> np.ndarray:
    """The analysis grid, extended to 1000 times the fastest pole of the controller (where
    its magnitude has settled on |K(j∞)| even when its fast modes peak well above it)."""
    top = max(float(result.omega[-1]), 1e3 * f.fastest_pole)
    return np.logspace(np.log10(result.omega[0]), np.log10(top), 1600)


def _nyquist(discrete: DiscreteImplementation | None) -> float | None:
    return None if discrete is None else math.pi / discrete.dt


def _gimc_figures(gd: GimcDesign, plotting, n_monte_carlo: int, seed: int,
                  discrete) -> ReportFigures:
    omega = gd.omega
    loops = {"PI": gd.pi_loop, "GIMC": gd.loop}
    unc = gd.problem.uncertainty
    bound = unc.bound if unc is not None else 1.0
    weight = unc.weight if unc is not None else None
    figs = {}
    figs[GIMC_FIGURES[0]] = plotting.plot_robust_stability(
        loops, omega, weight=weight, bound=bound,
        design_weight=gd.problem.W3 if weight is None else None)
    figs[GIMC_FIGURES[1]] = plotting.plot_disturbance_rejection(loops, omega, W1=gd.problem.W1)
    plants = sample_perturbed_plants(gd.problem.plant, n_monte_carlo, bound=bound,
                                     seed=seed) if gd.problem.is_siso else []
    bands, unstable = {}, {}
    for label, loop in loops.items():
        bands[label], unstable[label] = monte_carlo(loop, gd.problem.scenario, plants)
    for name, label, color in ((GIMC_FIGURES[2], "PI", "tab:blue"),
                               (GIMC_FIGURES[3], "GIMC", "tab:red")):
        title = f"{label} loop: nominal and {len(bands[label])} stable perturbed plants"
        if not plants:
            title = f"{label} loop: nominal response" + (
                "" if gd.problem.is_siso else " (perturbed plants: SISO only)")
        figs[name] = plotting.plot_time_responses(
            gd.responses[label], band=bands[label], label=f"{label} (nominal)", color=color,
            title=title)
    figs[GIMC_FIGURES[4]] = plotting.plot_comparison(gd.responses)
    figs[GIMC_FIGURES[5]] = plotting.plot_singular_values(
        gd.design.closed_loop, omega, gamma=gd.design.gamma,
        label="σ̄ of the weighted design closed loop (Q-design plant)")
    f = gd.implementability
    figs[GIMC_FIGURES[6]] = plotting.plot_control_signals(
        gd.responses, title="Control signal u(t) of the scenario: PI and GIMC")
    figs[GIMC_FIGURES[7]] = plotting.plot_controller_magnitude(
        {"Q": gd.Q, "K0": gd.loop.K0}, _magnitude_grid(gd, f), fastest_pole=f.fastest_pole,
        nyquist=_nyquist(discrete), title="Youla parameter Q and outer controller K0")
    return ReportFigures(figs, len(plants), unstable)


def _plain_figures(md, plotting, discrete) -> ReportFigures:
    p = md.problem
    f = md.implementability
    figs = {
        PLAIN_FIGURES[0]: plotting.plot_sensitivities(md.loop, md.omega, W1=p.W1, W2=p.W2,
                                                      W3=p.W3, gamma=md.design.gamma),
        PLAIN_FIGURES[1]: plotting.plot_time_responses(
            md.responses["K"], label="(nominal)", color="tab:red",
            title="Time response of the scenario"),
        PLAIN_FIGURES[2]: plotting.plot_control_signals(
            md.responses, title="Control signal u(t) of the scenario"),
        PLAIN_FIGURES[3]: plotting.plot_controller_magnitude(
            {"K": md.controller}, _magnitude_grid(md, f), fastest_pole=f.fastest_pole,
            nyquist=_nyquist(discrete), title="Controller K"),
        PLAIN_FIGURES[4]: plotting.plot_singular_values(
            md.design.closed_loop, md.omega, gamma=md.design.gamma,
            label="σ̄ of [W1 S; W2 K S; W3 T]"),
    }
    return ReportFigures(figs)


def report_figures(result, *, n_monte_carlo: int = 20, seed: int = 0,
                   discrete: DiscreteImplementation | None = None) -> ReportFigures:
    """The report's figures as matplotlib Figures (nothing is written).

    GIMC designs: :data:`GIMC_FIGURES`; plain mixed-sensitivity designs:
    :data:`PLAIN_FIGURES`. ``n_monte_carlo`` perturbed plants (SISO) shade Figures 9–10.
    """
    from . import plotting  # matplotlib only when figures are drawn

    if result.kind == "gimc":
        return _gimc_figures(result, plotting, n_monte_carlo, seed, discrete)
    return _plain_figures(result, plotting, discrete)


# --------------------------------------------------------------------------------------
# report.md
# --------------------------------------------------------------------------------------
def _cell(text: str) -> str:
    """Text for a markdown table cell or line (``|`` escaped)."""
    return str(text).replace("|", "\\|")


def _md_header(result, substituted) -> list[str]:
    p = result.problem
    md = [f"# lmi_gimc report — {p.name}", "", f"Source: {p.source.strip()}", ""]
    if result.kind == "gimc":
        md.append(f"Design: GIMC, method **{result.method}**, Q-design plant form "
                  f"**{result.form}**.")
    else:
        md.append(f"Design: plain mixed sensitivity (the problem has no K0), method "
                  f"**{result.method}**: u = K (r − y), ‖[W1 S; W2 K S; W3 T]‖∞ minimised.")
    md.append("")
    if substituted:
        md += ["**Parameters substituted:** " + ", ".join(f"`{k} = {v:g}`" for k, v in
                                                      substituted.items())
               + " — this is not the paper's problem; its values below are for reference.", ""]
    s = result.summary()
    md += ["| γ optimum (method) | γ target | γ exact (verified) | closed loop |",
           "|---|---|---|---|",
           f"| {_fmt(s['gamma_method'], '.6g')} | {_fmt(s['gamma_target'], '.6g')} | "
           f"{_fmt(s['gamma_exact'], '.6g')} | {'stable' if s['stable'] else 'UNSTABLE'}, "
           f"{'verified' if s['verified'] else 'NOT verified'} |", ""]
    return md


def _md_printed_q(gd, s) -> list[str]:
    pq = printed_q_check(gd)
    if not pq:
        return []
    md = ["", "## Why the numbers differ", "",
          "The Q printed by the paper (eq. 23) was placed in the same Q-design plant "
          "(the paper's eqs. 11–13) and its closed loop evaluated exactly:", "",
          "| printed Q | order | closed loop stable | exact H∞ norm | peak at [rad/s] |",
          "|---|---|---|---|---|"]
    md += [f"| {k} | {v['order']} | {v['stable']} | {v['gamma_exact']:.4g} | "
           f"{_fmt(v['peak_frequency'])} |" for k, v in pq.items()]
    v0 = next(iter(pq.values()))
    md += ["", f"The printed Q gives {v0['rejection_dc_db']:.1f} dB of disturbance "
           "rejection at DC (−20 log10 |1 − G_N(0) Q(0)|) against "
           f"{s['rejection_improvement_db'].get('0.0', float('nan')):.1f} dB for "
           "lmi_gimc's Q: the paper's larger figure comes with a controller that does "
           "not meet its own γ. Its 8 poles contain the plant's poles (each within "
           f"{v0['plant_pole_match']:.1e} relative), which a full-order design of this "
           f"{gd.design.plant.nstates}-state Q-design plant does not need."]
    md += ["", f"The paper's γ = {gd.problem.paper.get('gamma')} is therefore not the norm "
           "its printed Q achieves on its printed data, and lmi_gimc's optimum "
           f"{s['gamma_method']:.5g} is what the printed data give (verified: exact norm "
           f"{_fmt(s['gamma_exact'], '.5g')} of the delivered controller's closed loop, "
           "computed independently of the synthesis)."]
    return md


def _md_paper(result, extra_designs) -> list[str]:
    s = result.summary()
    rows = paper_comparison(result)
    md = []
    if rows:
        md += ["## Paper against lmi_gimc", "", "| quantity | paper | lmi_gimc | note |",
               "|---|---|---|---|"]
        md += ["| " + " | ".join(_cell(x) for x in row) + " |" for row in rows]
    md += _md_printed_q(result, s)
    seq = _regularized_evidence(result)
    if seq:
        md += ["", "Independent check of the optimum: the Riccati method cannot solve this "
               "singular problem, but the openly regularised problems (ε·u added to z, "
               "`regularized_gamma_sequence`) can; each γ(ε) is an upper bound of the "
               "infimum and they decrease towards it:", "",
               "| ε | γ_opt(ε) (Riccati) | exact norm of its controller on the original plant |",
               "|---|---|---|"]
        md += [f"| {r.eps:g} | {r.gamma_opt:.6g} | {r.gamma_verified:.6g} |" for r in seq]
        md += ["", f"The {result.method} optimum {s['gamma_method']:.6g} lies below every "
               "γ(ε), as an infimum must, and the sequence approaches it."]
    for label, other in (extra_designs or {}).items():
        es = other.summary()
        order = es.get("Q_order", es.get("K_order"))
        md += ["", f"Other method **{label}**: γ optimum {es['gamma_method']:.5g}, exact "
               f"{_fmt(es['gamma_exact'], '.5g')}, order {order}."]
    return md


def _md_gimc_analysis(gd: GimcDesign, figs: ReportFigures) -> list[str]:
    s = gd.summary()
    rs = s["robust_stability"]
    unc = gd.problem.uncertainty
    bound = unc.bound if unc is not None else 1.0
    md = ["", "## Robust stability (Figure 7)", "",
          f"Multiplicative uncertainty G = G_N(1 + Δ), ‖Δ‖∞ < {bound:g}"
          + (" weighted" if unc is not None and unc.weight is not None else "")
          + ". Small-gain condition ‖W_Δ T‖∞ ≤ 1 with T = S0·G_N·(K0 + Q) (the paper's eq. 9 "
          "prints K0 − Q, a sign typo against its eqs. 6–7; for an unstable G_N, "
          "T = S0·G_N·(K0 + Q·M̃) with the coprime factor M̃, and Ṽ⁻¹·Q·M̃ when K0 is "
          "implemented from its coprime factors).", "",
          "| loop | ‖W_Δ T‖∞ | peak at [rad/s] | margin 1/‖W_Δ T‖∞ | condition |",
          "|---|---|---|---|---|"]
    for k in ("PI", "GIMC"):
        md.append(f"| {k} | {_fmt(rs[k]['peak'])} | {_fmt(rs[k]['peak_frequency'])} | "
                  f"{_fmt(rs[k]['margin'])} | {'holds' if rs[k]['holds'] else 'fails'} |")
    md += ["", f"Monte-Carlo check: {figs.n_plants} sampled plants with ‖Δ‖∞ < {bound:g} "
           f"(gain, lag, pole shifts): unstable closed loops PI {figs.unstable.get('PI', 0)}, "
           f"GIMC {figs.unstable.get('GIMC', 0)}. (Random samples rarely hit the worst case: "
           "a failed small-gain test means *some* admissible Δ destabilises the loop, not "
           "that a random one does.)", "",
           f"![robust stability]({GIMC_FIGURES[0]})", "",
           "## Nominal performance (Figure 8)", "", f"![nominal performance]({GIMC_FIGURES[1]})",
           "", "## Time responses (Figures 9–11)", "", "| metric | PI | GIMC |", "|---|---|---|"]
    tr = s["tracking"]
    md += [f"| {m} | {_fmt(tr['PI'][m])} | {_fmt(tr['GIMC'].get(m))} |" for m in tr["PI"]]
    md += ["", f"![PI]({GIMC_FIGURES[2]})", "", f"![GIMC]({GIMC_FIGURES[3]})", "",
           f"![comparison]({GIMC_FIGURES[4]})", "",
           "## The design closed loop (Figure 12)", "",
           "σ̄ of the weighted closed loop of the Q-design plant and its exact H∞ norm.", "",
           f"![closed loop]({GIMC_FIGURES[5]})"]
    return md


def _md_plain_analysis(md_result) -> list[str]:
    s = md_result.summary()
    rs = s["robust_stability"]
    md = ["", "## Closed-loop maps (Figure 1)", "",
          "|S|, |K S| and |T| with their bounds γ/|W1|, γ/|W2|, γ/|W3| (γ the exact norm).",
          "",
          f"![closed-loop maps]({PLAIN_FIGURES[0]})"]
    if rs is not None:
        md += ["", f"Robust stability (small gain): ‖W_Δ T‖∞ = {_fmt(rs['peak'])}, margin "
               f"{_fmt(rs['margin'])} ({'holds' if rs['holds'] else 'fails'})."]
    md += ["", "## Time response (Figure 2)", "", "| metric | value |", "|---|---|"]
    md += [f"| {m} | {_fmt(v)} |" for m, v in s["tracking"]["K"].items()]
    md += ["", f"![time response]({PLAIN_FIGURES[1]})", "",
           "## The design closed loop (Figure 5)", "", f"![closed loop]({PLAIN_FIGURES[4]})"]
    return md


def _md_implementability(result) -> list[str]:
    f = result.implementability
    gimc = result.kind == "gimc"
    u_fig, mag_fig = (GIMC_FIGURES[6], GIMC_FIGURES[7]) if gimc else \
        (PLAIN_FIGURES[2], PLAIN_FIGURES[3])
    nums = ("13", "14") if gimc else ("3", "4")
    ref = (lambda x: f" | {_fmt(x, '.3g')}") if gimc else (lambda x: "")
    md = ["", f"## Implementability (Figures {nums[0]}–{nums[1]})", "",
          f"What implementing {f.name} asks of the actuator, the sensor and the sampler "
          "(u(t) of the scenario; the sample time keeps the Nyquist frequency π/T at least "
          "ten times the fastest pole).", "",
          "| figure | " + f.name + (" | K0 alone |" if gimc else " |"),
          "|---|---|" + ("---|" if gimc else ""),
          f"| peak control max\\|u(t)\\| | {_fmt(f.peak_control, '.3g')}"
          f"{ref(f.peak_control_reference)} |",
          f"| high-frequency gain \\|{f.name}(j∞)\\| | {_fmt(f.hf_gain, '.3g')}"
          f"{ref(f.hf_gain_reference)} |",
          f"| ‖{f.name}‖∞ (at rad/s) | {_fmt(f.peak_gain, '.3g')} "
          f"({_fmt(f.peak_gain_frequency, '.3g')}){ref(None)} |",
          f"| fastest pole [rad/s] (design plant {_fmt(f.plant_fastest_pole, '.3g')}) | "
          f"{_fmt(f.fastest_pole, '.3g')}{ref(None)} |",
          f"| sample time the fastest pole needs [s] | ≤ {_fmt(f.sample_time, '.2g')}"
          f"{ref(None)} |", ""]
    for w in f.warnings:
        md += [f"> **Warning:** {_cell(w)}.", ""]
    if f.warnings:
        md += [f"As delivered, {f.name} is not implementable on ordinary hardware: limit "
               "it in the design (a W2 weight on the control, a larger backoff, or the Youla "
               "method's `peak_control` / `high_frequency_gain` specifications).", ""]
    md += [f"![control signal]({u_fig})", "", f"![controller gain]({mag_fig})"]
    return md


def _md_files(result, files: list[Path], discrete) -> list[str]:
    names = ", ".join(f"`{p.name}`" for p in files)
    part = "Q" if result.kind == "gimc" else "K"
    md = ["", "## Controller files", "", f"Written beside this report: {names}. Each holds "
          "the state-space matrices A, B, C, D and the sample time (`dt` in .json/.npz, `Ts` "
          "in .mat; 0 = continuous); `manifest.json` states the sign conventions. Read one "
          f"back with `lmi_gimc.load_controller(\"{part}.json\")`, or in MATLAB with "
          f"`load {part}.mat; {part} = ss(A, B, C, D, Ts)`."]
    if discrete is not None:
        md += ["", _discrete_line(discrete).strip() + "."]
    return md


def write_report(result, out_dir, *, n_monte_carlo: int = 20, seed: int = 0,
                 extra_designs: dict | None = None,
                 substituted: dict[str, float] | None = None,
                 discrete: DiscreteImplementation | None = None) -> Path:
    """Write the figures (PNG), the controller files and ``report.md`` into ``out_dir``.

    ``result``: a GimcDesign (figures :data:`GIMC_FIGURES`, the paper's Figures 7–11 and
    Figures 12–14) or a MixedSensitivityDesign (:data:`PLAIN_FIGURES`). ``substituted``:
    parameters substituted into the problem (the comparison with the paper's values is
    then about a different problem, and the report says so). ``discrete``: a sampled
    implementation, exported and reported too. Returns the path of ``report.md``.
    """
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = report_figures(result, n_monte_carlo=n_monte_carlo, seed=seed, discrete=discrete)
    try:
        for name, fig in figs.figures.items():
            fig.savefig(out / name, dpi=120)
    finally:
        for fig in figs.figures.values():
            plt.close(fig)
    files = export_design(result, out, discrete=discrete)
    md = _md_header(result, substituted) + _md_paper(result, extra_designs)
    md += _md_gimc_analysis(result, figs) if result.kind == "gimc" else \
        _md_plain_analysis(result)
    md += _md_implementability(result) + _md_files(result, files, discrete)
    md += ["", "## Summary (JSON)", "", "```json",
           json.dumps(result.summary(), indent=1, default=str, ensure_ascii=False), "```", ""]
    path = out / "report.md"
    path.write_text("\n".join(md), encoding="utf-8")
    return path
