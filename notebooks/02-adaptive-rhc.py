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
# # 02 — Adaptive receding-horizon control: Furuta and SCARA
#
# Thesis §3.3: a receding-horizon optimiser plans on a **heavy** model (masses and inertias ×2, Table 3.2)
# with the embedded-dynamics formulation; the optimised trajectory $q^O$ is then tracked on the *exact*
# plant by a fixed-point-iteration (FPI) adaptive controller that only knows an **approximate** model
# (×0.5). The thesis' claims: the adaptive tracking of the optimised trajectory is precise, and the
# tracking forces are much smaller than the optimiser's — the heavy model makes the optimiser plan for
# forces the real system never needs.
#
# Each closed loop is one call of `workbench.run_experiment(NAME, **options)` (the same run as
# `workbench simulate NAME`); the result holds the summary, the labelled logs and the figures in
# memory. The claims are asserted on what comes back.

# %%
import os

SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")  # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import numpy as np
from IPython.display import display
from matplotlib.figure import Figure
from matplotlib_inline.backend_inline import set_matplotlib_formats

import workbench as wb

set_matplotlib_formats("png")  # display(fig) shows a pyplot-free Figure, whatever the backend
STEPS = 300 if QUICK else 4000
print(f"size {SIZE}: {STEPS} steps")

# %% [markdown]
# ## Furuta pendulum (3.28): Dineva's FPI against plain computed-torque control
#
# `compare_adaptive=True` runs the same RHC + tracking twice: with the FPI deformation (adaptive) and
# as plain CTC with the approximate model (non-adaptive). Both logs come back in `result.logs`.

# %%
furuta = wb.run_experiment("furuta-adaptive-rhc", steps=STEPS, compare_adaptive=True, progress=False, figures=False)
print(furuta.text())
logs = furuta.logs
fig = Figure(figsize=(8, 5))
axes = fig.subplots(2, 1, sharex=True)
for label, log in logs.items():
    err = log["q_optimized"] - log["q"]
    for j, ax in enumerate(axes):
        ax.plot(log.time, err[:, j], lw=1, label=label.replace("_", "-"))
for j, ax in enumerate(axes):
    ax.set_ylabel(f"$q^O_{j + 1} - q_{j + 1}$ [rad]")
    ax.legend(fontsize=8)
axes[-1].set_xlabel("t [s]")
axes[0].set_title("Tracking error of the optimised trajectory")
display(fig)

# %% [markdown]
# The adaptive tracker follows $q^O$ more than ten times more closely than computed torque with the
# same approximate model, on both joints, and no RHC solve failed:

# %%
s = furuta.summary
rms_a, rms_n = np.array(s["adaptive"]["rms_error_optimized"]), np.array(s["non_adaptive"]["rms_error_optimized"])
print(f"RMS(q^O - q): adaptive {rms_a}, non-adaptive {rms_n}; ratio {(rms_n / rms_a).round(1)}")
assert s["adaptive"]["failed_solves"] == 0 and s["adaptive"]["finite"]
assert np.all(rms_a * 10 < rms_n), "the FPI tracks the optimised trajectory > 10× more precisely than CTC"

# %% [markdown]
# Forces: what the optimiser plans on the heavy model ($F^o$) against what the adaptive tracker
# exerts on the exact plant ($F^a$). The thesis calls the tracking forces "much smaller"; what the
# workbench measures is a factor of about **2** per joint — the heavy model's mass factor.

# %%
log = logs["adaptive"]
fig = Figure(figsize=(8, 5))
axes = fig.subplots(2, 1, sharex=True)
for j, ax in enumerate(axes):
    ax.plot(log.time, log["force_optimized"][:, j], lw=1, label="$F^o$ planned by the optimiser (heavy model)")
    ax.plot(log.time, log["force_applied"][:, j], lw=1, label="$F^a$ exerted by the adaptive tracker")
    ax.set_ylabel(f"joint {j + 1} [N·m]")
    ax.legend(fontsize=7)
axes[-1].set_xlabel("t [s]")
display(fig)
ratio = np.max(np.abs(log["force_optimized"]), axis=0) / np.max(np.abs(log["force_applied"]), axis=0)
print("max |F^o| / max |F^a| per joint:", ratio.round(3))
assert np.all((1.5 < ratio) & (ratio < 2.5)), f"the optimiser plans about twice the force exerted: {ratio}"

# %% [markdown]
# ## With unmodelled LuGre friction (§3.3.1.1)
#
# The plant now has LuGre friction (3.30, Table 3.3) with its hidden bristle state $z$; neither the
# optimiser nor the tracker models it. The thesis: precise adaptive tracking despite the friction.
# This run keeps its figures (`result.figures`, matplotlib Figures made without pyplot); one of them
# shows the friction force and the bristle state.

# %%
lugre = wb.run_experiment("furuta-lugre", steps=STEPS, compare_adaptive=True, progress=False)
print(lugre.text())
rms_a = np.array(lugre.summary["adaptive"]["rms_error_optimized"])
rms_n = np.array(lugre.summary["non_adaptive"]["rms_error_optimized"])
assert np.all(rms_a * 10 < rms_n), f"the FPI compensates the friction: {rms_a} vs {rms_n}"
print("figures:", ", ".join(lugre.figures))
display(lugre.figures["adaptive_friction"])
display(lugre.figures["adaptive_errors"])

# %% [markdown]
# ## SCARA (3.33)–(3.36) on the heavy model (§3.3.2)
#
# A 4-DOF SCARA arm (q1 prismatic): embedded RHC with the gradient-descent → Newton transition on the
# heavy model (Table 3.4), third-order smoothing (3.32, Λ_filt = 800) of the optimised trajectory, and
# abstract-rotation FPI tracking (Algorithm 1, Table 3.5). Set 1: Δt = 1e-4 s, HL = 12.

# %%
# JIT-compiling the SCARA's HL = 12 derivatives takes longer than the quick run itself
scara = wb.run_experiment("scara-heavy-rhc", set=1, steps=STEPS, compare_adaptive=True, progress=False,
                          figures=False, **({"jit": "off"} if QUICK else {}))
print(scara.text())
assert all(scara.summary[v]["failed_solves"] == 0 and scara.summary[v]["finite"] for v in ("adaptive", "non_adaptive"))
log = scara.logs["adaptive"]
fig = Figure(figsize=(8, 7))
axes = fig.subplots(len(log.coordinates), 1, sharex=True)
for j, ax in enumerate(axes):
    ax.plot(log.time, log["q_nominal"][:, j], "k--", lw=1, label="$q^N$")
    ax.plot(log.time, log["q_smoothed"][:, j], lw=1, label="$q^{Os}$ smoothed optimum")
    ax.plot(log.time, log["q"][:, j], lw=1, label="$q$")
    ax.set_ylabel(log.coordinates[j])
axes[0].legend(fontsize=7)
axes[-1].set_xlabel("t [s]")
display(fig)

# %% [markdown]
# ## The same SCARA loop at 10 kHz, compiled
#
# `solver="newton-compiled", loop="compiled"` runs each control cycle — the whole Newton solve, the
# smoothing, the abstract-rotation FPI and the CTC — as one compiled C call (`workbench.loop.compiled`);
# Python only steps the plant and writes the log. The real-time factor is simulated time / wall time of
# the loop (compilation happens once, before it, and is cached on disk). The quick size runs the same
# Function in CasADi's virtual machine, so its factor says nothing about speed.
#
# Asserted: the compiled cycle tracks like the Python loop — the RMS errors agree to 1 % (the two
# loops use different Newton implementations, so not bit for bit).

# %%
fast = wb.run_experiment("scara-heavy-rhc", set=1, steps=STEPS, compare_adaptive=True, progress=False, figures=False,
                         solver="newton-compiled", loop="compiled", **({"solver_options": {"jit": False}} if QUICK else {}))
for label in ("adaptive", "non_adaptive"):
    s, slow = fast.summary[label], scara.summary[label]
    simulated = s["steps"] * s["dt"]
    print(f"{label:13s} compiled loop: wall {s['wall_time_s']:.3f} s for {simulated:.3f} s simulated "
          f"(real-time factor {simulated / s['wall_time_s']:.2f}); Python loop, gradient-newton: "
          f"{slow['wall_time_s']:.3f} s; RMS(q^O - q) {np.array(s['rms_error_optimized'])}")
    np.testing.assert_allclose(s["rms_error_optimized"], slow["rms_error_optimized"], rtol=1e-2)
    assert s["failed_solves"] == 0

# %% [markdown]
# ## Saving
#
# `result.save(folder)` writes the logs (netCDF), the configuration, the figures and a Markdown +
# self-contained HTML report (the summaries side by side, the RHC solve-time distribution, the error
# metrics, every option of the controller and the closed-loop figures); `workbench report FOLDER`
# re-renders it from disk, and `workbench simulate furuta-adaptive-rhc --compare-adaptive --out FOLDER`
# makes the same folder from the command line. (Rendering a closed-loop report draws its figures from
# the logs, which takes longer than these short runs, so this notebook leaves it to the reader.)
