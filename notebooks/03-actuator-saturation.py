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
# # 03 — Actuator saturation and the anti-windup scheme
#
# Thesis §3.5: an RFPT-adapted PID controller (Λ = 2.5, K_c = 2e3, B_c = −1, A_c = 0.125/K_c) drives the
# modified van der Pol oscillator with quadratic drag (3.38) while it only knows the approximate model
# (3.39). The actuator saturates at Q_max = 300 N. With a **big** nominal amplitude the integral of the
# PID block winds up while the force is saturated; the thesis reports that the §3.5 scheme (integral clamp
# e_int,max = 0.05, deformed-value limit q̈_max = 1e3, and a weight λ interpolating the integral feedback)
# prevents that, and that with a **small** amplitude the scheme leaves the tracking unaffected.
#
# Step 3 of the scheme limits the deformed value q̈̄^Def = q̈_max σ(q̈^Def/q̈_max) and uses it "as the input
# of the approximate dynamic model": the iteration itself keeps its own q̈^Def (``deformed_state="free"``,
# the default). The text does not bound that state; ``deformed_state="clip"`` is the reading that clips it to
# ±q̈_max while it exceeds it. The cells below measure both claims on this implementation and assert what
# they measure (the quick size simulates 3 s, the full size 10 s). The first claim holds on what step 3
# limits; the second does **not** hold here, and the notebook asserts the difference, so that a change of it
# is noticed.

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
STEPS = 3000 if QUICK else 10000
print(f"size {SIZE}: {STEPS} steps of 1 ms")

# %% [markdown]
# Six runs of the experiment `vdp-saturation`, each one `workbench.run_experiment` call with typed
# options (`wb.experiment_options("vdp-saturation")` lists them all):

# %%
CASES = {
    "big, no limit": dict(amplitude="big", limit=False),
    "big, Q_max, no anti-windup": dict(amplitude="big", antiwindup=False),
    "big, Q_max, anti-windup": dict(amplitude="big"),
    "big, Q_max, anti-windup, clip": dict(amplitude="big", deformed_state="clip"),
    "small, Q_max, no anti-windup": dict(amplitude="small", antiwindup=False),
    "small, Q_max, anti-windup": dict(amplitude="small"),
}
runs = {name: wb.run_experiment("vdp-saturation", steps=STEPS, progress=False,
                                figures=name == "big, Q_max, anti-windup", **options)
        for name, options in CASES.items()}
rms = {name: r.summary["rms_error_nominal"][0] for name, r in runs.items()}
peak = {name: float(np.abs(r.log["error_integral"]).max()) for name, r in runs.items()}
state = {name: float(np.abs(r.log["qdd_deformed"]).max()) for name, r in runs.items()}        # the iteration's q̈^Def
model_input = {name: float(np.abs(r.log["qdd_model_input"]).max()) for name, r in runs.items()}   # what the model gets
force = {name: r.summary["max_abs_force"][0] for name, r in runs.items()}
for name in runs:
    print(f"{name:30s} RMS(q^N - q) = {rms[name]:.3e} m   max|F| = {force[name]:7.1f} N   max|e_int| = {peak[name]:.3g}"
          f"   max|q̈^Def| = {state[name]:7.1f}   max model input = {model_input[name]:7.1f}")
opts = runs["big, Q_max, anti-windup"].options
assert all(r.summary["finite"] for r in runs.values())
assert all(force[n] <= opts.Q_max + 1e-9 for n in runs if n != "big, no limit"), "the drive never exceeds Q_max"
assert force["big, no limit"] > opts.Q_max, "without the limit the big amplitude needs more than Q_max"

# %%
fig = Figure(figsize=(9, 7.5))
axes = fig.subplots(3, 1, sharex=True)
for name in ("big, no limit", "big, Q_max, no anti-windup", "big, Q_max, anti-windup"):
    log = runs[name].log
    axes[0].plot(log.time, log["q_nominal"][:, 0] - log["q"][:, 0], lw=0.8, label=name)
    axes[1].plot(log.time, log["force_applied"][:, 0], lw=0.8, label=name)
    axes[2].plot(log.time, log["error_integral"][:, 0], lw=0.8, label=name)
axes[0].set_ylabel("$q^N - q$ [m]")
axes[1].set_ylabel("force exerted [N]")
axes[2].set_ylabel("$e_{Int}$ [m·s]")
for sign in (1, -1):
    axes[1].axhline(sign * opts.Q_max, color="k", lw=0.5, ls=":")
axes[0].legend(fontsize=7)
axes[-1].set_xlabel("t [s]")
axes[0].set_title("Big amplitude")
display(fig)

# %% [markdown]
# ### Claim 1 (holds on what step 3 limits): at the big amplitude the integral winds up without the scheme
#
# Without the scheme the integral of the tracking error grows far beyond the clamp while the force sits
# at Q_max, and the deformed acceleration runs far beyond q̈_max; with it the integral stays at the clamp
# e_int,max and the approximate model's input below q̈_max (the sigmoid of step 3). The iteration's own q̈^Def
# is not bounded by step 3 as printed: it runs up to ≈ 2.4 q̈_max; the clip reading holds it at q̈_max. The
# tracking error is big in every case ("the controller's drive does not have the necessary capacity"). The
# run's own figure of the integral weight λ:

# %%
display(runs["big, Q_max, anti-windup"].figures["adaptive_integral_weight"])
print(f"big amplitude: the integral peaks at {peak['big, Q_max, no anti-windup']:.3g} m·s without the scheme, "
      f"{peak['big, Q_max, anti-windup']:.3g} with it (clamp {opts.e_int_max:g})")
print(f"big amplitude: q̈^Def peaks at {state['big, Q_max, no anti-windup']:.0f} without the scheme; with it the model "
      f"input at {model_input['big, Q_max, anti-windup']:.0f}, the iteration at {state['big, Q_max, anti-windup']:.0f} "
      f"(clip reading: {state['big, Q_max, anti-windup, clip']:.0f}); q̈_max = {opts.qdd_max:g}")
print(f"big amplitude: RMS error {rms['big, Q_max, no anti-windup']:.3g} m without, {rms['big, Q_max, anti-windup']:.3g} m "
      f"with the scheme, {rms['big, no limit']:.3g} m without any force limit")
assert peak["big, Q_max, no anti-windup"] > 5 * opts.e_int_max, "windup without the scheme"
assert state["big, Q_max, no anti-windup"] > opts.qdd_max, "the deformation beyond q̈_max without the scheme"
assert peak["big, Q_max, anti-windup"] <= opts.e_int_max * (1 + 1e-9), "the clamp holds the integral"
assert model_input["big, Q_max, anti-windup"] < opts.qdd_max, "step 3 bounds the model's input"
assert state["big, Q_max, anti-windup, clip"] <= opts.qdd_max * (1 + 1e-9), "the clip reading bounds the iteration"
assert rms["big, no limit"] < rms["big, Q_max, anti-windup"] < rms["big, Q_max, no anti-windup"]
assert force["big, Q_max, anti-windup"] < opts.Q_max, "with the scheme the drive stays below Q_max"

# %% [markdown]
# ### Claim 2 (measured differently): at the small amplitude the scheme is *not* neutral here
#
# The thesis reports that with the small amplitude the anti-windup scheme leaves the tracking
# unaffected. On this implementation the force never reaches Q_max at the small amplitude and the integral
# stays far below its clamp with and without the scheme, yet the RMS tracking error is ≈ 1.5× larger with
# it: steps 4 and 5 act at every force level — σ(x) = x/(1 + |x|) makes Q_lim = Q/(1 + |Q|/Q_max), ≈ 30 % less
# force at 114 N, and λ falls to ≈ 0.7. (Measured: with step 4 as a hard clip at Q_max instead, the ratio is
# ≈ 1.05.) The notebook asserts what it measures: a ratio above 1.25.

# %%
fig = Figure(figsize=(9, 3))
ax = fig.subplots()
for name in ("small, Q_max, no anti-windup", "small, Q_max, anti-windup"):
    log = runs[name].log
    ax.plot(log.time, log["q_nominal"][:, 0] - log["q"][:, 0], lw=0.8, label=name)
ax.set_ylabel("$q^N - q$ [m]")
ax.set_xlabel("t [s]")
ax.legend(fontsize=7)
ax.set_title("Small amplitude")
display(fig)

ratio = rms["small, Q_max, anti-windup"] / rms["small, Q_max, no anti-windup"]
print(f"small amplitude: max|F| {force['small, Q_max, no anti-windup']:.0f} N < Q_max without the scheme; "
      f"the integral peaks at {peak['small, Q_max, no anti-windup']:.3g} without, {peak['small, Q_max, anti-windup']:.3g} "
      f"with it; RMS error with / without the scheme = {ratio:.2f} "
      f"({'unaffected' if 0.8 < ratio < 1.25 else 'NOT unaffected, unlike the thesis reports'})")
assert force["small, Q_max, no anti-windup"] < opts.Q_max, "the small amplitude never saturates the drive"
assert max(peak["small, Q_max, no anti-windup"], peak["small, Q_max, anti-windup"]) < opts.e_int_max
assert ratio > 1.25, f"measured here: the scheme worsens the small-amplitude tracking ({ratio:.2f}×)"

# %% [markdown]
# With LuGre friction in the plant (Table 3.8, A_c = 5/K_c) the same comparison runs with `lugre=True`;
# `workbench simulate vdp-saturation --help` lists every option, and `result.save(folder)` writes any
# of these runs with all its figures and a report.
