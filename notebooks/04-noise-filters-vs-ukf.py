# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 04 — Noisy measurements: filters and FPI against the UKF
#
# Thesis §4.5 (van der Pol oscillator, Table 4.3): the position is measured with noise and the
# adaptive controller needs position, velocity and acceleration. Two FPI designs (FPI-1: affine moving
# window + continuous FPI; FPI-2: third-order low pass + RFPT) are compared with a FilterPy **UKF** on
# the approximate model, without noise, with Gaussian noise and with logistic noise. The thesis reports
# (Tables 4.4, 4.5) that the UKF is best without noise and FPI-2 best under noise of 1e-4.
#
# Each condition is one run of the experiment `vdp-filters-vs-ukf`; the grid of controller × noise × seed is
# the study of the same name, run by `workbench.run_study` (resumable: every finished case is stored at
# once, a second call recomputes nothing; `workbench sweep` runs the same grid as a sweep of kind
# `experiment` on a Dask cluster). Every controller sees the *same* noise for the same seed. The study
# judges the thesis' claims itself (its `verdicts`); the notebook asserts them — one holds here, one
# does **not**, and the notebook asserts what is measured.

# %%
import os

SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")  # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from IPython.display import display
from matplotlib.figure import Figure
from matplotlib_inline.backend_inline import set_matplotlib_formats

import workbench as wb

set_matplotlib_formats("png")  # display(fig) shows a pyplot-free Figure, whatever the backend
OUT = Path(tempfile.mkdtemp(prefix="workbench-notebook-"))  # the study folder of this session
print(f"size {SIZE}; results in {OUT}")

# %%
CONTROLLERS = ("fpi-2", "ukf-thesis") if QUICK else ("fpi-1", "fpi-2", "ukf-thesis", "ukf-standard")
CONDITIONS = ("no noise", "gaussian 1e-4") if QUICK else ("no noise", "gaussian 1e-5", "gaussian 1e-4", "logistic 1e-4")
SEEDS = 1 if QUICK else 3
T_END, TRANSIENT = (0.6, 0.2) if QUICK else (10.0, 2.0)
study = wb.run_study("vdp-filters-vs-ukf", out=OUT / "study", methods=CONTROLLERS, conditions=CONDITIONS, seeds=SEEDS,
                     workers=1, t_end=T_END, transient=TRANSIENT, progress=False)
print(study.text())
rows = pd.DataFrame(study.summary["rows"])
display(rows[rows["error_on"] == "true"].drop(columns="error_on"))

# %% [markdown]
# ## Mean absolute error of position and velocity, against the plant's true state
#
# Averaged over the seeds (the thesis' values for its own durations are in the study's `thesis`
# entry; the quick size runs 0.6 s instead of 10 s).

# %%
true = rows[rows["error_on"] == "true"]
agg = true.groupby(["condition", "method"])[["mae_q", "mae_qd"]].mean().unstack("method")
display(agg)
fig = Figure(figsize=(10, 3.5))
axes = fig.subplots(1, 2)
for ax, col, label in zip(axes, ["mae_q", "mae_qd"], ["MAE of q [m]", "MAE of q̇ [m/s]"]):
    agg[col].plot.bar(ax=ax, logy=True, rot=0)
    ax.set_ylabel(label)
    ax.legend(fontsize=7)
fig.tight_layout()
display(fig)

# %% [markdown]
# ## The thesis' claims, judged on the true state
#
# The verdicts compare FPI-2 with the thesis' UKF (`ukf-thesis`, its scaling α = 1e-2, β = 1e-3, κ = 0).
#
# * **UKF best without noise** (Table 4.4) — holds here.
# * **FPI-2 best at Gaussian 1e-4 (and logistic 1e-4)** (Tables 4.4/4.5) — measured differently: on the
#   plant's true state the UKF's position error stays below FPI-2's under noise too, so the study's
#   verdict is "fails", and that is what is asserted. (On each method's own *estimate* the picture
#   depends on the duration — in a 3 s run FPI-2's estimate is the closer one, in the quick size's
#   0.6 s the UKF's — so the verdicts on the estimate are listed above but not asserted.)
#
# FPI-1 (full size only) diverges in every 10 s run on this implementation; the study reports such runs
# as diverged rather than averaging them in, and the cell prints which methods had any.

# %%
verdicts = {v["claim"].split(" (")[0]: v for v in study.summary["verdicts"]
            if v["error_on"] == "true" and v["ukf"] == "ukf-thesis"}
for claim, v in verdicts.items():
    print(f"[{'holds' if v['holds'] else 'FAILS'}] {claim}: {v['reason'][:160]}")
assert verdicts["UKF best without noise"]["holds"] is True
assert verdicts["FPI-2 best at Gaussian 1e-4 and logistic 1e-4"]["holds"] is False
mae = true.groupby(["condition", "method"])["mae_q"].mean()
assert mae["no noise", "ukf-thesis"] < mae["no noise", "fpi-2"], "the UKF tracks best without noise"
assert mae["gaussian 1e-4", "ukf-thesis"] < mae["gaussian 1e-4", "fpi-2"], "measured: the UKF stays ahead under noise"
compared = rows[rows["method"].isin(["fpi-2", "ukf-thesis"])]
assert not compared["diverged"].any() and (compared["filter_failures"] == 0).all()
diverged = sorted(set(rows.loc[rows["diverged"], "method"]))
print("methods with diverged runs:", ", ".join(diverged) or "none")

# %% [markdown]
# ## One run up close
#
# One case of the grid run again as a single experiment: the same seed gives the same noise, hence
# exactly the study's numbers (asserted), and the result carries the log and the run's figure in memory.

# %%
noisy = "gaussian 1e-4"
case = true[(true["method"] == CONTROLLERS[-1]) & (true["condition"] == noisy)].iloc[0]
run = wb.run_experiment("vdp-filters-vs-ukf", method=case["method"], noise=case["noise"], amplitude=case["amplitude"],
                        seed=int(case["seed"]), t_end=T_END, transient=TRANSIENT, progress=False)
for metric in ("mae_q", "mse_q", "mae_qd", "mse_qd"):
    assert run.summary["metrics"]["true"][metric] == case[metric], f"{metric}: same seed, different result"
print(f"{case['method']}, {noisy}, seed {case['seed']}: MAE(q) {case['mae_q']:.4e} m in the study and alone")
display(run.figures["run"])

# %%
log = run.log
fig = Figure(figsize=(8, 4.5))
axes = fig.subplots(2, 1, sharex=True)
axes[0].plot(log.time, log["q_measured"][:, 0], ",", alpha=0.4, label="measured")
axes[0].plot(log.time, log["q"][:, 0], lw=1, label="true q")
axes[0].plot(log.time, log["q_estimated"][:, 0], lw=1, label="estimate")
axes[0].legend(fontsize=7)
axes[0].set_ylabel("q [m]")
axes[1].plot(log.time, log["qd"][:, 0] - log["qd_estimated"][:, 0], lw=0.8)
axes[1].set_ylabel("q̇ - estimate [m/s]")
axes[1].set_xlabel("t [s]")
axes[0].set_title(f"{case['method']}, {noisy}, seed {case['seed']}")
assert np.all(np.isfinite(log["qd_estimated"]))
display(fig)
