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
# # 06 — Inverse kinematics of a redundant 7-DOF arm
#
# Thesis §2.2 and §3.4: a 7-DOF arm (joints r, r, r, s, r, r, r; eqs. 2.6–2.11) follows a Cartesian
# pose trajectory; with one degree of redundancy the joint rates are chosen by optimisation. Three
# methods, head to head on the same chain, start and per-step update:
#
# * **pseudoinverse** — the Moore–Penrose baseline, $\dot\xi = J^+\dot x$;
# * **reduced-gradient** — the single-constraint reduced gradient of §2.2 minimising the cost 2.2.2
#   (joint-limit factors) subject to $J(\xi)\dot\xi = \dot x$;
# * **receding-horizon** — the RHC IK of §3.4 (HL = 3, adaptive gradient descent).
#
# `workbench.compare("arm7-ik", …)` runs them (the problem brings its own head-to-head, since these are
# not formulation × solver pairs) and returns the summary, the per-method diagnostics, the comparison
# table and the figure in memory.

# %%
import os

SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")  # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import tempfile
from pathlib import Path

import numpy as np
from IPython.display import Markdown, display
from matplotlib_inline.backend_inline import set_matplotlib_formats

import workbench as wb

set_matplotlib_formats("png")  # display(fig) shows a pyplot-free Figure, whatever the backend
OUT = Path(tempfile.mkdtemp(prefix="workbench-notebook-"))  # the report folders of this session
print(f"size {SIZE}; results in {OUT}")

# %% [markdown]
# ## The simple trajectory
#
# The thesis reports a small Cartesian position error, −0.45…+0.01 mm, for the reduced gradient. Asserted:
# every method stays inside ±0.45 mm, and the reduced gradient — an iterative optimisation per step —
# costs more than ten times the pseudoinverse's single linear solve (measured: a few hundred times).

# %%
simple = wb.compare("arm7-ik", scenario="simple", steps=40 if QUICK else None, jit=False, progress=False)
display(Markdown(simple.artifacts["compare.md"]))
display(simple.figures["compare-arm7-ik-simple"])
methods = simple.summary["methods"]
for name, s in methods.items():
    lo, hi = s["position_error_range_m"]
    assert -0.45e-3 < lo <= hi < 0.45e-3, f"{name}: position error {lo * 1e3:.4f} … {hi * 1e3:.4f} mm"
ratio = simple.summary["solve_time_ratio_to_pseudoinverse"]["reduced-gradient"]
assert ratio > 10, f"the reduced gradient costs more than the pseudoinverse (× {ratio:.1f})"
status = simple.artifacts["diagnostics.json"]
print({name: d["status_counts"] for name, d in status.items()})
assert status["pseudoinverse"]["status_counts"] == {"ok": simple.summary["steps"]}

# %% [markdown]
# ## The complex trajectory
#
# $10\cdot\text{Ampl}\cdot\sin\Omega t$ drives the arm near singular configurations, where the thesis
# reports jumps of the joint rates (at steps 173 and 665, joints 2 and 6). The table's *jumps* column
# counts them per method, with a stated criterion of our own (a rate change ten times the run's typical
# one; the thesis names no criterion). **Measured differently:** on this implementation neither method
# shows a jump — over the quick size's 200 steps (past step 173) nor the full 1000 — and that is what is
# asserted. As in §2.2, the reduced gradient is compared with the Moore–Penrose baseline here.

# %%
complex_ = wb.compare("arm7-ik", scenario="complex", methods=["pseudoinverse", "reduced-gradient"],
                      steps=200 if QUICK else None, jit=False, progress=False)
display(Markdown(complex_.artifacts["compare.md"]))
display(complex_.figures["compare-arm7-ik-complex"])
jumps = {name: s["jumps"] for name, s in complex_.summary["methods"].items()}
print("jumps:", jumps)
assert complex_.summary["steps"] > 173
assert all(not j for j in jumps.values()), "measured here: no jumps of the joint rates"
assert all(np.isfinite(s["max_joint_rate"]) for s in complex_.summary["methods"].values())

# %% [markdown]
# The receding-horizon IK is §3.4's method for motions sampled at Δt = 1 ms; its gradient steps
# (α2 ≤ 1e-4, tuned for that Δt) overshoot at this trajectory's Δt = 50 ms, where the cost is ≈ 2500×
# stiffer, so a step is taken only where the cost does not rise (halved until it does). It then
# tracks, though its 300 descent iterations per step do not certify the optimum (status `max_iter`).
# The RHC IK's own motions (fast, slow, stopping) run with
# `workbench.run_experiment("arm-ik-rhc", motion="fast")`.

# %%
rhc = wb.compare("arm7-ik", scenario="complex", methods=["receding-horizon"], steps=10, jit=False, progress=False)
row = rhc.summary["methods"]["receding-horizon"]
print("receding-horizon at Δt = 50 ms:", rhc.lines[-1].splitlines()[-1])
assert row["steps"] == 10 and np.isfinite(row["max_joint_rate"]) and row["max_joint_rate"] < 1.0
assert max(abs(e) for e in row["position_error_range_m"]) < 1e-4, "it tracks the complex trajectory to < 0.1 mm"

# %% [markdown]
# `result.save(folder)` writes the logs, the diagnostics (condition of the Jacobian, manipulability,
# status counts), the options and the figure, with a report (`workbench report FOLDER` re-renders it):

# %%
folder = simple.save(OUT / "simple")
assert (folder / "report.html").is_file()
print(folder / "report.html")
