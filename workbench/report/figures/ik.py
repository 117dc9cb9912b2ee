"""Figures of an inverse-kinematics run (§2.2, §3.4): task-space errors, joints, rates with the
detected jumps, and the singularity indicators."""
from __future__ import annotations

import numpy as np

from workbench.metrics.ik import detect_jumps
from workbench.report.figures import new_figure
from workbench.report.figures.registry import register_figures

__all__ = ["ik_figure", "draw_ik"]


@register_figures("ik")
def draw_ik(data) -> dict:
    """The IK figure of a result: config ``ik_figure`` = {"name", "title", "ik_methods"} names the
    figure, its title and the IK methods whose saved logs (``log-IKMETHOD.npz``) it draws, with
    their joint-rate jumps (:func:`workbench.metrics.ik.detect_jumps`)."""
    spec = data.config["ik_figure"]
    logs = {m: data.artifact(f"log-{m}.npz") for m in spec["ik_methods"]}
    return {spec["name"]: ik_figure(logs, spec["title"], {m: detect_jumps(log["qdot"]) for m, log in logs.items()})}


def ik_figure(logs: dict[str, dict], title: str = "", jumps: dict[str, list] | None = None):
    """Errors, joint positions and rates, and the singularity indicator on one time axis
    (one column per IK method); jumps are marked on the rate plot with their step numbers."""
    names = list(logs)
    fig, axes = new_figure(5, len(names), figsize=(5.2 * len(names), 13), sharex="col", squeeze=False)
    for c, name in enumerate(names):
        log = logs[name]
        t = np.asarray(log["t"])
        if t.size == 0:
            continue
        ax = axes[:, c]
        pe = np.asarray(log["position_error"]) * 1e3
        for i, lab in enumerate("xyz"):
            ax[0].plot(t, pe[:, i], label=lab)
        ax[0].set_ylabel("position error r^N − r [mm]")
        ax[0].legend(fontsize=7)
        oe = np.asarray(log["orientation_error"])
        for i, lab in enumerate(("12", "13", "23")):
            ax[1].plot(t, oe[:, i], label=f"O_{lab}")
        ax[1].set_ylabel("orientation error (2.14)")
        ax[1].legend(fontsize=7)
        q = np.asarray(log["q"])
        for j in range(q.shape[1]):
            ax[2].plot(t, q[:, j], label=f"q{j + 1}")
        ax[2].set_ylabel("joint coordinates")
        ax[2].legend(fontsize=6, ncol=4)
        qd = np.asarray(log["qdot"])
        for j in range(qd.shape[1]):
            ax[3].plot(t, qd[:, j], label=f"q̇{j + 1}")
        ax[3].set_ylabel("joint rates")
        for jmp in (jumps or {}).get(name, [])[:20]:
            k = jmp["step"] - 1
            if 0 <= k < t.size:
                ax[3].axvline(t[k], color="k", lw=0.5, ls=":")
                ax[3].annotate(f"{jmp['step']} (j{jmp['joint']})", (t[k], qd[k, jmp["joint"] - 1]), fontsize=6)
        ax[4].plot(t, log["manipulability"], label="√det(JJᵀ)")
        ax[4].plot(t, log["sigma_min"], label="σ_min(J)")
        ax[4].set_ylabel("singularity indicator")
        ax[4].set_xlabel("t [s]")
        a2 = np.asarray(log.get("a2", []), float)
        if a2.size == t.size and np.any(np.isfinite(a2)):  # RHC: the adaptive α2 (Fig. 3.31, RHS)
            tw = ax[4].twinx()
            tw.semilogy(t, a2, color="grey", lw=0.7, label="α2")
            tw.set_ylabel("α2", color="grey")
        ax[4].legend(fontsize=7)
        ax[0].set_title(name)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
