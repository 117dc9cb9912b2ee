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
# # 01 — The three formulations head to head
#
# Thesis chapters 2 and 3 compare ways of posing the same optimisation:
#
# * **constrained** — the dynamics as equality constraints $g_i = 0$ (multiple shooting);
# * **single-constraint** — one aggregated constraint $G = \sum |g_i|^\beta = 0$, solved by
#   Newton–Raphson to the surface and a reduced gradient (Gram–Schmidt, §2.1);
# * **embedded** — no constraints: the Euler roll-out lives inside the cost (§3.3).
#
# Each is solved by the solvers that apply to it (IPOPT, SQP with OSQP QPs, the reduced gradient,
# gradient descent → Newton, the thesis' plain gradient descent). We run them on the static **toy
# problem** (2.4) and on the **Furuta pendulum** RHC (3.28)/(3.29), then read the timings and a
# sweep over the horizon. Every claim printed is asserted.

# %%
import os

SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")  # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import tempfile
from pathlib import Path

import numpy as np
from IPython.display import display
from matplotlib.figure import Figure
from matplotlib_inline.backend_inline import set_matplotlib_formats

import workbench as wb

set_matplotlib_formats("png")  # display(fig) shows a pyplot-free Figure, whatever the backend
OUT = Path(tempfile.mkdtemp(prefix="workbench-notebook-"))  # the report folders of this session
print(f"size {SIZE}; results in {OUT}")

# %% [markdown]
# ## The toy problem (2.4), Table 2.1
#
# $\min f(x) = A_1(x_{1n}-x_1)^2 + A_2(x_{2n}-x_2)^4 + A_3(x_{3n}-x_3)^6$ on the intersection of two
# spheres. A static problem: "embedded" does not apply, and its `applies_to` says why. The thesis
# reports that every method reaches the same local optimum ($f \approx 50$ at the end).
#
# The thesis' known trap: with $G = \sum g^2$ the gradient $\nabla G$ vanishes on the constraint
# surface, so that method only reaches the tolerance, not exact feasibility — the violation column
# shows what each method actually reached.

# %%
toy = wb.compare("toy", steps=5 if QUICK else 50, jit=False, progress=False)  # steps: repeated solves
print(toy.text())
t = {r.method: r for r in toy.rows}  # one MethodRow per method
costs = np.array([r.cost_median for r in toy.rows])
assert all(r.success_rate == 1.0 for r in toy.rows), "every method converges on the toy problem"
assert np.ptp(costs) < 1e-5 * costs.min() and 45 < costs.min() < 55, f"one optimum f ≈ 50: {costs}"
applies, why = wb.FORMULATIONS.get("embedded").applies_to(wb.load_problem("toy").scenario().build())
assert not applies, "embedded does not apply to a static problem"
squared = t["single-constraint(β=2)/reduced-gradient"].max_violation
exact = max(t["constrained/ipopt"].max_violation, t["constrained/sqp-osqp"].max_violation)
assert exact < 1e-11 < squared <= toy.summary["feasibility_tol"], (exact, squared)
print(f"\nf* = {costs.min():.6g} for every method; G = Σg² stops at a violation of {squared:.1e} "
      f"(within the tolerance), IPOPT and SQP reach {exact:.1e}\nembedded: {why}")

# %% [markdown]
# ## Furuta pendulum, §3.3.1: every formulation × solver
#
# The heavy model (×2, Table 3.2) is optimised over $H_L = 6$ points of $\Delta t = 1$ ms with the
# cost (3.29). The steps are replayed: the instances are generated once (constrained/IPOPT in
# hypothetical-model mode) and every method solves exactly these.

# %%
STEPS = 5 if QUICK else 50
comp = wb.compare("furuta", "default", steps=STEPS, jit=False, progress=False)
print(comp.text())

# %% [markdown]
# The Newton-type methods — IPOPT and SQP on either formulation (and FATROP and SQP with HPIPM on the
# constrained one), gradient → Newton, its compiled cycle and the Riccati-structured Newton step on the
# embedded one — reach the same optimum at every step, to a cost gap far below the
# solvers' tolerances, and IPOPT and the Newton methods report convergence at every step. (CasADi's
# SQP can stop with `Search_Direction_Becomes_Too_Small` when its warm start is already optimal; the
# workbench counts only a converged status as success, so such a step shows as failed although its
# cost gap is zero — the penalised scenario and the sweep below show it.) The first-order methods (the
# reduced gradients, the thesis' plain gradient descent) stop at their iteration budgets and are
# reported as failures, with the gap they reached. Peers — other libraries solving the same OCP their
# own way, such as do-mpc's orthogonal collocation where it is installed — discretise differently, so
# their cost differs slightly; they are shown, not held to the gap.

# %%
rows = {r.method: r for r in comp.rows}
NEWTON = ["constrained/ipopt", "constrained/sqp-osqp", "embedded/ipopt", "embedded/sqp-osqp",
          "embedded/gradient-newton", "embedded/newton-compiled"]
NEWTON += [n for n in ("constrained/fatrop", "constrained/sqp-hpipm", "embedded/riccati-newton") if n in rows]
CONVERGED = ["constrained/ipopt", "embedded/ipopt", "embedded/gradient-newton", "embedded/newton-compiled"]
FIRST_ORDER = ["constrained/reduced-gradient (sequential)", "single-constraint/reduced-gradient",
               "embedded/gradient-descent"]
PEERS = [n for n in rows if n not in NEWTON + FIRST_ORDER]  # e.g. do-mpc, where installed
for name in CONVERGED:
    assert rows[name].success_rate == 1.0, f"{name} failed at some step"
for name in NEWTON:
    assert abs(rows[name].cost_gap_max) < 1e-8, f"{name}: cost gap {rows[name].cost_gap_max:.1e}"
verdict = comp.summary["verdict"]
assert verdict["fastest"] in NEWTON and set(FIRST_ORDER) <= set(verdict["failed"])
assert all(rows[n].success_rate < 1.0 for n in FIRST_ORDER), "the first-order methods stop at their budgets"
print(f"peers: {', '.join(PEERS) or 'none installed'}")
print(f"{len(NEWTON)} Newton-type methods agree within {max(abs(rows[n].cost_gap_max) for n in NEWTON):.1e}; "
      f"not converged: {', '.join(verdict['failed'])}")

# %% [markdown]
# ## The timings
#
# `comp.records` holds every solve: the end-to-end time of each call (`wall_time_s`) beside the
# time the solver reports for itself (`solver_time_s`, where it reports one). Each point below is one
# method: median solve time per RHC step against its worst cost gap; methods that did not converge at
# every step are drawn hollow.

# %%
records = comp.records
timing = records.groupby("method")[["wall_time_s", "solver_time_s"]].median() * 1e6
timing["p95 wall [µs]"] = records.groupby("method")["wall_time_s"].quantile(0.95) * 1e6
display(timing.rename(columns={"wall_time_s": "median wall [µs]", "solver_time_s": "median solver [µs]"}).round(1))

fig = Figure(figsize=(7, 4))
ax = fig.subplots()
for i, r in enumerate(comp.rows):
    gap = max(abs(r.cost_gap_max), 1e-18) if np.isfinite(r.cost_gap_max) else 1.0
    converged = r.success_rate == 1.0
    ax.scatter(r.solve_time_median_s * 1e6, gap, s=60, color=f"C{i}", facecolors=f"C{i}" if converged else "none")
    ax.annotate(r.method, (r.solve_time_median_s * 1e6, gap), fontsize=7, xytext=(4, 2),
                textcoords="offset points")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("median solve time per step [µs]")
ax.set_ylabel("max cost gap (floored at 1e-18)")
ax.set_title(f"Furuta / default: {STEPS} replayed steps")
display(fig)

# %% [markdown]
# `comp.save(folder)` writes the records, the configuration (solver options, tolerances, machine and
# library versions) and a report — Markdown plus one self-contained HTML file with the figures
# embedded; `workbench report FOLDER` re-renders it from disk.

# %%
folder = comp.save(OUT / "furuta")
html = folder / "report.html"
assert html.is_file() and html.stat().st_size > 10_000
print(f"self-contained HTML: {html} ({html.stat().st_size // 1024} kB)")

# %% [markdown]
# ### With the force penalty $C_F = 1000$
#
# The penalised scenario makes the problem harder for the first-order methods. A subset of methods
# keeps this cell short; the claim checked is that gradient → Newton reaches IPOPT's optimum.

# %%
pen = wb.compare("furuta", "penalized", steps=STEPS, jit=False, progress=False,
                 methods=["constrained/ipopt", "constrained/sqp-osqp", "embedded/ipopt", "embedded/gradient-newton",
                          "embedded/gradient-descent"])
print(pen.text())
by = {r.method: r for r in pen.rows}
assert by["embedded/gradient-newton"].success_rate == 1.0
assert by["embedded/gradient-newton"].cost_gap_max < 1e-6, "Newton reaches IPOPT's optimum"

# %% [markdown]
# ## How the picture changes with the horizon
#
# A sweep (the runs `workbench sweep sweeps/furuta-horizon.toml` does on a Dask cluster; serial
# here). Every run is a file on disk — rerunning skips what finished — and `load_sweep` gives one
# table, with the cost gaps recomputed across the methods of each grid point. The claims checked: every
# method reaches the same optimum at every horizon, and IPOPT converges at every one. The success rates
# of the others are shown, not asserted: SQP misses steps at HL = 4 (the stop described above), and in
# the full size gradient → Newton does not pass its own convergence test at every step at HL ≥ 12 although its
# cost equals IPOPT's.

# %%
HORIZONS = [4, 8] if QUICK else [4, 6, 8, 12, 16]
SWEEP_METHODS = ["constrained/ipopt", "constrained/sqp-osqp", "embedded/ipopt", "embedded/gradient-newton"]
spec = {"sweep": {"name": "furuta-horizon-notebook", "jit": False},
        "grid": {"problem": ["furuta"], "method": SWEEP_METHODS, "horizon": HORIZONS, "steps": [3 if QUICK else 50]}}
outcome = wb.run_sweep(spec, out=OUT / "sweep", serial=True, progress=False)
assert outcome.errors == 0, f"{outcome.errors} runs failed"
table = wb.load_sweep(outcome.folder)
pivot = table.pivot(index="horizon", columns="method", values="solve_time_median_s") * 1e6
display(pivot.round(1))
assert len(table) == len(HORIZONS) * len(SWEEP_METHODS)
ipopt = table[table["method"].str.endswith("/ipopt")]
assert (ipopt["success_rate"] == 1.0).all(), "IPOPT converges at every horizon"
assert (table["cost_gap_max"].abs() < 1e-8).all(), "every method reaches the same optimum at every horizon"
display(table.pivot(index="horizon", columns="method", values="success_rate"))

# %%
fig = Figure(figsize=(7, 4))
ax = fig.subplots()
pivot.plot(ax=ax, marker="o", logy=True)
ax.set_ylabel("median solve time [µs]")
ax.set_xlabel("horizon HL")
display(fig)

# %% [markdown]
# ## Long horizons: where each formulation wins
#
# The thesis' horizon is short (HL = 6). At 25–200 steps the structure-exploiting solvers are the
# real competition: **fatrop** (an interior point with a Riccati-structured KKT solve) on the
# constrained formulation, and on the embedded one **riccati-newton**, the exact Newton step of
# single shooting by a backward Riccati recursion over per-stage functions (its time linear in HL,
# its build not growing with HL). The full size compiles every method (as `workbench compare` does);
# the quick size runs them in CasADi's virtual machine, where riccati-newton's many small per-stage
# calls are interpreted and its lead over fatrop shrinks with HL (≈ 4× at HL = 6, about even at 25 here),
# so the quick table understates it.
# `benchmarks/horizon_scaling.py` measures the whole picture up to HL = 200 (the README's table:
# compiled riccati-newton 7–10× faster than fatrop from HL = 25 to 200, fatrop 2–3× IPOPT).
# Asserted: every method reaches the same optimum at every horizon; times are shown, not asserted.

# %%
LONG = [6, 25] if QUICK else [6, 25, 50, 100]
LONG_METHODS = ["constrained/ipopt", "constrained/fatrop", "embedded/riccati-newton"]
long_spec = {"sweep": {"name": "furuta-long-horizons", "jit": not QUICK},
             "grid": {"problem": ["furuta"], "method": LONG_METHODS, "horizon": LONG, "steps": [3 if QUICK else 20]}}
long_runs = wb.run_sweep(long_spec, out=OUT / "long", serial=True, progress=False)
assert long_runs.errors == 0, f"{long_runs.errors} runs failed"
long_table = wb.load_sweep(long_runs.folder)
assert len(long_table) == len(LONG) * len(LONG_METHODS)
assert (long_table["cost_gap_max"].abs() < 1e-6).all(), "every method reaches the same optimum at every horizon"
long_pivot = long_table.pivot(index="horizon", columns="method", values="solve_time_median_s") * 1e6
display(long_pivot.round(1))
ratio = long_pivot["constrained/fatrop"] / long_pivot["embedded/riccati-newton"]
print("fatrop / riccati-newton per solve:", ", ".join(f"HL {h}: {r:.1f}×" for h, r in ratio.items()))

# %%
fig = Figure(figsize=(7, 4))
ax = fig.subplots()
long_pivot.plot(ax=ax, marker="o", logx=True, logy=True)
ax.set_ylabel("median solve time [µs]")
ax.set_xlabel("horizon HL")
ax.set_title("compiled" if not QUICK else "CasADi virtual machine (quick size)")
display(fig)

# %% [markdown]
# **Reading the numbers.** They are measured on *this* machine, in one process, in the virtual machine
# of CasADi (JIT off for every method, so none is compiled against another interpreted). `workbench compare
# furuta` turns JIT on for every method where a C compiler exists. The thesis reports its own timings in
# Julia; compare ratios between methods, not absolute microseconds across machines — which is why no
# timing is asserted here, only convergence and agreement.
