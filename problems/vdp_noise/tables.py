"""§4.5's noise conditions, the thesis' Tables 4.4 (position) and 4.5 (velocity) tracking errors,
and its three claims, declared for the study's aggregate (:class:`workbench.Outperforms`,
:class:`workbench.GrowsMost`; judged by the framework with its 5 % margin)."""
from __future__ import annotations

from workbench import EachOf, FirstCompleted, GrowsMost, Outperforms
from workbench_problems.vdp_noise.controllers import UKF_CONTROLLERS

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


def thesis_family(controller: str) -> str | None:
    """The column of Tables 4.4/4.5 a controller stands for: FPI-2 exactly, FPI-1 and UKF by prefix."""
    if controller == "fpi-2":
        return "FPI-2"
    return next((fam for prefix, fam in (("fpi-1", "FPI-1"), ("ukf", "UKF")) if controller.startswith(prefix)), None)


CLAIM_TEXTS = {
    1: "UKF best without noise (position error, Table 4.4)",
    2: "FPI-2 best at Gaussian 1e-4 and logistic 1e-4 (position and velocity, Tables 4.4/4.5)",
    3: "the UKF's velocity error grows most with noise (Table 4.5)",
}
NOISY = ("gaussian 1e-4", "logistic 1e-4")  # the conditions of claims 2 and 3
ALL_METRICS = ("mae_q", "mse_q", "mae_qd", "mse_qd")
#: one verdict per UKF configuration the study ran; FPI-1 is fpi-1 if it completed, else fpi-1-warmup
UKF = EachOf("ukf", UKF_CONTROLLERS)
FPI_1 = FirstCompleted(("fpi-1", "fpi-1-warmup"))
CLAIMS = (
    Outperforms(CLAIM_TEXTS[1], winner=UKF, rivals=(FPI_1, "fpi-2"), conditions=("no noise",)),
    Outperforms(CLAIM_TEXTS[2], winner="fpi-2", rivals=(FPI_1, UKF), conditions=NOISY, metrics=ALL_METRICS),
    GrowsMost(CLAIM_TEXTS[3], subject=UKF, rivals=(FPI_1, "fpi-2"), baseline="no noise", conditions=NOISY,
              metric="mae_qd", label="MAE(q̇ error)"),
)
