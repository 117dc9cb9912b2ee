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
# # 05 — Particle-swarm identification
#
# Thesis chapter 5: the model used by the controller is identified by particle swarm optimisation (PSO,
# eq. 5.2) from the tracking log — the cost is the mismatch of the accelerations the model predicts
# with those observed.
#
# * **Offline** (§5.2, 3-DOF robot arm (5.6)–(5.8), Table 5.1): an abstract-rotation FPI teaching run,
#   then PSO over five parameters (Θ1, L2, L3, m2, m3), then non-adaptive and adaptive computed-torque
#   control with the identified model.
# * **Online** (§5.1, van der Pol): every 30 steps the swarm's best replaces the controller's model.
#   The thesis' point: only the parameter *combinations* that matter for the trajectory are identified,
#   not the individual parameters — yet the tracking is precise.
#
# Both are experiments run by `workbench.run_experiment`; the identifiability analysis comes back in
# the result's `details.json` artifact (in memory). The quick size runs 1 s with 10 PSO iterations
# (inside the initial transient); the full size the thesis' 10 s with 2000.

# %%
import os

SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")  # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import numpy as np
import pandas as pd
from IPython.display import display
from matplotlib.figure import Figure
from matplotlib_inline.backend_inline import set_matplotlib_formats

import workbench as wb

set_matplotlib_formats("png")  # display(fig) shows a pyplot-free Figure, whatever the backend
print(f"size {SIZE}")


def parameter_table(summary):
    return pd.DataFrame({"true": summary["true_parameters"], "identified": summary["identified"],
                         "relative error": summary["relative_errors"]})


# %% [markdown]
# ## Offline identification of the 3-DOF arm (§5.2)

# %%
offline = wb.run_experiment("robot3-pso-offline", baselines=False, progress=False,
                            **(dict(duration=1, iterations=500) if QUICK else {}))
print(offline.text())
s, details = offline.summary, offline.artifacts["details.json"]
display(parameter_table(s))
display(offline.figures["pso_convergence"])
display(offline.figures["tracking_errors"])

# %% [markdown]
# What is asserted:
#
# * the swarm lowers the cost below that of the approximate model it starts from;
# * the parameters: the thesis reports them "almost exactly identified" — in the full size (2000
#   iterations) every one comes out within 1 %; the quick size's 500 iterations on a 1 s run within 3 %
#   (measured 1.1 %);
# * the tracking with the identified model stays within the thesis' ranges (identification run
#   −0.01…0.0075 m, non-adaptive CTC ±0.02 m, adaptive CTC −0.008…0.004 m). The workbench's errors
#   are an order of magnitude smaller; in the full size the identification is so close that the
#   non-adaptive CTC tracks as well as the adaptive one, where the thesis shows it ≈ 2× worse.

# %%
pso = details["pso"]
worst = max(abs(e) for e in s["relative_errors"].values())
ranges = {k: np.abs(np.array(v)).max() for k, v in s["tracking_error_range"].items()}
print(f"PSO cost {pso['cost']:.4g} (approximate model {pso['cost_at_initial_model']:.4g}, truth {pso['cost_at_truth']:.3g}); "
      f"worst relative parameter error {worst:.1%}")
print("max |q^N - q| per run:", {k: f"{v:.2e}" for k, v in ranges.items()})
assert pso["non_finite"] == 0 and pso["cost"] < pso["cost_at_initial_model"], "the swarm improves on its start"
assert worst < (0.03 if QUICK else 0.01), f"identified parameters off by {worst:.1%}"
assert all(v < 0.02 for v in ranges.values()), "every run tracks within the thesis' largest range (±0.02 m)"
assert ranges["adaptive_ctc_identified"] < 0.008, "the adaptive CTC within the thesis' adaptive range"

# %% [markdown]
# ## Online identification on the van der Pol oscillator (§5.1)

# %%
online = wb.run_experiment("vdp-pso-online", baselines=False, progress=False,
                           **(dict(duration=1, settle=0.5) if QUICK else {}))
print(online.text())
v, vd = online.summary, online.artifacts["details.json"]
display(parameter_table(v))
display(online.figures["vdp_pso_online"])

# %%
log = online.log
fig = Figure(figsize=(8, 3))
ax = fig.subplots()
ax.plot(log.time, log["q_nominal"][:, 0] - log["q"][:, 0], lw=0.8)
ax.set_xlabel("t [s]")
ax.set_ylabel("$q^N - q$ [m]")
ax.set_title("RFPT tracking while the swarm replaces the model")
display(fig)

# %% [markdown]
# The thesis' reading, and what is asserted: the individual parameters do not come out right — the
# log's last window excites only some directions of parameter space (its numerical rank is below the
# number of parameters, while the whole log's is full) — yet the adaptive tracking during
# identification is much more precise than computed torque with the identified model alone, which
# shows the identified model is not the true one. (The quick size runs 1 s, inside the initial
# transient; in the full size the identification run's error after 2 s is ±0.014 m against ±0.36 m.)

# %%
window, whole = vd["identifiability_last_window"], vd["identifiability_whole_log"]
n = len(window["names"])
error = {k: max(abs(lo), abs(hi)) for k, (lo, hi) in v["tracking_error_range"].items()}
print(f"last window: rank {window['rank']} of {n}; whole log: rank {whole['rank']} of {n}")
print(f"max |q^N - q| after {online.options.settle:g} s: identification {error['identification']:.3g} m, "
      f"CTC with the identified model {error['ctc_identified']:.3g} m")
assert all(abs(e) > 0.1 for e in v["relative_errors"].values()), "no individual parameter is identified"
assert window["rank"] < n == whole["rank"], "the window excites only some parameter directions"
assert 2 * error["identification"] < error["ctc_identified"], "adaptive tracking beats CTC with the identified model"
