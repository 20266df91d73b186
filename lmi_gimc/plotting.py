"""Figures from results. matplotlib is imported only in this module.

Every function draws on an ``ax`` (created when omitted) and returns the Figure, so
callers decide where it goes (``fig.savefig``); nothing here writes files.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

# No backend is forced: headless machines fall back to Agg by themselves, and Jupyter keeps
# its inline backend.
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .gimc import GimcLoop  # noqa: E402
from .norms import largest_singular_values  # noqa: E402
from .systems import as_statespace, frequency_response  # noqa: E402

__all__ = [
    "plot_robust_stability",
    "plot_disturbance_rejection",
    "plot_time_responses",
    "plot_comparison",
    "plot_singular_values",
    "plot_control_signals",
    "plot_controller_magnitude",
    "plot_sensitivities",
    "plot_sweep_1d",
    "plot_sweep_2d",
    "plot_tradeoff",
    "plot_gimc_sweep",
    "plot_basis_convergence",
    "sweep_label",
    "SWEEP_LABELS",
]

_COLORS = {"PI": "tab:blue", "GIMC": "tab:red"}
_OTHER_CHANNELS = ("tab:green", "tab:purple", "tab:brown")  # outputs after the first


def _ax(ax, figsize=(7.0, 4.2)):
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    return ax.figure, ax


def _mag_db(sys, omega):
    H = frequency_response(sys, omega)
    s = largest_singular_values(H)
    with np.errstate(divide="ignore"):
        return 20 * np.log10(s)


def _limit_db(ax, span: float = 70.0) -> None:
    """Keep the top ``span`` dB of the drawn data (a steep roll-off would squash the rest)."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(max(lo, hi - span), hi)


#: Axis labels of time responses: the problem files carry no physical units.
Y_LABEL = "output y (plant output unit)"
U_LABEL = "control u (plant input unit)"


def plot_robust_stability(loops: Mapping[str, GimcLoop], omega, *, weight=None,
                          bound: float = 1.0, design_weight=None, ax=None):
    """|T(jω)| of each loop against the small-gain limit 1/|W_Δ(jω)| (or 1/bound), in dB,
    with 1/|W3| when the design weight ``design_weight`` is given (the axis shows the top
    70 dB)."""
    fig, ax = _ax(ax)
    for label, loop in loops.items():
        ax.semilogx(omega, _mag_db(loop.complementary_sensitivity(), omega), label=f"|T| {label}",
                    color=_COLORS.get(label))
    if weight is not None:
        limit = -_mag_db(as_statespace(weight) * float(bound), omega)
        ax.semilogx(omega, limit, "k--", label="1/|W_Δ| (robust-stability limit)")
    else:
        ax.axhline(-20 * np.log10(bound), color="k", ls="--",
                   label=f"1/‖Δ‖∞ bound = {1 / bound:g}")
    if design_weight is not None:
        ax.semilogx(omega, -_mag_db(as_statespace(design_weight), omega), color="tab:gray",
                    ls="-.", label="1/|W3| (design weight)")
    ax.set_xlabel("frequency ω [rad/s]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title("Robust stability: complementary sensitivity vs. uncertainty limit")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    _limit_db(ax)
    return fig


def plot_disturbance_rejection(loops: Mapping[str, GimcLoop], omega, *, W1=None, ax=None):
    """|T_yd(jω)| (disturbance → output) of each loop in dB, with 1/|W1| if given."""
    fig, ax = _ax(ax)
    for label, loop in loops.items():
        ax.semilogx(omega, _mag_db(loop.maps()["yd"], omega), label=f"|T_yd| {label}",
                    color=_COLORS.get(label))
    if W1 is not None:
        ax.semilogx(omega, -_mag_db(as_statespace(W1), omega), "k--", label="1/|W1|")
    ax.set_xlabel("frequency ω [rad/s]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title("Nominal performance: disturbance → output")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def plot_time_responses(response, *, band: Sequence = (), title: str = "", label: str = "",
                        color=None, ax=None):
    """Output y(t), reference and disturbance of one response, with an optional
    Monte-Carlo band (min/max over ``band`` responses on perturbed plants)."""
    fig, ax = _ax(ax)
    if band:
        Y = np.vstack([b.y for b in band])
        ax.fill_between(response.t, Y.min(axis=0), Y.max(axis=0), color=color or "tab:gray",
                        alpha=0.2, label=f"perturbed plants (n={len(band)})")
    Y = np.asarray(response.Y)
    many = Y.ndim == 2 and Y.shape[1] > 1
    ax.plot(response.t, response.y, color=color, label=f"y{'1' if many else ''} {label}".strip())
    for k in range(1, Y.shape[1] if many else 1):
        ax.plot(response.t, Y[:, k], ls="-.", color=_OTHER_CHANNELS[(k - 1) % 3],
                label=f"y{k + 1} {label}".strip())
    ax.plot(response.t, response.r, "k--", lw=1,
            label="reference r" + (" (of y1)" if many else ""))
    if np.any(response.d):
        ax.plot(response.t, response.d, "k:", lw=1,
                label="disturbance d" + (" (on y1)" if many else ""))
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(Y_LABEL)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return fig


def plot_comparison(responses: Mapping, *, ax=None, title="PI vs GIMC",
                    zoom: tuple[float, float] | None = None):
    """Outputs of several responses (e.g. PI and GIMC) on one axis, and — when a
    disturbance step is present or ``zoom=(t0, t1)`` is given — a second panel zoomed on
    the disturbance transient (the first 7.5 % of the horizon after it), where the loops
    differ."""
    first = next(iter(responses.values()))
    steps = np.nonzero(np.diff(first.d) != 0)[0]
    if zoom is None and steps.size:
        td = float(first.t[steps[0] + 1])
        span = float(first.t[-1] - first.t[0])  # the window scales with the horizon
        zoom = (max(first.t[0], td - 0.005 * span), min(first.t[-1], td + 0.075 * span))
    if ax is None:
        ncols = 2 if zoom else 1
        fig, axes = plt.subplots(1, ncols, figsize=(7.0 * ncols * 0.8 + 1.4, 4.2),
                                 constrained_layout=True, squeeze=False)
        axes = list(axes[0])
    else:
        fig, axes = ax.figure, [ax]
    for k, a in enumerate(axes):
        for label, resp in responses.items():
            a.plot(resp.t, resp.y, label=f"y {label}", color=_COLORS.get(label))
        a.plot(first.t, first.r, "k--", lw=1, label="reference r")
        a.plot(first.t, first.d, "k:", lw=1, label="disturbance d")
        a.set_xlabel("time t [s]")
        a.set_ylabel(Y_LABEL)
        a.grid(True, alpha=0.3)
        if k == 1:
            a.set_xlim(*zoom)
            a.set_title("zoom on the disturbance step")
        else:
            a.set_title(title)
            a.legend(loc="best")
    return fig


def plot_singular_values(sys, omega, *, gamma=None, ax=None, label="σ̄(closed loop)",
                         title="Design closed loop: largest singular value and its H∞ norm"):
    """σ̄ of a system over frequency in dB, with the verified H∞ norm as a line."""
    fig, ax = _ax(ax)
    ax.semilogx(omega, _mag_db(sys, omega), label=label)
    if gamma is not None:
        ax.axhline(20 * np.log10(gamma), color="k", ls="--",
                   label=f"exact H∞ norm {gamma:.4g} = {20 * np.log10(gamma):.2f} dB")
    ax.set_xlabel("frequency ω [rad/s]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def plot_control_signals(responses: Mapping, *, title: str = "Control signal u(t)"):
    """u(t) of several responses, every control channel; when their peaks differ by more
    than 10×, a second panel shows |u(t)| on a log axis so that both stay readable."""
    U = {label: np.asarray(r.U).reshape(len(r.t), -1) for label, r in responses.items()}
    peaks = {label: float(np.max(np.abs(u))) if u.size else 0.0 for label, u in U.items()}
    positive = [p for p in peaks.values() if p > 0]
    wide = len(positive) > 1 and max(positive) > 10 * min(positive)
    fig, axes = plt.subplots(2 if wide else 1, 1, figsize=(7.0, 6.0 if wide else 4.2),
                             sharex=True, constrained_layout=True, squeeze=False)
    axes = list(axes[:, 0])
    for label, resp in responses.items():
        u = U[label]
        for k in range(u.shape[1]):
            name = f"u{k + 1}" if u.shape[1] > 1 else "u"
            style = {"color": _COLORS.get(label)} if k == 0 else {"ls": "-."}
            text = f"{name} {label}" + (f" (peak {peaks[label]:.3g})" if k == 0 else "")
            axes[0].plot(resp.t, u[:, k], label=text, **style)
            if wide:
                axes[1].plot(resp.t, np.abs(u[:, k]), label=text, **style)
    axes[0].set_ylabel(U_LABEL)
    axes[0].set_title(title)
    if wide:
        axes[1].set_yscale("log")
        top = max(positive)
        axes[1].set_ylim(top * 1e-7, top * 3)
        axes[1].set_ylabel("|u| (log scale)")
    axes[-1].set_xlabel("time t [s]")
    for a in axes:
        a.grid(True, which="both", alpha=0.3)
        a.legend(loc="best")
    return fig


def plot_controller_magnitude(systems: Mapping, omega, *, fastest_pole: float | None = None,
                              nyquist: float | None = None, ax=None,
                              title: str = "Controller gain over frequency"):
    """σ̄ of each system (e.g. Q and K0) in dB, with the high-frequency limit σ̄(D) of each
    continuous one, the fastest pole of the first and a sampler's Nyquist frequency."""
    fig, ax = _ax(ax)
    colors = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    for (label, sys), color in zip(systems.items(), colors, strict=False):
        ss = as_statespace(sys)
        ax.semilogx(omega, _mag_db(ss, omega), color=color, label=f"|{label}(jω)|")
        D = np.asarray(ss.D, dtype=float)
        hf = float(np.linalg.norm(D, 2)) if D.size else 0.0
        if ss.dt == 0 and hf > 0:
            ax.axhline(20 * np.log10(hf), color=color, ls=":", lw=1,
                       label=f"|{label}(j∞)| = {hf:.3g} = {20 * np.log10(hf):.1f} dB")
    if fastest_pole:
        ax.axvline(fastest_pole, color="k", ls="--", lw=1,
                   label=f"fastest pole {fastest_pole:.3g} rad/s")
    if nyquist:
        ax.axvline(nyquist, color="tab:gray", ls="-.", lw=1,
                   label=f"Nyquist π/T = {nyquist:.3g} rad/s")
    ax.set_xlabel("frequency ω [rad/s]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def plot_sensitivities(loop: GimcLoop, omega, *, W1=None, W2=None, W3=None,
                       gamma: float = 1.0, ax=None):
    """|S|, |K S| and |T| of a one-degree-of-freedom loop in dB, each with its bound
    ``γ/|W|`` (a mixed-sensitivity design of norm γ keeps ``|W S| ≤ γ``, and so on)."""
    fig, ax = _ax(ax)
    scale = "1" if gamma == 1.0 else "γ"
    maps = loop.maps()
    curves = (("S", maps["yd"], "W1", W1, "tab:blue"),
              ("K S", -maps["ud"], "W2", W2, "tab:green"),
              ("T", loop.complementary_sensitivity(), "W3", W3, "tab:red"))
    for name, sys, wname, weight, color in curves:
        ax.semilogx(omega, _mag_db(sys, omega), color=color, label=f"|{name}|")
        if weight is not None:
            ax.semilogx(omega, 20 * np.log10(gamma) - _mag_db(as_statespace(weight), omega),
                        color=color, ls="--", label=f"{scale}/|{wname}|")
    ax.set_xlabel("frequency ω [rad/s]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title("Closed-loop maps and their bounds" + (f" (γ = {gamma:.4g})"
                                                         if gamma != 1.0 else ""))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _limit_db(ax, 100.0)
    return fig


#: Axis labels (with units) of sweep-table columns (see :data:`lmi_gimc.sweep.RESULT_COLUMNS`).
SWEEP_LABELS = {
    "gamma_exact": "exact closed-loop H∞ norm γ (verified)",
    "gamma_claimed": "γ claimed by the method",
    "gamma_target": "design target γ",
    "order": "controller order (states)",
    "fastest_pole": "fastest controller pole [rad/s]",
    "rejection_max_db": "max. disturbance-rejection improvement [dB]",
    "rejection_dc_db": "disturbance-rejection improvement at ω = 0 [dB]",
    "rejection_1rad_db": "disturbance-rejection improvement at 1 rad/s [dB]",
    "rejection_100mrad_db": "disturbance-rejection improvement at 0.1 rad/s [dB]",
    "control_gain": "‖T_ud‖∞, output disturbance to plant input (GIMC) [-]",
    "control_gain_pi": "‖T_ud‖∞ with K0 alone [-]",
    "rs_margin": "robust-stability margin 1/‖W_Δ T‖∞ (GIMC) [-]",
    "rs_peak": "small-gain peak ‖W_Δ T‖∞ (GIMC) [-]",
    "overshoot_percent": "reference-step overshoot [%]",
    "settling_time": "settling time [s]",
    "iae": "integral of |error| (IAE) (plant output unit·s)",
    "disturbance_peak": "disturbance peak in y (plant output unit)",
    "disturbance_recovery_time": "disturbance recovery time [s]",
    "peak_control": "peak control signal (plant input unit)",
    "compile_time": "compile time [s]",
    "solve_time": "solver time [s]",
    "total_time": "time per design [s]",
}

_PARAM_LABELS = {
    "scale": "{w} scale factor [-]",
    "dc_gain": "|{w}(0)| ({w}.dc_gain) [-]",
    "hf_gain": "|{w}(j∞)| ({w}.hf_gain) [-]",
    "corner": "corner frequency of {w} ({w}.corner) [rad/s]",
    "constant": "constant {w} ({w}.constant) [-]",
    "gain": "{w} gain factor ({w}.gain) [-]",
    "zero": "PI zero of {w} ({w}.zero) [rad/s]",
    "bound": "uncertainty bound ‖Δ‖∞ (uncertainty.bound) [-]",
    "control_bound": "bound on ‖T_ud‖∞ (design.control_bound) [-]",
    "pole_radius": "radius of Q's pole region (design.pole_radius) [rad/s]",
}


def sweep_label(column: str) -> str:
    """Axis label with units for a sweep-table column or a swept parameter name."""
    if column in SWEEP_LABELS:
        return SWEEP_LABELS[column]
    target, _, op = column.partition(".")
    if op in _PARAM_LABELS:
        return _PARAM_LABELS[op].format(w=target)
    return column


def _param_columns(table) -> list[str]:
    """Swept-parameter columns of a run_sweep table: those between ``point`` and ``method``."""
    cols = list(table.columns)
    if "point" in cols and "method" in cols and cols.index("point") < cols.index("method"):
        return cols[cols.index("point") + 1:cols.index("method")]
    return []


def _finite(values) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    return np.where(np.isfinite(v), v, np.nan)


def plot_sweep_1d(table, param: str, *, value="gamma_exact", by="method", ax=None,
                  logx: bool | None = None):
    """A result column against one swept parameter, one line per method.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`lmi_gimc.sweep.run_sweep` table (or any table with the columns used).
    param : str
        The swept parameter on the x axis (e.g. ``"W1.dc_gain"``).
    value : str
        Column on the y axis (default the verified γ). Non-finite values (failed points,
        ``inf`` for an unstable loop) leave gaps.
    by : str
        One line per value of this column. Other swept parameters that vary in the table
        split the lines further (labelled ``method, W3.corner=20``).
    logx : bool, optional
        Log x axis; default when the values are positive and span more than a factor 50.
    """
    fig, ax = _ax(ax)
    others = [c for c in _param_columns(table) if c != param and table[c].nunique() > 1]
    keys = [by, *others]
    for key, grp in table.groupby(keys, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join([str(key[0]), *(f"{c}={v:g}" for c, v in zip(others, key[1:],
                                                                        strict=True))])
        grp = grp.sort_values(param)
        ax.plot(grp[param].to_numpy(dtype=float), _finite(grp[value]), "o-", label=label)
    x = table[param].to_numpy(dtype=float)
    if logx if logx is not None else (np.all(x > 0) and x.max() / x.min() > 50):
        ax.set_xscale("log")
    ax.set_xlabel(sweep_label(param))
    ax.set_ylabel(sweep_label(value))
    ax.set_title(f"{value} against {param}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(title=by)
    return fig


def plot_sweep_2d(table, x: str, y: str, *, value="gamma_exact", method: str | None = None,
                  ax=None, annotate: bool | None = None):
    """Heat map of a result column over two swept parameters, for one method.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`lmi_gimc.sweep.run_sweep` table.
    x, y : str
        The two swept parameters (columns of the map, rows of the map).
    value : str
        The column shown in colour (grey: no finite value).
    method : str, optional
        The method whose rows are shown; needed when the table holds several.
    annotate : bool, optional
        Write each cell's value in it (default for maps of at most 12 × 12 cells).
    """
    from .errors import LmiGimcError

    if "method" in table.columns:
        methods = list(dict.fromkeys(table["method"]))
        if method is None and len(methods) > 1:
            raise LmiGimcError(f"the table holds several methods {methods}: choose one "
                               "with method=")
        if method is not None:
            if method not in methods:
                raise LmiGimcError(f"no rows of method {method!r} (methods: {methods})")
            table = table[table["method"] == method]
        method = method or (methods[0] if methods else None)
    fig, ax = _ax(ax, figsize=(6.4, 4.8))
    piv = table.pivot_table(index=y, columns=x, values=value, aggfunc="first", dropna=False)
    Z = np.ma.masked_invalid(_finite(piv.to_numpy(dtype=float)))
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    im = ax.pcolormesh(np.arange(piv.shape[1] + 1), np.arange(piv.shape[0] + 1), Z,
                       shading="flat", cmap=cmap)
    ax.set_xticks(np.arange(piv.shape[1]) + 0.5, [f"{v:.4g}" for v in piv.columns])
    ax.set_yticks(np.arange(piv.shape[0]) + 0.5, [f"{v:.4g}" for v in piv.index])
    if annotate if annotate is not None else max(piv.shape) <= 12:
        lo, hi = (float(Z.min()), float(Z.max())) if Z.count() else (0.0, 1.0)
        for i in range(piv.shape[0]):
            for j in range(piv.shape[1]):
                v = Z[i, j]
                text = "—" if np.ma.is_masked(v) else f"{float(v):.3g}"
                dark = not np.ma.is_masked(v) and (float(v) - lo) < 0.5 * (hi - lo)
                ax.text(j + 0.5, i + 0.5, text, ha="center", va="center", fontsize=8,
                        color="white" if dark else "black")
    ax.set_xlabel(sweep_label(x))
    ax.set_ylabel(sweep_label(y))
    ax.set_title(f"{value}" + (f" ({method})" if method else ""))
    fig.colorbar(im, ax=ax, label=sweep_label(value))
    return fig


def plot_tradeoff(table, *, x="rs_margin", y="rejection_max_db", by="method", ax=None,
                  annotate: str | None = None, order: str | None = None):
    """Trade-off curve: disturbance rejection against robust-stability margin.

    One curve per value of ``by`` through the sweep's points. With the default
    ``x = "rs_margin"`` a dashed line marks the small-gain limit 1 (robustly stable to the
    right). ``annotate`` names a column (e.g. a swept parameter) whose value is written
    next to each point (for the first curve only, to keep the labels readable); the points
    are joined in the order of ``order`` (default: ``annotate`` if given, else ``x``).
    """
    fig, ax = _ax(ax)
    order = order or annotate or x
    first = True
    for key, grp in table.groupby(by, sort=False):
        grp = grp.sort_values(order)
        xs, ys = _finite(grp[x]), _finite(grp[y])
        ax.plot(xs, ys, "o-", label=str(key))
        if annotate is not None and first:
            for xv, yv, a in zip(xs, ys, grp[annotate], strict=True):
                if np.isfinite(xv) and np.isfinite(yv):
                    ax.annotate(f"{a:.4g}", (xv, yv), textcoords="offset points",
                                xytext=(5, -10), fontsize=8)
        first = False
    if x == "rs_margin":
        ax.axvline(1.0, color="k", ls="--", lw=1, label="small-gain limit (margin = 1)")
    ax.set_xlabel(sweep_label(x))
    ax.set_ylabel(sweep_label(y))
    title = "Trade-off: disturbance rejection vs robustness"
    if annotate is not None:
        title += f" (points labelled by {annotate})"
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(title=by, loc="best")
    return fig


def plot_gimc_sweep(table, param: str, *, by="method", logx: bool | None = None):
    """What a GIMC sweep buys and costs, against one swept parameter: the rejection
    improvement at 0.1 rad/s and its maximum (top), and the price — the small-gain peak
    ``‖W_Δ T‖∞`` (robustly stable below 1) and the control gain ``‖T_ud‖∞`` (bottom, log
    scale; the swept bound itself as a dotted line when ``param`` is
    ``design.control_bound``). One line per value of ``by``."""
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 7))
    for key, grp in table.groupby(by, sort=False):
        grp = grp.sort_values(param)
        x = grp[param].to_numpy(dtype=float)
        top.plot(x, _finite(grp["rejection_100mrad_db"]), "o-", label=f"{key}: at 0.1 rad/s")
        top.plot(x, _finite(grp["rejection_max_db"]), "s--", label=f"{key}: maximum")
        bottom.plot(x, _finite(grp["rs_peak"]), "o-", label=f"{key}: ‖W_Δ T‖∞")
        bottom.plot(x, _finite(grp["control_gain"]), "s--", label=f"{key}: ‖T_ud‖∞")
    x = table[param].to_numpy(dtype=float)
    bottom.axhline(1.0, color="k", ls="--", lw=1, label="small-gain limit 1")
    if param == "design.control_bound":
        xs = np.unique(x)
        bottom.plot(xs, xs, "k:", lw=1, label="the bound on ‖T_ud‖∞")
    if logx if logx is not None else (np.all(x > 0) and x.max() / x.min() > 20):
        bottom.set_xscale("log")
    bottom.set_yscale("log")
    top.set_ylabel("rejection improvement [dB]")
    bottom.set_ylabel("peak gain [-]")
    bottom.set_xlabel(sweep_label(param))
    top.set_title(f"GIMC trade-off against {param}")
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_basis_convergence(rows: Sequence[Mapping], *, reference=None, ax=None):
    """Youla design γ (exact) against basis size, one line per basis pole."""
    fig, ax = _ax(ax)
    poles = sorted({r["pole"] for r in rows})
    for p in poles:
        pts = sorted((r["order"], r["gamma_exact"]) for r in rows if r["pole"] == p)
        ax.plot([a for a, _ in pts], [b for _, b in pts], "o-", label=f"Laguerre pole {p:g}")
    if reference is not None:
        ax.axhline(reference, color="k", ls="--", label=f"LMI optimum {reference:.4g}")
    ax.set_xlabel("basis size (number of Laguerre functions)")
    ax.set_ylabel("exact H∞ norm of the closed loop")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig
