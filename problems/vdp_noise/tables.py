"""§4.5's noise conditions, the thesis' Tables 4.4 (position) and 4.5 (velocity) tracking errors,
and its three claims judged on a study's aggregate by the public judges (:mod:`workbench.verdicts`)."""
from __future__ import annotations

import workbench as wb
from workbench_problems.vdp_noise.methods import UKF_METHODS

CONDITIONS = {
    "no noise": {"noise": "none", "amplitude": 0.0},
    "gaussian 1e-5": {"noise": "gaussian", "amplitude": 1e-5},
    "gaussian 1e-4": {"noise": "gaussian", "amplitude": 1e-4},
    "logistic 1e-4": {"noise": "logistic", "amplitude": 1e-4},
}
_T44 = {  # condition: (MAE FPI1, FPI2, UKF, MSE FPI1, FPI2, UKF) — trajectory tracking error
    "no noise": (0.003477, 0.00069472, 0.00036234, 1.538e-05, 6e-07, 1.7e-07),
    "gaussian 1e-5": (0.0034724, 0.00069474, 0.00041416, 1.535e-05, 6e-07, 2.4e-07),
    "gaussian 1e-4": (0.00388562, 0.0006954, 0.0018963, 1.908e-05, 6e-07, 7.24e-06),
    "logistic 1e-4": (0.00443953, 0.00069657, 0.00326782, 2.463e-05, 6.1e-07, 2.302e-05),
}
_T45 = {  # the same for the derivative (velocity) tracking error
    "no noise": (0.01281402, 0.00347075, 0.00355144, 0.00020169, 1.491e-05, 1.554e-05),
    "gaussian 1e-5": (0.01282307, 0.00348547, 0.00729481, 0.00020182, 1.516e-05, 9.055e-05),
    "gaussian 1e-4": (0.01401114, 0.00511788, 0.06556157, 0.00026439, 4.066e-05, 0.0074151),
    "logistic 1e-4": (0.0161083, 0.00839336, 0.17379961, 0.00036574, 0.00010992, 0.04516468),
}
THESIS_TABLES = {
    cond: {fam: {"mae_q": _T44[cond][i], "mse_q": _T44[cond][i + 3], "mae_qd": _T45[cond][i], "mse_qd": _T45[cond][i + 3]}
           for i, fam in enumerate(("FPI-1", "FPI-2", "UKF"))}
    for cond in CONDITIONS
}


def thesis_family(method: str) -> str | None:
    """The column of Tables 4.4/4.5 a method stands for: FPI-2 exactly, FPI-1 and UKF by prefix."""
    if method == "fpi-2":
        return "FPI-2"
    return next((fam for prefix, fam in (("fpi-1", "FPI-1"), ("ukf", "UKF")) if method.startswith(prefix)), None)


CLAIMS = {
    1: "UKF best without noise (position error, Table 4.4)",
    2: "FPI-2 best at Gaussian 1e-4 and logistic 1e-4 (position and velocity, Tables 4.4/4.5)",
    3: "the UKF's velocity error grows most with noise (Table 4.5)",
}
NOISY = ("gaussian 1e-4", "logistic 1e-4")  # the conditions of claims 2 and 3
ALL_METRICS = ("mae_q", "mse_q", "mae_qd", "mse_qd")


def verdicts(summary: dict) -> list[dict]:
    """Each claim × UKF configuration × error measure: holds / does not hold / n/a, with the numbers.

    FPI-1 is represented by ``fpi-1`` if it completed, else by ``fpi-1-warmup``. A comparison
    counts only if the difference exceeds 5 % (:data:`workbench.verdicts.MARGIN`);
    claim 3 compares the growth factors MAE_q̇(noisy)/MAE_q̇(no noise)."""
    judge = wb.verdicts
    methods = summary["methods"]
    out = []
    for err in ("true", "estimate"):
        fpi1 = next((m for m in ("fpi-1", "fpi-1-warmup") if m in methods and
                     all(judge.cell_mean(summary, err, c, m, "mae_q") is not None for c in summary["conditions"])), None)
        fpis = [m for m in (fpi1, "fpi-2") if m in methods and m is not None]
        conds = [c for c in NOISY if c in summary["conditions"]]
        for ukf in (m for m in methods if m in UKF_METHODS):
            judged = (
                (1, judge.outperforms(summary, err, "no noise", ukf, fpis)),
                (2, judge.outperforms_everywhere(summary, err, conds, "fpi-2", [m for m in (fpi1, ukf) if m is not None],
                                                 ALL_METRICS) if "fpi-2" in methods else (None, "missing runs")),
                (3, judge.grows_least(summary, err, "no noise", conds, fpis, ukf, "mae_qd", "MAE(q̇ error)")),
            )
            out += [{"claim": CLAIMS[n], "ukf": ukf, "error_on": err, "holds": holds, "reason": reason}
                    for n, (holds, reason) in judged]
    return out
