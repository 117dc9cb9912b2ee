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
# # 00 — Define your own problem
#
# This is the tutorial a new user reads first. We write a **new model from scratch** — a two-link
# planar arm with link inertias, not one of the built-in problems — through the problem-definition
# API, turn it into a receding-horizon problem, and compare the three formulations (constrained,
# single-constraint, embedded) with several solvers **head to head**, exactly as `workbench compare`
# does for the built-in problems. Section 5 states a general optimal-control problem on the same
# arm — an initial state instead of a reference, a cost on states and controls jointly, control
# rates, a terminal constraint, scaling — and checks a method's returned trajectory against it.
#
# The workbench's one idea: the model is written **once**, as inverse dynamics
# $u = H(q)\,\ddot q + h(q, \dot q)$ (the form robot models come in); the mass matrix
# $H = \partial u/\partial \ddot q$, the bias $h = u(\ddot q = 0)$ and the forward dynamics
# $\ddot q = H^{-1}(u - h)$ are derived by CasADi's automatic differentiation.
#
# Every claim this notebook prints is also asserted, so running it is a test. The size parameter
# (`WORKBENCH_NOTEBOOK_SIZE=quick|full`) only changes how many receding-horizon steps are replayed.

# %%
import os

SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")  # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import tempfile
from pathlib import Path

import casadi as ca
import numpy as np
import pandas as pd
from IPython.display import display
from matplotlib.figure import Figure
from matplotlib_inline.backend_inline import set_matplotlib_formats

import workbench as wb
from workbench import HorizonProblem, Method, Model, ProblemDefinition, Scenario, build_nlp, costs, solve

set_matplotlib_formats("png")  # display(fig) shows a pyplot-free Figure, whatever the backend
OUT = Path(tempfile.mkdtemp(prefix="workbench-notebook-"))  # the report folders of this session
print(f"size {SIZE}; results in {OUT}")

# %% [markdown]
# ## 1. The model: inverse dynamics, parameters with units, variants
#
# Two links of length $L_1, L_2$, masses $m_1, m_2$ at the link centres, link inertias
# $J_i = m_i L_i^2/12$, viscous joint damping $b_1, b_2$, gravity $g$ acting in the arm's plane.
# The Lagrangian gives the familiar
#
# $$H = \begin{bmatrix} a + 2c\cos q_2 & d + c\cos q_2 \\ d + c\cos q_2 & d \end{bmatrix},\quad
# h = \begin{bmatrix} -c\sin q_2\,(2\dot q_1 \dot q_2 + \dot q_2^2) + b_1 \dot q_1 + G_1 \\
# c \sin q_2\, \dot q_1^2 + b_2 \dot q_2 + G_2 \end{bmatrix}$$
#
# We only have to write $u(q, \dot q, \ddot q)$.

# %%
PARAMETERS = {
    "m1": (1.0, "mass of link 1 [kg]"), "m2": (0.6, "mass of link 2 [kg]"),
    "L1": (0.5, "length of link 1 [m]"), "L2": (0.4, "length of link 2 [m]"),
    "b1": (0.05, "viscous damping of joint 1 [N·m·s]"), "b2": (0.03, "viscous damping of joint 2 [N·m·s]"),
    "g": (9.81, "gravitational acceleration [m·s⁻²]"),
}


def two_link(q, qd, qdd, p):
    """u = H(q) q̈ + h(q, q̇) of a planar two-link arm (links as uniform rods)."""
    m1, m2, L1, L2 = p["m1"], p["m2"], p["L1"], p["L2"]
    a = m1 * L1**2 / 3 + m2 * L1**2 + m2 * L2**2 / 3  # J1 + m1 (L1/2)² + m2 L1² + J2 + m2 (L2/2)²
    c = m2 * L1 * L2 / 2
    d = m2 * L2**2 / 3
    c2, s2 = ca.cos(q[1]), ca.sin(q[1])
    G1 = (m1 / 2 + m2) * p["g"] * L1 * ca.cos(q[0]) + m2 * p["g"] * L2 / 2 * ca.cos(q[0] + q[1])
    G2 = m2 * p["g"] * L2 / 2 * ca.cos(q[0] + q[1])
    u1 = (a + 2 * c * c2) * qdd[0] + (d + c * c2) * qdd[1] - c * s2 * (2 * qd[0] * qd[1] + qd[1]**2) + p["b1"] * qd[0] + G1
    u2 = (d + c * c2) * qdd[0] + d * qdd[1] + c * s2 * qd[0]**2 + p["b2"] * qd[1] + G2
    return [u1, u2]


arm = Model.from_inverse_dynamics("two-link", ["q1", "q2"], PARAMETERS, two_link, controls=["F1", "F2"])
arm.scaled_variant("heavy", 2.0, ["m1", "m2", "b1", "b2"])  # as the thesis' Table 3.2 does for Furuta
print(arm.describe())

# %% [markdown]
# AD gives us the mass matrix. Two checks that must hold for any mechanical model: $H$ is symmetric
# positive definite, and forward and inverse dynamics invert each other. We also compare $H$ with the
# closed form above, written out by hand.

# %%
p = arm.parameter_values("exact")
q, qd = np.array([0.3, -0.7]), np.array([0.5, 1.0])
H = np.array(arm.mass_matrix(q, qd, p))
u = np.array([1.0, -0.5])
qdd = np.array(arm.forward_dynamics(q, qd, u, p)).ravel()
round_trip = np.abs(np.array(arm.inverse_dynamics(q, qd, qdd, p)).ravel() - u).max()
m1, m2, L1, L2 = (PARAMETERS[k][0] for k in ("m1", "m2", "L1", "L2"))
a, c, d = m1 * L1**2 / 3 + m2 * L1**2 + m2 * L2**2 / 3, m2 * L1 * L2 / 2, m2 * L2**2 / 3
H_hand = np.array([[a + 2 * c * np.cos(q[1]), d + c * np.cos(q[1])], [d + c * np.cos(q[1]), d]])
print("H =\n", H.round(5))
print("eigenvalues:", np.linalg.eigvalsh(H).round(5), f"  |H - H_hand| = {np.abs(H - H_hand).max():.1e}")
print(f"u → q̈ → u round trip error: {round_trip:.1e}")

assert np.allclose(H, H.T, atol=1e-14) and np.all(np.linalg.eigvalsh(H) > 0), "H(q) must be symmetric positive definite"
assert np.abs(H - H_hand).max() < 1e-12, "AD's mass matrix differs from the closed form"
assert round_trip < 1e-10, f"forward and inverse dynamics do not invert each other ({round_trip:.1e})"

# %% [markdown]
# ## 2. One receding-horizon problem
#
# The horizon problem of eq. (3.27): $H_L$ grid points of $\Delta t$, explicit-Euler roll-out, a
# quadratic tracking cost $|(q^N - q)/\Delta q|^2$ plus a small force penalty. The optimiser uses the
# **heavy** variant; the initial state, the reference window and the model parameters are NLP
# *parameters*, so one built NLP serves every step.
#
# Why not the thesis' cost (3.29) — quadratic inside $|q^N - q| \le \Delta q$, power $P_q$ outside?
# For $P_q \ne 2$ its slope jumps at $|q^N - q| = \Delta q$ (from $2$ to $P_q$ in units of
# $C_q/\Delta q$), and a minimiser can sit exactly on that kink, where a Newton-type method cannot
# reach its tolerance. Measured on this arm with $P_q = 3$ over the full size's 60 steps: IPOPT and
# gradient → Newton both hit their iteration limits at the same 11 steps. `costs` has (3.29) as
# `quadratic_inside_power_outside`; notebook 01 runs it on Furuta.
#
# The same instance solved in two formulations — the dynamics embedded in the cost, or as equality
# constraints — must give the same optimum: a first, independent check.

# %%
def reference(t):
    """q^N(t) [rad]: a slow figure for both joints."""
    return [0.4 * np.sin(1.5 * t), -0.8 + 0.3 * np.sin(2.5 * t)]


def build(horizon=6, dt=1e-3, penalty=1e-2):
    return HorizonProblem(
        arm, horizon, dt,
        state_cost=lambda q, q_ref: costs.quadratic(q_ref - q, 1e-3),
        control_cost=lambda u: costs.quadratic(u, 1.0, penalty),
        variant="heavy", reference=reference, name="two-link")


problem = build()
p0 = problem.pack(problem.start_state(), problem.reference_window(None, 0.0))
res = solve(build_nlp(problem, "embedded"), "ipopt", p=p0)
check = solve(build_nlp(problem, "constrained"), "ipopt", p=p0)
print(f"embedded:    {res.status}, cost {res.cost:.10g}, {res.iterations} iterations, {res.wall_time * 1e3:.2f} ms")
print(f"constrained: {check.status}, cost {check.cost:.10g}, max violation {check.max_violation:.1e}")
print("optimised q over the horizon:\n", res.q.round(6))

assert res.success and check.success, "IPOPT must converge on this small problem"
assert abs(res.cost - check.cost) <= 1e-8 * max(abs(check.cost), 1.0), "the two formulations disagree"

# %% [markdown]
# ## 3. A problem definition — and the head-to-head comparison
#
# A `ProblemDefinition` names scenarios (how to build the problem) and the methods
# (formulation × solver) to compare. Saved as a file in `problems/` (or anywhere, passed by path),
# it is what `workbench compare` runs; here we hand the object to `workbench.compare` directly.
# Fairness: every method solves the *same* sequence of RHC instances (generated once by the
# scenario's reference method), warm-starts from its *own* previous solution, and is timed
# without its build time. `jit=False` runs every method in CasADi's virtual machine, so none is
# compiled against another interpreted.

# %%
STEPS = 8 if QUICK else 60
REDUCED_GRADIENT = Method("single-constraint", "reduced-gradient",
                          solver_options={"a1": 0.5, "eps": 1e-10, "a2": 1e-6, "adaptive_step": True,
                                          "a2_min": 1e-12, "a2_max": 1e-3, "gtol": 1e-6, "max_iter": 300})
definition = ProblemDefinition(
    name="two-link",
    description="planar two-link arm, heavy model ×2, quadratic tracking, HL = 6, dt = 1e-3 s",
    scenarios={"default": Scenario("default", "figure tracking with a small force penalty", build, steps=STEPS),
               "long": Scenario("long", "HL = 12", lambda: build(horizon=12), steps=STEPS)},
    methods=[Method("constrained", "ipopt"), Method("constrained", "sqp-osqp"), REDUCED_GRADIENT,
             Method("embedded", "ipopt"), Method("embedded", "sqp-osqp"), Method("embedded", "gradient-newton")],
)
comp = wb.compare(definition, "default", steps=STEPS, jit=False, progress=False)
print(comp.text())

# %% [markdown]
# The table reads: success rate, median and 95th-percentile solve time per RHC step, iterations,
# the median cost, the cost gap against the best feasible method at the same step
# $(J - J_\text{best})/\max(|J_\text{best}|, 1)$, and the largest *true* constraint violation
# (max |defect| of the underlying dynamics, whatever the formulation).
#
# What it shows, asserted below: the second-order methods (IPOPT and SQP in either formulation,
# gradient → Newton on the embedded one) converge at every step to the same optimum; the reduced
# gradient of the single-constraint formulation, a first-order method, stops at its budget of 300
# iterations before its tolerance and is reported as not converged — never hidden — with the cost
# gap it reached.

# %%
rows = {r.method: r for r in comp.rows}  # one MethodRow per method
second_order = ["constrained/ipopt", "constrained/sqp-osqp", "embedded/ipopt", "embedded/sqp-osqp",
                "embedded/gradient-newton"]
for name in second_order:
    r = rows[name]
    assert r.success_rate == 1.0, f"{name} failed at some step"
    assert abs(r.cost_gap_max) < 1e-8, f"{name}: cost gap {r.cost_gap_max:.1e}"
    assert r.max_violation <= 1e-8, f"{name}: violation {r.max_violation:.1e}"
rg = rows[REDUCED_GRADIENT.name]
assert rg.success_rate < 1.0 and rg.iterations_median == 300, "the reduced gradient stops at its budget"
assert comp.summary["verdict"]["fastest"] in second_order
assert REDUCED_GRADIENT.name in comp.summary["verdict"]["failed"]
print(f"{len(second_order)} methods agree within a cost gap of "
      f"{max(abs(rows[n].cost_gap_max) for n in second_order):.1e}; "
      f"the reduced gradient reaches a median gap of {rg.cost_gap_median:.1e} in 300 iterations")

# %% [markdown]
# The per-step records are a table in memory (`comp.records`); the distributions behind the medians:

# %%
records = comp.records
fig = Figure(figsize=(10, 3.8))
ax_t, ax_g = fig.subplots(1, 2)
for n in rows:
    d = records[records["method"] == n]
    ax_t.plot(d["step"], d["wall_time_s"] * 1e6, "o-", ms=3, lw=0.8, label=n)
    ax_g.scatter(np.maximum(d["max_violation"], 1e-17), np.maximum(np.abs(d["cost_gap"]), 1e-17), s=12, label=n)
ax_t.set_yscale("log")
ax_t.set_xlabel("RHC step")
ax_t.set_ylabel("solve time [µs]")
ax_g.set_xscale("log")
ax_g.set_yscale("log")
ax_g.set_xlabel("max violation (floored at 1e-17)")
ax_g.set_ylabel("|cost gap| (floored at 1e-17)")
ax_g.legend(fontsize=6)
fig.tight_layout()
display(fig)

# %% [markdown]
# The report is a folder — records, configuration, Markdown and a self-contained HTML file with the
# figures — that `workbench report FOLDER` regenerates from disk without recomputing anything:

# %%
folder = comp.save(OUT / "two-link")
files = sorted(p.name for p in folder.iterdir())
print(files)
assert {"report.html", "report.md", "records.csv", "summary.json", "config.json"} <= set(files)

# %% [markdown]
# ## 4. The horizon, and the same thing from the command line
#
# Write the model and `PROBLEM = ProblemDefinition(...)` into a file and point the CLI at it:
#
# ```
# workbench compare my_arm.py --steps 50
# workbench report results/compare-two-link-<time>
# workbench sweep my_sweep.toml          # [grid] problem = ["my_arm.py"], horizon = [4, 6, 8, 12]
# ```
#
# A sweep's workers rebuild the problem from its file. Here, in one process, the same grid over the
# horizon is a loop of `workbench.compare` calls, one scenario per horizon:

# %%
HORIZONS = [4, 8] if QUICK else [4, 6, 8, 12, 16]
by_horizon = ProblemDefinition(
    name="two-link-horizons", description="the default scenario at several horizons",
    scenarios={f"HL={h}": Scenario(f"HL={h}", f"HL = {h}", lambda h=h: build(horizon=h)) for h in HORIZONS},
    methods=[Method("constrained", "ipopt"), Method("embedded", "gradient-newton")],
    default_scenario=f"HL={HORIZONS[0]}")
table = pd.DataFrame([{"horizon": h, **r.as_dict()}
                      for h in HORIZONS
                      for r in wb.compare(by_horizon, f"HL={h}", steps=4 if QUICK else 40, jit=False,
                                          progress=False).rows])
display(table[["method", "horizon", "success_rate", "solve_time_median_s", "iterations_median", "cost_gap_max",
               "max_violation"]])
assert (table["success_rate"] == 1.0).all(), "both methods converge at every horizon"
assert (table["cost_gap_max"].abs() < 1e-6).all(), "both methods reach the same optimum at every horizon"

# %%
fig = Figure(figsize=(6, 3.5))
ax = fig.subplots()
for method, d in table.groupby("method"):
    ax.plot(d["horizon"], d["solve_time_median_s"] * 1e6, "o-", label=method)
ax.set_xlabel("horizon HL")
ax.set_ylabel("median solve time [µs]")
ax.set_yscale("log")
ax.legend()
display(fig)

# %% [markdown]
# ## 5. A general optimal-control problem: an initial state, costs on $(x, u)$, control rates, a terminal constraint, scaling
#
# Tracking a reference is one kind of problem. `HorizonProblem` states the general discrete one on
# the same Euler grid — $x(1)$ given, controls $u(1..M)$, states $x(2..M+1)$, $M = H_L - 2$ here,
# and the last position $q(H_L) = q(M{+}1) + \Delta t\,\dot q(M{+}1)$:
#
# * `initial_state=` — where the first replayed step starts; with it no `reference` and no
#   `state_cost` are needed (a regulation problem; $q^N = 0$);
# * `stage_cost=` $L(x, u, q_{ref}, p)$ on the full state $x = [q; \dot q]$ and the controls jointly,
#   at every pair $(x(i{+}1), u(i))$ — each control with the state it produces;
# * `control_rate_cost=` $R(\Delta u)$ and `control_rate_bounds=` on $\Delta u(i) = u(i) - u(i{-}1)$,
#   where $u(0)$ is `previous_control=` for the first replayed step and the control the replay applied
#   for every later one (it becomes an NLP parameter);
# * `terminal_constraints=` $c_T(q, \dot q, q_{ref}, p) \le 0$ at the last point $(q(H_L), \dot q(M{+}1))$,
#   the point `terminal_cost` uses; state bounds and path constraints act at *every* state of the
#   horizon, the last position $q(H_L)$ included;
# * `state_scale=` / `control_scale=` — nominal magnitudes: the formulations work in scaled
#   variables, every result and tolerance stays in the user's units.
#
# The arm starts at rest in a pose, holding it with the torque `hold` (so $u(0)$ is that torque), and
# must move to another pose within $H_L = 10$ steps of 20 ms, changing its torques by at most
# 3 N·m per step and arriving with $|\dot q| \le 1$ rad/s.

# %%
q_start, q_goal = np.array([0.6, -1.2]), ca.DM([0.0, -0.8])
hold = np.array(arm.inverse_dynamics(q_start, [0.0, 0.0], [0.0, 0.0], arm.parameter_values("heavy"))).ravel()


def regulation(horizon=10, scaled=True):
    return HorizonProblem(
        arm, horizon, 2e-2, variant="heavy", name="two-link-regulation",
        initial_state=np.concatenate([q_start, [0.0, 0.0]]),       # at rest in a pose; no reference
        stage_cost=lambda x, u, q_ref, p: ca.sumsqr(x[:2] - q_goal) + 1e-2 * ca.sumsqr(x[2:]),
        control_rate_cost=lambda du: 1e-3 * ca.sumsqr(du),          # on Δu(i) = u(i) − u(i−1)
        control_rate_bounds=(-3.0, 3.0), previous_control=hold,    # u(0): the torque holding the pose
        control_bounds=(-30.0, 30.0),
        terminal_constraints=lambda q, qd, q_ref, p: [ca.sumsqr(qd) - 1.0],   # arrive with |q̇| ≤ 1 rad/s
        state_scale=[1.0, 1.0, 5.0, 5.0] if scaled else None, control_scale=10.0 if scaled else None)


moves = ProblemDefinition("two-link-regulation", "from one pose to another, rates and arrival bounded",
                          {"default": Scenario("default", "from rest", regulation, steps=2 if QUICK else 10)})
general = wb.compare(moves, methods=["constrained/ipopt", "constrained/fatrop", "embedded/riccati-newton",
                                     "embedded/gradient-newton", "embedded/newton-compiled", "single-constraint"],
                     jit=False, progress=False)
print(general.text())

# %% [markdown]
# Every method either ran or said why not (fatrop: a control-rate term joins the controls of
# consecutive stages, which its stage-wise KKT factorisation cannot hold). The second-order methods reach the same optimum; the
# single-constraint formulation — every inequality folded into its one measure
# $G = \sum |g_i|^\beta + \sum \max(0, c_j)^\beta$, the control box kept by projection — has its row and
# reports honestly that it did not get there.
#
# Every returned solution is in `general.solutions`, an `xarray.Dataset`: `x` (method, step, stage,
# state) with stage 0 the instance's initial state, `u` (method, step, stage, control), and per
# (method, step) `cost`, `violation`, `success`, `iterations`, `status`, `solve_time_s` (the same is
# saved as `solutions.nc`). We check a method's trajectory against the problem's own constraints —
# from the data alone, not from the method's report:

# %%
rows = {r.method: r for r in general.rows}
exact = ["constrained/ipopt", "embedded/riccati-newton", "embedded/gradient-newton", "embedded/newton-compiled"]
for name in exact:
    assert rows[name].success_rate == 1.0 and abs(rows[name].cost_gap_max) < 1e-8, name
assert "constrained/fatrop" in {s["method"] for s in general.skipped}
assert "single-constraint/reduced-gradient" in rows and rows["single-constraint/reduced-gradient"].success_rate < 1

ds = general.solutions.sel({"method": "embedded/riccati-newton"})   # a dim named "method": select with a dict
u = ds.u.values[:, :regulation().n_controls]                           # (step, control index, control)
u_before = np.concatenate([hold[None, :], general.solutions.u.sel({"method": "constrained/ipopt"}).values[:-1, 0]])
du = np.diff(np.concatenate([u_before[:, None, :], u], axis=1), axis=1)  # Δu(1..M) of every step
qd_last = ds.x.sel(state=["dq1", "dq2"]).values[:, -1]                 # q̇(M+1) at the last point
print(f"max |Δu| = {np.abs(du).max():.4f} N·m (bound 3), max |q̇| at arrival = "
      f"{np.linalg.norm(qd_last, axis=1).max():.6f} rad/s (bound 1), max |u| = {np.abs(u).max():.2f} N·m (bound 30)")
assert np.abs(du).max() <= 3.0 + 1e-6 and np.abs(u).max() <= 30.0 + 1e-6
assert np.all(np.linalg.norm(qd_last, axis=1) <= 1.0 + 1e-6)
assert np.abs(du).max() > 3.0 - 1e-6, "the rate bound is active: the check is not vacuous"

# %% [markdown]
# Scaling changes what the solvers see, not the problem: the same problem without
# `state_scale`/`control_scale` has the same optimum, and violations are reported in the user's
# units either way (a torque 1 N·m beyond its bound is a violation of 1, not 0.1).

# %%
scaled, plain = regulation(), regulation(scaled=False)
p_moves = scaled.pack(scaled.start_state())  # the NLP parameters are in the user's units either way
a = solve(build_nlp(scaled, "constrained"), "ipopt", p=p_moves)
b = solve(build_nlp(plain, "constrained"), "ipopt", p=p_moves)
print(f"scaled {a.cost:.12g}, unscaled {b.cost:.12g}")
assert a.success and b.success and abs(a.cost - b.cost) <= 1e-8 * abs(b.cost)
