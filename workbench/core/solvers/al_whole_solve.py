"""The augmented-Lagrangian outer loop as ONE symbolic CasADi Function around a compiled
Newton-family whole solve, so a problem with inequality rows h(w, p) ≤ 0 (path constraints,
the state bounds of the roll-out) is solved by one Function call — in Python and, exported, in
C (:mod:`workbench.export`) — like a problem without them.

The loop is the PHR outer loop of :func:`workbench.core.solvers.bounded.augmented_lagrangian`,
step for step (Nocedal & Wright §17.4): from λ = 0, ρ = ρ₀, repeat at most ``al_max_outer``
times

1. w ← inner(w, [p; λ; ρ]) — the projected Newton solve of min over the box of
   L_ρ(w; λ) = J(w) + (1/2ρ) Σ_j (max(0, λ_j + ρ h_j(w))² − λ_j²), warm started;
2. stop ("non_finite") if w is not finite; stop ("inner_<status>") if two inner solves in a row
   did not converge;
3. V = ‖max(h(w), −λ/ρ)‖∞ (feasibility and complementarity); stop ("converged") if the inner
   solve converged and V ≤ ``al_tol``;
4. λ ← max(0, λ + ρh); ρ ← min(10ρ, ρ_max) if V > ¼·V_previous.

"max_outer" if no stop held. Outer iteration k+1 sits in the branch taken only while the loop
is unfinished (as the Newton steps of :func:`workbench.core.solvers.newton_whole_solve._nested_steps`),
so a solve that stops after two outer iterations costs two inner solves.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP
from workbench.core.solvers.newton_whole_solve import _nested_steps

__all__ = ["RESULT_STATUS", "al_solve_function"]

#: The status of a compiled Newton-family solve by code (the index): the inner solve's own
#: outcomes, "infeasible" (converged, but the violation exceeds the problem's tolerance) and
#: the outer loop's. The exported C header lists the same codes.
RESULT_STATUS = ("converged", "max_iter", "stalled", "non_finite", "infeasible", "max_outer",
                 "inner_max_iter", "inner_stalled", "inner_non_finite")
_CODE = {name: code for code, name in enumerate(RESULT_STATUS)}


def inner_status(info: ca.MX) -> tuple[ca.MX, ca.MX]:
    """(converged and finite, status code) of a whole solve's info vector [J, converged, steps,
    code, stationarity, violation, finite] (code 0 max_iter, 1/2/4 converged, 3 stalled), read as
    the solvers read it: "non_finite" first, then "converged", else max_iter or stalled."""
    conv, code, finite = info[1], info[3], info[6]
    ok = ca.logic_and(conv, finite)
    status = ca.if_else(finite == 0, _CODE["non_finite"],
                        ca.if_else(conv, _CODE["converged"], ca.if_else(code == 3, _CODE["stalled"], _CODE["max_iter"])))
    return ok, status


def al_solve_function(nlp: NLP, inner: ca.Function, opts: dict, name: str = "al_solve") -> ca.Function:
    """``(w0, p) -> (w, info, multipliers)`` with info = [converged, inner iterations, status code
    (:data:`RESULT_STATUS`), outer iterations, measure V, ρ]: at most ``opts["al_max_outer"]``
    PHR outer iterations around ``inner`` = ``(w0, [p; λ; ρ]) -> (w, info, …)``, the whole solve
    of the augmented subproblem (:func:`workbench.core.solvers.bounded.augmented_nlp`, or the
    staged one of riccati-newton). ``opts`` carries al_rho0, al_rho_max, al_tol, al_max_outer."""
    if not nlp.n_h:
        raise ValueError("nlp: the augmented-Lagrangian loop needs inequality rows h")
    n, nh, n_p = nlp.n_w, nlp.n_h, int(nlp.p.numel())
    if inner.nnz_in(1) != n_p + nh + 1:
        raise ValueError(f"inner: expected parameters [p; λ; ρ] of {n_p + nh + 1} entries, got {inner.nnz_in(1)}")
    rho_max, tol = float(opts["al_rho_max"]), float(opts["al_tol"])
    h = ca.Function("inequalities", [nlp.w, nlp.p], [nlp.h])
    # state s = [w; done; code; outer; inner iterations; failed in a row; ρ; V_previous; V; λ]
    s, p = ca.MX.sym("s", n + 8 + nh), ca.MX.sym("p", n_p)
    w, code, outer, its, failed, rho, V_prev, V = (s[:n], s[n + 1], s[n + 2], s[n + 3], s[n + 4], s[n + 5],
                                                   s[n + 6], s[n + 7])
    lam = s[n + 8:]
    out = inner(w, ca.vertcat(p, lam, rho))
    w_new, info = out[0], out[1]
    ok, status = inner_status(info)
    w_finite = ca.sum1(ca.fabs(w_new)) < np.inf  # NaN or inf anywhere → 0
    failed_new = ca.if_else(ok, 0, failed + 1)
    hv = h(w_new, p)
    V_new = ca.mmax(ca.fabs(ca.fmax(hv, -lam / rho)))
    gave_up = failed_new >= 2
    done_ok = ca.logic_and(ok, V_new <= tol)
    code_new = ca.if_else(w_finite == 0, _CODE["non_finite"],
                          ca.if_else(gave_up, _CODE["inner_max_iter"] + (status - _CODE["max_iter"]),
                                     ca.if_else(done_ok, _CODE["converged"], code)))
    stop = ca.logic_or(ca.logic_or(w_finite == 0, gave_up), done_ok)
    measured = ca.logic_and(w_finite, 1 - gave_up)  # Python's loop computes V only past both stops
    go_on = 1 - stop
    lam_next = ca.if_else(go_on, ca.fmax(0, lam + rho * hv), lam)
    rho_next = ca.if_else(ca.logic_and(go_on, V_new > 0.25 * V_prev), ca.fmin(10 * rho, rho_max), rho)
    s_next = ca.vertcat(w_new, stop, code_new, outer + 1, its + info[2], failed_new, rho_next,
                        ca.if_else(go_on, V_new, V_prev), ca.if_else(measured, V_new, V), lam_next)
    step = ca.Function("al_outer_step", [s, p], [s_next])

    w_in, p_in = ca.MX.sym("w0", n), ca.MX.sym("p", n_p)
    s0 = ca.vertcat(w_in, 0, _CODE["max_outer"], 0, 0, 0, float(opts["al_rho0"]), np.inf, np.nan, ca.DM.zeros(nh))
    sK = _nested_steps(step, n, int(opts["al_max_outer"]))(s0, p_in)
    converged = sK[n + 1] == _CODE["converged"]
    info_out = ca.vertcat(converged, sK[n + 3], sK[n + 1], sK[n + 2], sK[n + 7], sK[n + 5])
    return ca.Function(name, [w_in, p_in], [sK[:n], info_out, sK[n + 8:]], ["w0", "p"], ["w", "info", "multipliers"])
