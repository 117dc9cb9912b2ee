"""Bounds and inequality constraints for the Newton-family solvers of the embedded NLP.

The embedded formulation (eq. 3.27) has no equality constraints, but a problem may bring a box
lbw ≤ w ≤ ubw (control bounds) and inequality rows h(w, p) ≤ 0 (path constraints and the state
bounds of the roll-out). The solvers "gradient-newton", "gradient-descent" and
"newton-compiled" treat them in two layers:

* **Box: projection** (projected Newton, D. P. Bertsekas, "Projected Newton methods for
  optimization problems with simple constraints", SIAM J. Control Optim. 20(2), 1982). At w,
  with g = ∇J and the projection P onto the box, the ε-active set is
  A = {i: w_i ≤ l_i + ε, g_i > 0} ∪ {i: w_i ≥ u_i − ε, g_i < 0}, ε = min(ε₀, ‖w − P(w − g)‖∞).
  The Newton direction is taken on the free variables F (H_FF, the active rows and columns
  replaced by the identity); the active variables move by their projected gradient step
  −(w − P(w − g))_A; every trial point is projected, w(t) = P(w + t d), and accepted by Armijo
  on the projected arc, J(w(t)) ≤ J(w) + σ gᵀ(w(t) − w). The stationarity measure is the
  projected gradient ‖w − P(w − g)‖∞ (equal to ‖g‖∞ without bounds). Bounds hold exactly.
* **h ≤ 0: augmented Lagrangian** (Powell–Hestenes–Rockafellar; Nocedal & Wright §17.4, Birgin
  & Martínez 2014). Inner problem: min over the box of
  L_ρ(w; λ) = J(w) + (1/2ρ) Σ_j (max(0, λ_j + ρ h_j(w))² − λ_j²),
  solved by the projected method above, warm started; then λ ← max(0, λ + ρh), and ρ ← 10ρ
  when the measure V = ‖max(h, −λ/ρ)‖∞ (feasibility and complementarity) did not fall below ¼
  of its previous value. Finished when the inner solve converged and V ≤ ``al_tol``; λ and ρ are
  NLP parameters of the inner problem, so its Functions (or its compiled whole solve) are built
  once and reused by every outer iteration.

The reported cost is J (never L_ρ) and the reported violation is the NLP's own (bounds, h⁺);
success needs the stopping test and that violation ≤ the problem's feasibility tolerance.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Callable

import casadi as ca
import numpy as np

from workbench.core.formulations.base import NLP

__all__ = ["AL_OPTIONS", "augmented_nlp", "clip", "projected_gradient", "active_set", "augmented_lagrangian"]

# outer-loop options shared by the three solvers
AL_OPTIONS = {"al_rho0": 10.0, "al_rho_max": 1e12, "al_tol": 1e-9, "al_max_outer": 30, "eps_active": 1e-8}


def needs_bounded_path(nlp: NLP) -> bool:
    """True when the NLP has a box or inequality rows (otherwise the solvers run unchanged)."""
    return bool(nlp.has_bounds or nlp.n_h)


def augmented_nlp(nlp: NLP) -> NLP:
    """The inner NLP of the augmented Lagrangian: same w, parameters [p; λ; ρ], objective
    L_ρ(w; λ), no h (the box stays); cached on ``nlp``. Without h it is ``nlp`` itself."""
    if not nlp.n_h:
        return nlp

    def build() -> NLP:
        lam, rho = ca.SX.sym("lambda", nlp.n_h), ca.SX.sym("rho")
        pe = ca.vertcat(nlp.p, lam, rho)
        shifted = ca.fmax(0, lam + rho * nlp.h)
        f = nlp.f + (ca.sumsqr(shifted) - ca.sumsqr(lam)) / (2 * rho)
        n_p = int(nlp.p.numel())
        pin = pe[:n_p]
        we = ca.SX.sym("w", nlp.n_w)
        pp = ca.SX.sym("pe", pe.numel())
        dec = nlp.decode(we, pp[:n_p])
        decode = ca.Function("decode", [we, pp], list(dec) if isinstance(dec, (list, tuple)) else [dec],
                             nlp.decode.name_in(), nlp.decode.name_out())
        defects = ca.Function("defects", [we, pp], [nlp.defects(we, pp[:n_p])])
        del pin
        return replace(nlp, p=pe, f=f, h=ca.SX(0, 1), h_scale=None, decode=decode, defects=defects, cache={})
    return nlp.function("augmented_lagrangian_nlp", build)


def clip(w: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(w, lb), ub)


def projected_gradient(w, g, lb, ub) -> np.ndarray:
    """w − P(w − g): zero exactly at a stationary point of J over the box."""
    return w - clip(w - g, lb, ub)


def active_set(w, g, lb, ub, eps) -> np.ndarray:
    """Boolean mask of the ε-active variables (at/near a bound with the gradient pushing out)."""
    return ((w <= lb + eps) & (g > 0)) | ((w >= ub - eps) & (g < 0))


def augmented_lagrangian(nlp: NLP, inner: Callable[[np.ndarray, np.ndarray], tuple], w0: np.ndarray,
                         p: np.ndarray, opts: dict) -> dict:
    """The PHR outer loop. ``inner(w, p_ext) -> (w, converged, iterations, status)`` minimises
    L_ρ over the box from w. Returns a dict with w, converged, status, outer and inner
    iteration counts, λ, ρ and the final measure V."""
    hfun = nlp.function("inequalities", lambda: ca.Function("h", [nlp.w, nlp.p], [nlp.h]))
    lam = np.zeros(nlp.n_h)
    rho = float(opts["al_rho0"])
    w = w0.copy()
    V_prev = np.inf
    inner_its, status, ok, outer, failed = 0, "max_outer", False, 0, 0
    for outer in range(1, int(opts["al_max_outer"]) + 1):
        w, conv, its, st = inner(w, np.concatenate([p, lam, [rho]]))
        inner_its += int(its)
        if not np.all(np.isfinite(w)):
            status = "non_finite"
            break
        failed = 0 if conv else failed + 1
        if failed >= 2:  # two inner solves in a row did not converge: the loop cannot certify anything
            status = f"inner_{st}"
            break
        hv = np.asarray(hfun(w, p)).reshape(-1)
        V = float(np.max(np.abs(np.maximum(hv, -lam / rho)), initial=0.0))
        if conv and V <= opts["al_tol"]:
            status, ok = "converged", True
            break
        lam = np.maximum(0.0, lam + rho * hv)
        if V > 0.25 * V_prev:
            rho = min(10.0 * rho, float(opts["al_rho_max"]))
        V_prev = V
    return {"w": w, "converged": ok, "status": status, "outer": outer, "inner": inner_its,
            "multipliers": lam, "rho": rho, "measure": V if outer else float("nan")}


def check_al_options(opts: dict) -> None:
    for key in ("al_rho0", "al_rho_max", "al_tol", "eps_active"):
        if not (np.isfinite(opts[key]) and opts[key] > 0):
            raise ValueError(f"{key}: must be a finite number > 0, got {opts[key]!r}")
    if isinstance(opts["al_max_outer"], bool) or int(opts["al_max_outer"]) != opts["al_max_outer"] or opts["al_max_outer"] < 1:
        raise ValueError(f"al_max_outer: must be a positive integer, got {opts['al_max_outer']!r}")
