"""The thesis' minimum seeking (§3.3.1, §3.3.2, Table 3.5) for gradient-newton's
``seeking="thesis"``: one step factor α kept across iterations, stopped when α < α_min."""
from __future__ import annotations

import numpy as np

__all__ = ["minimum_seeking"]


def minimum_seeking(f, fg, fgh, w, p, o) -> dict:
    """The thesis' minimum seeking (§3.3.1, §3.3.2, Table 3.5): steps w ← w + α·d with one step
    factor α *kept across iterations* — ×1.2 after a step that decreased J (at most 1), ÷1.2 after
    one that did not (the step is rejected; the §3.4 rule) — and stop when α < α_min
    (``step_stop``, Table 3.5's "stopping limit in minimum seeking") or after ``max_iter`` steps.
    There is no gradient test: §3.3.1 decreases α "to achieve finer localization of the ‖∇Φ‖ = 0
    point until either the minimal value α_max/100 or the maximum step number 1000 was
    achieved". d is the Newton direction −(∇²J)⁻¹∇J where ∇²J ≻ 0 (the GD→Newton transition of
    §3.3.2), else the shifted one −(∇²J + μI)⁻¹∇J with μ = −λ_min(∇²J) + 1e-8·max(1, λ_max) (a
    gradient-like step of the same scale). A trial step evaluates J alone; ∇J and ∇²J are
    evaluated again only after an accepted step (as the thesis' cost model has it)."""
    alpha, floor = float(o["alpha0_seek"]), float(o["step_stop"])
    J, g = (float(v[0]) if k == 0 else v.copy() for k, v in enumerate(fg(w, p)))
    status, it, accepted, rejected, d = "max_iter", 0, 0, 0, None
    while it < int(o["max_iter"]):
        if not np.isfinite(J) or not np.all(np.isfinite(g)):
            status = "non_finite"
            break
        if alpha < floor:
            status = "alpha_min"
            break
        it += 1
        if d is None:
            H = fgh(w, p)[2]
            try:
                np.linalg.cholesky(H)
                d = -np.linalg.solve(H, g)
            except np.linalg.LinAlgError:
                lam = np.linalg.eigvalsh(0.5 * (H + H.T))
                mu = -lam[0] + 1e-8 * max(1.0, abs(lam[-1]))
                d = -np.linalg.solve(H + mu * np.eye(H.shape[0]), g)
        Jn = float(f(w + alpha * d, p)[0][0])
        if Jn < J:
            w, d = w + alpha * d, None
            J, g = (float(v[0]) if k == 0 else v.copy() for k, v in enumerate(fg(w, p)))
            alpha = min(alpha * 1.2, 1.0)
            accepted += 1
        else:
            alpha /= 1.2
            rejected += 1
    return {"w": w, "J": J, "status": status, "iterations": it, "accepted_steps": accepted,
            "rejected_steps": rejected, "alpha": alpha, "gradient_norm": float(np.max(np.abs(g), initial=0.0))}
