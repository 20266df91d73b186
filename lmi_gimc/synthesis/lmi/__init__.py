"""H∞ synthesis by bounded-real-lemma LMIs in elimination form (cvxpy, Clarabel by default).

Layout
------
One module per stage, each a function from typed values to typed values:

* :mod:`.structure` — plant balancing, the projected LMIs and their limit forms
  (:func:`~.structure.design_plant` -> :class:`~.structure.DesignPlant`);
* :mod:`.gamma` — γ_opt: equilibration, rescaling passes, certified bounds, selection
  (:func:`~.gamma.gamma_stage` -> :class:`~.gamma.GammaStage`);
* :mod:`.reconstruct` — one controller level: full-information or (R, S) steps, the
  controller LMI, the map back to the original plant, verification
  (:func:`~.reconstruct.level_step` -> :class:`~.reconstruct.Level`);
* :mod:`.homotopy` — the walk in γ down to the target and the level delivered;
* :mod:`.synthesizer` — :class:`LmiSynthesizer`, :func:`compiled_lmi`, :func:`hinfsyn_lmi`;
* :mod:`.algebra` — linear-algebra helpers.

The solver plumbing (cvxpy and direct Clarabel SDPs, statuses, retries, the cache) is
:mod:`lmi_gimc.synthesis.conic`, shared with the other convex methods.

Method
------
For a generalized plant (conventions in :mod:`lmi_gimc.systems`)

    ẋ = A x + B1 w + B2 u,   z = C1 x + D11 w + D12 u,   y = C2 x + D21 w + D22 u

(``x[k+1]`` in discrete time) there is a stabilising controller with
``‖lft(P, K)‖∞ < γ`` iff there are symmetric ``R, S`` with (Gahinet & Apkarian 1994,
Thms 4.3 and 5.3; Iwasaki & Skelton 1994)

    N12ᵀ M_R(R, γ) N12 ≺ 0,    N21ᵀ M_S(S, γ) N21 ≺ 0,    [[R, I], [I, S]] ⪰ 0,

``N12 = blkdiag(null [B2ᵀ D12ᵀ], I)``, ``N21 = blkdiag(null [C2 D21], I)`` and, in
continuous time, ``M_R = [[A R + R Aᵀ, R C1ᵀ, B1], [C1 R, −γI, D11], [B1ᵀ, D11ᵀ, −γI]]``,
``M_S = [[Aᵀ S + S A, S B1, C1ᵀ], [B1ᵀ S, −γI, D11ᵀ], [C1, D11, −γI]]``; in discrete time
``A R + R Aᵀ → A R Aᵀ − R`` with ``C1 R C1ᵀ`` added to the ``(z, z)`` block (dually for S).
The LMIs are linear in γ; ``γ_opt`` is their infimum. ``D22`` does not enter: the
controller is designed for ``D22 = 0`` and mapped back by ``K = K̃ (I + D22 K̃)^{-1}``
(positive feedback ``u = K y``: with ``ỹ = y − D22 u`` the loop ``u = K̃ ỹ`` is that K).

γ_opt: the limit form and rescaling passes (accuracy)
------------------------------------------------------
The infimum is very often not attained by finite ``(R, S)`` and a plain interior-point
solve then stops far from it (seed problem, ``W2 = 0.1``: 2.4e-4 relative error; singular
seed: 4e-2). Three devices give the infimum to ~1e-7 instead:

1. *Free blocks, recursively* (singular problems, ``D12``/``D21`` rank deficient). Each
   projected LMI has the form ``Ψ(γ) + sym(Kᵀ X N)``; the block of X outside the range of
   ``N`` does not enter and goes to infinity in the limit, and the free off-diagonal block
   is removed by the elimination lemma, which leaves an LMI of the same form in the
   remaining block plus a variable-free LMI. Repeating this follows the infinite-zero
   structure (three levels for the seed problem: ``G_N`` has relative degree 3). The
   coupling becomes ``[[R_u, U_Rᵀ U_S], [U_Sᵀ U_R, S_u]] ⪰ 0`` on the remaining blocks.
2. *Variables at infinity on stable modes*: ``D21`` square and invertible (every
   ``augw`` plant, ``y = w − G u``, and every GIMC Q-design plant, where ``y = d``) lets
   ``S → ∞`` on the stable invariant subspace of ``Ã = A − B1 D21⁻¹ C2``; the S-LMI keeps
   ``S_u = Uᵀ S U`` on the other modes (U orthonormal, from an ordered Schur form) and the
   coupling becomes ``[[R, U], [Uᵀ, S_u]] ⪰ 0``. With ``Ã`` stable (disturbance
   feedforward) S disappears and only the R-LMI and ``R_u ⪰ 0`` remain. ``D12`` square
   (output estimation) is the dual (``R → ∞``).
3. *Rescaling passes*: the first pass is solved on equilibrated data (diagonal
   power-of-two scalings of the variables and of the block rows, symmetric Ruiz
   iterations); after each solve the variables are rescaled by a congruence with the
   square root of the solution and each block by the inverse square root of its slack
   (:func:`.algebra.expand_factor`), and the problem is solved again; the passes stop when γ changes
   by less than ``pass_rtol`` relative (default 1e-6) or lies that close above the
   certified lower bound. A pass Clarabel does not finish is retried with other settings.

These LMIs are solved non-strictly (margin 0: ``γ_opt`` is an infimum, and a margin as
small as ``1e-9·‖data‖`` moved it by 1e-3 on a discretised seed problem).
``gamma_opt_accuracy`` comes from certified bounds wherever they are obtained: below,
weak duality with the pass's duals moved exactly onto the dual constraints (positive
semidefinite by construction, checked); above, a point whose blocks are positive definite
beyond the rounding allowance (checked by their eigenvalues on the equilibrated data, an
exact transform of the original ones). γ_opt is a pass's γ clipped into the bracket and
the accuracy its distance to the farther bound (at least ``max(pass_rtol, 1e-6)·γ_opt``).
A pass below a certified lower bound is discarded; a wide bracket triggers a second run
(variables rescaled only) and, for γ far from 1, a γ stage with z rescaled. Without both
bounds the passes' agreement is used, widened to the bound there is and to the delivered
controller's exact norm. ``info["gamma_certified"]`` and ``info["gamma_bounds"]`` say
which. docs/lmi.md gives the measurements.

Discrete time
-------------
By default (``discrete_route="bilinear"``) a discrete plant is designed on its Tustin
continuous equivalent (:mod:`lmi_gimc.bilinear`, ``α = 2/dt``: the same closed-loop H∞
norms) and the controller mapped back and verified on the discrete plant; the discrete
LMIs below are the fallback, and ``discrete_route="direct"`` uses them alone.

The delivered controller (conditioning)
---------------------------------------
Near ``γ_opt`` the controllers have poles running off to infinity, so the controller is
designed at ``γ_b = (1 + backoff)·γ_opt`` (default backoff 0.01) or at an explicit
``gamma=``. It is reached by a short homotopy in γ (:func:`.homotopy._homotopy`): one level further
from γ_opt (``e = γ/γ_opt − 1`` = the target's ``e`` divided by the step ratio, at most 1),
then steps ×0.1 in ``e`` (×0.2 for singular problems, whose limit form has elimination
levels: a first level 5× the backoff; 10× gave the seed controllers with 5× faster poles
and a third step, measured), shortened
after a failure. Each step is solved in the coordinates of the previous solution, with a
trust region there that bounds the controller gain. The delivered controller is verified
independently (closed loop stable, exact norm ≤ its level); an intermediate level is only
checked for closed-loop stability (its solution serves as the next step's coordinates) and
verified in full when the walk has to step back to it or deliver it — a level that then
fails is marked failed in ``info["homotopy"]`` and the walk steps back further. Each step
is designed 5 % of the way
from the level to γ_opt (at least ``(1 − 1e-4)·level``) so that the solver's tolerance and
the accuracy of the exact norm on a stiff closed loop (fast controller poles: ~1e-5) cannot
push it over (with 1e-4 alone, the singular seed's steps missed their levels by up to
3e-4). On the regular
problems of problems/ this takes two steps; a direct step at the target is cheaper still
but returns controllers with poles 10–1000× faster (measured), which is what the first
step avoids. ``z`` is scaled by ``1/γ_opt`` for this stage. Two routes:

* *Full information + exact estimator* (disturbance feedforward plants): the LMI in
  ``(R, W = F R, L)`` of ``u = F x + L w``, minimising a bound on ``‖[W, L]‖`` with the
  trust region ``R ⪰ ρ I`` (so ``‖F‖ ≤ τ/ρ``: a bound on the feedback gain, hence on the
  controller poles); the controller is ``u = F x̂ + L ŵ`` with the exact estimate
  ``ŵ = D21⁻¹(y − C2 x̂)``, whose error dynamics ``A − B1 D21⁻¹ C2`` are stable and not
  excited. Output-estimation plants use the dual.
* *Elimination form* (all other plants): ``(R, S)`` at the midpoint between ``γ_opt`` and
  the level, minimising ``tr R + tr S`` in the balanced coordinates of the previous
  step (``R = S = Σ``; this keeps the closed-loop Lyapunov matrix, whose condition is
  about ``4 σ_max²``, as well conditioned as the level allows, and drives modes with
  ``σ = 1`` — ``R − S⁻¹`` rank deficient — out of the controller: reduced order); if its
  controller fails, the LMI margin is maximised at bounded trace instead. The controller
  is the minimum-norm solution ``Ω = [[AK, BK], [CK, DK]]`` of the closed-loop BRL at the
  Lyapunov matrix ``[[Σ, N], [Nᵀ, diag σ]]``, ``N = diag(√(σ² − 1))`` on the kept modes
  (``σ − 1/σ > reduced_order_tol·max(1, max(σ − 1/σ))``), at the level; ``‖Ω‖ ≤ τ``
  bounds the fastest pole.

If the requested ``γ_b`` cannot be reached numerically (the singular seed problem's
controller at 1 % backoff already has a pole near 1e4 rad/s; at 0.1 % it is out of reach),
the controller of the lowest verified level is returned with a :class:`UserWarning` and
``info["backoff_achieved"]``; with an explicit ``gamma=`` this raises
:class:`InfeasibleError` instead. ``design.gamma_target`` is always the level the delivered
controller was verified against.

Scaling
-------
The plant is balanced first: a power-of-two diagonal state similarity from
:func:`scipy.linalg.matrix_balance` on ``[[|A|, |B|], [|C|, 0]]`` (bordered to a square
matrix) and power-of-two scalings of ``u`` and ``y``; the controller maps back as
``K = Su K̃ Sy``. ``z`` (hence γ) is scaled for γ_opt only when γ lies far from 1; the
controller stage scales ``z`` by ``1/γ_opt`` (the elimination route, for γ_opt > 1,
``z`` and ``w`` by ``1/√γ_opt`` each).

Compiled form
-------------
Every LMI is ``G0 + Σ_k x_k G_k ⪰ 0`` in a decision vector ``x`` and is built in cvxpy as
``reshape(F @ x + f)`` with ``F``, ``f`` :class:`cvxpy.Parameter` objects
(``Parameter @ Variable`` is DPP). A new plant of the same structure only needs new numbers:
cvxpy then skips canonicalisation. The compiled problems are kept in the module-level LRU
cache of :mod:`lmi_gimc.synthesis.conic`, keyed by the LMI sizes (:class:`LmiSynthesizer`,
:func:`compiled_lmi`);
``info["compile_time"]`` and ``info["solve_time"]`` separate the two costs. A new compiled
problem is canonicalised with placeholder data first, so every solve, cold cache or warm,
takes the same path (parameter substitution, a fresh solver instance, no warm start): the
result is a pure function of the plant, bit-identical whatever was solved before.

With Clarabel (the default) the affine SDPs go to the solver directly by default
(``interface="direct"``, :class:`lmi_gimc.synthesis.conic.ClarabelSDP`): their conic form
``A x + s = b`` with PSD triangle (and second-order) cones is immediate, so there is nothing
to canonicalise and cvxpy's per-solve parameter substitution, dual recovery and unpacking
(~3 ms per SDP, as much as Clarabel itself on the problem files) are not spent.
``interface="cvxpy"`` keeps the DPP path above (and every other solver uses it); the two are
tested to agree. Clarabel gets the true sparsity of ``A`` (cvxpy's dense Parameters store
every entry, zeros included; the true pattern made the KKT factorisations 2–5× cheaper: n =
24 design 68 s → 12 s), except in the full-information steps of singular problems, see
``fi_kw``.

Solver status
-------------
A γ_opt pass ending "optimal_inaccurate" (Clarabel's "AlmostSolved") is used when its
primal-dual gap is ≤ 1e-5·max(1, γ) and its residuals ≤ 1e-6 (:func:`.gamma._acceptable`); the gap
enters ``gamma_opt_accuracy``. If no pass is usable, the γ_opt passes are retried once with
``gamma._RETRY_OPTIONS`` (Clarabel: tolerances 1e-7, at least 1000 iterations;
``info["gamma_retry"]``) before :class:`SolverError` is raised. Controller-stage solves
accept "optimal_inaccurate" as is: their controllers are verified independently.

References
----------
P. Gahinet and P. Apkarian, "A linear matrix inequality approach to H∞ control",
Int. J. Robust Nonlinear Control 4 (1994) 421–448.
T. Iwasaki and R. E. Skelton, "All controllers for the general H∞ control problem: LMI
existence conditions and state space formulas", Automatica 30 (1994) 1307–1317.
"""

from __future__ import annotations

from ..conic import DEFAULT_SOLVER, sdp_solvers
from .synthesizer import LmiSynthesizer, clear_cache, compiled_lmi, hinfsyn_lmi

__all__ = [
    "hinfsyn_lmi",
    "LmiSynthesizer",
    "compiled_lmi",
    "sdp_solvers",
    "DEFAULT_SOLVER",
    "clear_cache",
]
