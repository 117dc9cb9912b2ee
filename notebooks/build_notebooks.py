"""Write the method-comparison notebooks (stored without outputs) from the cell sources below.

    python notebooks/build_notebooks.py            # (re)write every notebook
    python notebooks/build_notebooks.py 00 01      # only these

Every notebook reads its size from the environment variable WORKBENCH_NOTEBOOK_SIZE
("quick" for the tests, "full" — the default — for a reader) and uses only the public API:
the ``workbench`` package, the problem files in ``problems/`` and the ``workbench`` CLI entry
point ``workbench.cli.main``.
"""
from __future__ import annotations

import sys
from pathlib import Path

import nbformat

HERE = Path(__file__).resolve().parent

SIZE_CELL = '''import os
SIZE = os.environ.get("WORKBENCH_NOTEBOOK_SIZE", "full")   # "quick" (tests, CI) or "full"
if SIZE not in ("quick", "full"):
    raise ValueError(f"WORKBENCH_NOTEBOOK_SIZE: expected 'quick' or 'full', got {SIZE!r}")
QUICK = SIZE == "quick"

import io, tempfile, warnings
from pathlib import Path
import matplotlib.pyplot as plt
from IPython.display import Image, Markdown, display
warnings.filterwarnings("ignore", message="IProgress not found")   # tqdm without ipywidgets

def show(fig=None):
    """Display a figure as PNG, whatever matplotlib backend is active (some experiments switch to Agg)."""
    fig = fig or plt.gcf()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buf.getvalue()))
OUT = Path(tempfile.mkdtemp(prefix="workbench-notebook-"))   # results of this session
print(f"size {SIZE}; results in {OUT}")'''


def md(text: str) -> nbformat.NotebookNode:
    return nbformat.v4.new_markdown_cell(text.strip("\n"))


def code(text: str) -> nbformat.NotebookNode:
    return nbformat.v4.new_code_cell(text.strip("\n"))


# ----------------------------------------------------------------------------- 00
NB00 = [
    md('''
# 00 — Define your own problem

This is the tutorial a new user reads first. We write a **new model from scratch** — a two-link
planar arm that is not among the built-in problems — through the problem-definition API, turn it into
a receding-horizon problem, and compare the three formulations (constrained, single-constraint,
embedded) with several solvers **head to head**, exactly as `workbench compare` does for the
built-in problems.

The workbench's one idea: the model is written **once**, as inverse dynamics
$u = H(q)\\,\\ddot q + h(q, \\dot q)$ (the form robot models come in); the mass matrix
$H = \\partial u/\\partial \\ddot q$, the bias $h = u(\\ddot q = 0)$ and the forward dynamics
$\\ddot q = H^{-1}(u - h)$ are derived by CasADi's automatic differentiation.

The size parameter (`WORKBENCH_NOTEBOOK_SIZE=quick|full`) only changes how many receding-horizon
steps are replayed.
'''),
    code(SIZE_CELL),
    md('''
## 1. The model: inverse dynamics, parameters with units, variants

Two links of length $L_1, L_2$, masses $m_1, m_2$ at the link centres, link inertias
$J_i = m_i L_i^2/12$, viscous joint damping $b_1, b_2$, gravity $g$ acting in the arm's plane.
The Lagrangian gives the familiar

$$H = \\begin{bmatrix} a + 2c\\cos q_2 & d + c\\cos q_2 \\\\ d + c\\cos q_2 & d \\end{bmatrix},\\quad
h = \\begin{bmatrix} -c\\sin q_2\\,(2\\dot q_1 \\dot q_2 + \\dot q_2^2) + b_1 \\dot q_1 + G_1 \\\\
c \\sin q_2\\, \\dot q_1^2 + b_2 \\dot q_2 + G_2 \\end{bmatrix}$$

We only have to write $u(q, \\dot q, \\ddot q)$.
'''),
    code('''
import casadi as ca
import numpy as np
from workbench import Model, HorizonProblem, costs, build_nlp, solve

PARAMETERS = {
    "m1": (1.0, "mass of link 1 [kg]"), "m2": (0.6, "mass of link 2 [kg]"),
    "L1": (0.5, "length of link 1 [m]"), "L2": (0.4, "length of link 2 [m]"),
    "b1": (0.05, "viscous damping of joint 1 [N·m·s]"), "b2": (0.03, "viscous damping of joint 2 [N·m·s]"),
    "g": (9.81, "gravitational acceleration [m·s⁻²]"),
}

def two_link(q, qd, qdd, p):
    """u = H(q) q̈ + h(q, q̇) of a planar two-link arm (links as uniform rods)."""
    m1, m2, L1, L2 = p["m1"], p["m2"], p["L1"], p["L2"]
    a = m1 * L1**2 / 3 + m2 * L1**2 + m2 * L2**2 / 3          # J1 + m1 (L1/2)² + m2 L1² + J2 + m2 (L2/2)²
    c = m2 * L1 * L2 / 2
    d = m2 * L2**2 / 3
    c2, s2 = ca.cos(q[1]), ca.sin(q[1])
    G1 = (m1 / 2 + m2) * p["g"] * L1 * ca.cos(q[0]) + m2 * p["g"] * L2 / 2 * ca.cos(q[0] + q[1])
    G2 = m2 * p["g"] * L2 / 2 * ca.cos(q[0] + q[1])
    u1 = (a + 2 * c * c2) * qdd[0] + (d + c * c2) * qdd[1] - c * s2 * (2 * qd[0] * qd[1] + qd[1]**2) + p["b1"] * qd[0] + G1
    u2 = (d + c * c2) * qdd[0] + d * qdd[1] + c * s2 * qd[0]**2 + p["b2"] * qd[1] + G2
    return [u1, u2]

arm = Model.from_inverse_dynamics("two-link", ["q1", "q2"], PARAMETERS, two_link, controls=["F1", "F2"])
arm.scaled_variant("heavy", 2.0, ["m1", "m2", "b1", "b2"])     # as the thesis' Table 3.2 does for Furuta
print(arm.describe())
'''),
    md('''
AD gives us the mass matrix; a quick sanity check is that it is symmetric and positive definite,
and that forward and inverse dynamics invert each other:
'''),
    code('''
p = arm.parameter_values("exact")
q, qd = np.array([0.3, -0.7]), np.array([0.5, 1.0])
H = np.array(arm.mass_matrix(q, qd, p))
u = np.array([1.0, -0.5])
qdd = np.array(arm.forward_dynamics(q, qd, u, p)).ravel()
print("H =\\n", H.round(5))
print("symmetric:", np.allclose(H, H.T), " eigenvalues:", np.linalg.eigvalsh(H).round(5))
print("u → q̈ → u round trip error:", np.abs(np.array(arm.inverse_dynamics(q, qd, qdd, p)).ravel() - u).max())
'''),
    md('''
## 2. One receding-horizon problem

The horizon problem of eq. (3.27): $H_L$ grid points of $\\Delta t$, explicit-Euler roll-out, the
tracking cost (3.29) $\\Phi^q$ — quadratic inside $|q^N - q| \\le \\Delta q$, power $P_q$ outside —
plus a small force penalty. The optimiser uses the **heavy** variant; the initial state, the
reference window and the model parameters are NLP *parameters*, so one built NLP serves every step.
'''),
    code('''
def reference(t):
    """q^N(t) [rad]: a slow figure for both joints."""
    return [0.4 * np.sin(1.5 * t), -0.8 + 0.3 * np.sin(2.5 * t)]

def build(horizon=6, dt=1e-3, penalty=1e-2):
    return HorizonProblem(
        arm, horizon, dt,
        state_cost=lambda q, q_ref: costs.quadratic_inside_power_outside(q_ref - q, 1e-3, 3.0, 1.0),
        control_cost=lambda u: costs.quadratic(u, 1.0, penalty),
        variant="heavy", reference=reference, name="two-link")

problem = build()
nlp = build_nlp(problem, "embedded")
p0 = problem.pack(problem.initial_state(), problem.reference_window(None, 0.0))
res = solve(nlp, "ipopt", p=p0)
print(res.status, "cost", res.cost, "iterations", res.iterations, f"wall {res.wall_time*1e3:.2f} ms")
print("optimised q over the horizon:\\n", res.q.round(6))
'''),
    md('''
## 3. A problem definition — and the head-to-head comparison

A `ProblemDefinition` names scenarios (how to build the problem) and the methods
(formulation × solver) to compare. Saved as a file in `problems/` (or anywhere, passed by path),
it is what `workbench compare` runs; here we call the same `compare` function directly.
Fairness: every method solves the *same* sequence of RHC instances (generated once by the
scenario's reference method), warm-starts from its *own* previous solution, and is timed
without its build time.
'''),
    code('''
from workbench.experiments.catalog import Method, ProblemDefinition, Scenario
from workbench.experiments.compare import compare


STEPS = 8 if QUICK else 60
definition = ProblemDefinition(
    name="two-link",
    description="planar two-link arm, heavy model ×2, cost (3.29), HL = 6, dt = 1e-3 s",
    scenarios={"default": Scenario("default", "figure tracking with a small force penalty", build, steps=STEPS),
               "long": Scenario("long", "HL = 12", lambda: build(horizon=12), steps=STEPS)},
    # constrained/sqp-osqp is left out here: on this model CasADi's Sqpmethod.stats() raises after
    # some QP steps (a known issue of the SQP wrapper, reported); the embedded SQP runs fine.
    methods=[Method("constrained", "ipopt"),
             Method("single-constraint", "reduced-gradient",
                    solver_options={"a1": 0.5, "eps": 1e-10, "a2": 1e-6, "adaptive_step": True,
                                    "a2_min": 1e-12, "a2_max": 1e-3, "gtol": 1e-6, "max_iter": 300}),
             Method("embedded", "ipopt"), Method("embedded", "sqp-osqp"), Method("embedded", "gradient-newton")],
)
comp = compare(definition, "default", steps=STEPS, progress=False, jit=False)
print(comp.table())
'''),
    md('''
The table reads: success rate, median and 95th-percentile solve time per RHC step, iterations,
the median cost, the cost gap against the best feasible method at the same step
$(J - J_\\text{best})/\\max(|J_\\text{best}|, 1)$, and the largest *true* constraint violation
(max |defect| of the underlying dynamics, whatever the formulation).

The report is a folder — data, Markdown and a self-contained HTML file — that `workbench report FOLDER`
regenerates from disk without recomputing anything:
'''),
    code('''
folder = comp.save(OUT / "two-link")
print(sorted(p.name for p in folder.iterdir()))
display(Image(filename=str(folder / "solve_time.png")))
display(Image(filename=str(folder / "cost_violation.png")))
'''),
    md('''
## 4. The same thing from the command line

Write the model and `PROBLEM = ProblemDefinition(...)` into a file and point the CLI at it:

```
workbench compare my_arm.py --steps 50
workbench report results/compare-two-link-<time>
workbench sweep my_sweep.toml          # e.g. problem = ["my_arm.py"], horizon = [4, 6, 8, 12]
```

A sweep over the horizon, run serially here (the CLI runs the same grid on a Dask cluster):
'''),
    code('''
import textwrap
from workbench.experiments.sweep import load_spec, run_sweep, load_sweep

problem_file = OUT / "two_link_problem.py"
problem_file.write_text(textwrap.dedent(\'\'\'
    import casadi as ca, numpy as np
    from workbench import Model, HorizonProblem, costs
    from workbench.experiments.catalog import Method, ProblemDefinition, Scenario
    PARAMETERS = {"m1": (1.0, "[kg]"), "m2": (0.6, "[kg]"), "L1": (0.5, "[m]"), "L2": (0.4, "[m]"),
                  "b1": (0.05, "[N·m·s]"), "b2": (0.03, "[N·m·s]"), "g": (9.81, "[m·s⁻²]")}
    def two_link(q, qd, qdd, p):
        m1, m2, L1, L2 = p["m1"], p["m2"], p["L1"], p["L2"]
        a = m1 * L1**2 / 3 + m2 * L1**2 + m2 * L2**2 / 3; c = m2 * L1 * L2 / 2; d = m2 * L2**2 / 3
        c2, s2 = ca.cos(q[1]), ca.sin(q[1])
        G1 = (m1 / 2 + m2) * p["g"] * L1 * ca.cos(q[0]) + m2 * p["g"] * L2 / 2 * ca.cos(q[0] + q[1])
        G2 = m2 * p["g"] * L2 / 2 * ca.cos(q[0] + q[1])
        return [(a + 2*c*c2) * qdd[0] + (d + c*c2) * qdd[1] - c*s2*(2*qd[0]*qd[1] + qd[1]**2) + p["b1"]*qd[0] + G1,
                (d + c*c2) * qdd[0] + d * qdd[1] + c*s2*qd[0]**2 + p["b2"]*qd[1] + G2]
    arm = Model.from_inverse_dynamics("two-link", ["q1", "q2"], PARAMETERS, two_link, controls=["F1", "F2"])
    arm.scaled_variant("heavy", 2.0, ["m1", "m2", "b1", "b2"])
    reference = lambda t: [0.4 * np.sin(1.5 * t), -0.8 + 0.3 * np.sin(2.5 * t)]
    def build():
        return HorizonProblem(arm, 6, 1e-3, lambda q, r: costs.quadratic_inside_power_outside(r - q, 1e-3, 3.0),
                              lambda u: costs.quadratic(u, 1.0, 1e-2), variant="heavy", reference=reference)
    PROBLEM = ProblemDefinition("two-link", "planar two-link arm", {"default": Scenario("default", "figure", build)},
                                methods=[Method("constrained", "ipopt"), Method("embedded", "gradient-newton")])
\'\'\'))
sweep = load_spec(f"""
[sweep]
name = "two-link-horizon"
jit = false
[grid]
problem = ["{problem_file}"]
method = ["constrained/ipopt", "embedded/gradient-newton"]
horizon = {[4, 8] if QUICK else [4, 6, 8, 12, 16]}
steps = [{4 if QUICK else 40}]
""")
run_sweep(sweep, out=OUT / "sweep", serial=True, progress=False)
table = load_sweep(OUT / "sweep")
table[["method", "horizon", "success_rate", "solve_time_median_s", "iterations_median", "cost_gap_max", "max_violation"]]
'''),
    code('''
fig, ax = plt.subplots(figsize=(6, 3.5))
for method, d in table.groupby("method"):
    ax.plot(d["horizon"], d["solve_time_median_s"] * 1e6, "o-", label=method)
ax.set_xlabel("horizon HL"); ax.set_ylabel("median solve time [µs]"); ax.set_yscale("log"); ax.legend()
show()
assert (table["cost_gap_max"] < 1e-6).all(), "both methods should reach the same optimum"
'''),
]


# ----------------------------------------------------------------------------- 01
NB01 = [
    md('''
# 01 — The three formulations head to head

Thesis chapters 2 and 3 compare ways of posing the same optimisation:

* **constrained** — the dynamics as equality constraints $g_i = 0$ (multiple shooting);
* **single-constraint** — one aggregated constraint $G = \\sum |g_i|^\\beta = 0$, solved by
  Newton–Raphson to the surface and a reduced gradient (Gram–Schmidt, §2.1);
* **embedded** — no constraints: the Euler roll-out lives inside the cost (§3.3).

Each is solved by the solvers that apply to it (IPOPT, SQP with OSQP QPs, the reduced gradient,
gradient descent → Newton, the thesis' plain gradient descent). We run them on the static **toy
problem** (2.4) and on the **Furuta pendulum** RHC (3.28)/(3.29), then read the timing report.
'''),
    code(SIZE_CELL),
    md('''
## The toy problem (2.4), Table 2.1

$\\min f(x) = A_1(x_{1n}-x_1)^2 + A_2(x_{2n}-x_2)^4 + A_3(x_{3n}-x_3)^6$ on the intersection of two
spheres. A static problem: "embedded" does not apply, and the comparison says so.
The thesis' known trap: with $G = \\sum g^2$ the gradient $\\nabla G$ vanishes on the constraint
surface, so that method only reaches the tolerance, not exact feasibility — the violation column
shows what each method actually reached.
'''),
    code('''
from workbench import load_problem
from workbench.experiments.compare import compare


toy = compare(load_problem("toy"), repeats=5 if QUICK else 50, progress=False, jit=False)
print(toy.table())
'''),
    md('''
## Furuta pendulum, §3.3.1: every formulation × solver

The heavy model (×2, Table 3.2) is optimised over $H_L = 6$ points of $\\Delta t = 1$ ms with the
cost (3.29). The steps are replayed: the instances are generated once (constrained/IPOPT in
hypothetical-model mode) and every method solves exactly these.
'''),
    code('''
furuta = load_problem("furuta")
STEPS = 5 if QUICK else 50
scenario = "default"
comp = compare(furuta, scenario, steps=STEPS, progress=False, jit=False)
print(comp.table())
'''),
    md('''
## The timing report

`comp.save(folder)` writes the records, the configuration (solver options, tolerances, machine and
library versions) and a report — Markdown plus one self-contained HTML file with the figures
embedded. The end-to-end time of each solve call sits beside the time the solver reports for itself.
'''),
    code('''
folder = comp.save(OUT / "furuta")
report = (folder / "report.md").read_text()
section = report.split("## Timing distributions")[1].split("## Cost gaps")[0]
display(Markdown("### Timing distributions" + section))
display(Image(filename=str(folder / "solve_time.png")))
print("self-contained HTML:", folder / "report.html", f"({(folder / 'report.html').stat().st_size // 1024} kB)")
'''),
    md('''
### Speed against accuracy

Each point is one method: median solve time per RHC step against its worst cost gap. Methods that
did not converge at every step (success < 100 %) are drawn hollow.
'''),
    code('''
import numpy as np
fig, ax = plt.subplots(figsize=(7, 4))
for s in comp.rows:
    gap = max(abs(s["cost_gap_max"]), 1e-18) if np.isfinite(s["cost_gap_max"]) else 1.0
    filled = s["success_rate"] == 1.0
    ax.scatter(s["solve_time_median_s"] * 1e6, gap, s=60, facecolors=None if filled else "none",
               edgecolors="C0" if not filled else None, label=s["method"])
    ax.annotate(s["method"], (s["solve_time_median_s"] * 1e6, gap), fontsize=7, xytext=(4, 2),
                textcoords="offset points")
ax.set_xscale("log"); ax.set_yscale("log")
ax.set_xlabel("median solve time per step [µs]"); ax.set_ylabel("max cost gap (floored at 1e-18)")
ax.set_title(f"Furuta / {scenario}: {STEPS} replayed steps")
show()
'''),
    md('''
### With the force penalty $C_F = 1000$

The penalised scenario makes the problem harder for the first-order methods. A subset of methods keeps
this cell short:
'''),
    code('''
pen = compare(furuta, "penalized", steps=STEPS, progress=False, jit=False,
              methods=["constrained/ipopt", "constrained/sqp-osqp", "embedded/ipopt", "embedded/gradient-newton",
                       "embedded/gradient-descent"])
print(pen.table())
by = {s["method"]: s for s in pen.rows}
assert by["embedded/gradient-newton"]["cost_gap_median"] < 1e-6   # Newton reaches IPOPT's optimum
'''),
    md('''
## How the picture changes with the horizon

A sweep (the same runs `workbench sweep sweeps/furuta-horizon.toml` does on a Dask cluster; serial
here). Every run is a file on disk — rerunning skips what finished — and `load_sweep` gives one table.
'''),
    code('''
from workbench.experiments.sweep import load_spec, run_sweep, load_sweep
spec = load_spec(f"""
[sweep]
name = "furuta-horizon-notebook"
jit = false
[grid]
problem = ["furuta"]
method = ["constrained/ipopt", "constrained/sqp-osqp", "embedded/ipopt", "embedded/gradient-newton"]
horizon = {[4, 8] if QUICK else [4, 6, 8, 12, 16]}
steps = [{3 if QUICK else 50}]
""")
run_sweep(spec, out=OUT / "sweep", serial=True, progress=False)
table = load_sweep(OUT / "sweep")
pivot = table.pivot(index="horizon", columns="method", values="solve_time_median_s") * 1e6
pivot.round(1)
'''),
    code('''
ax = pivot.plot(marker="o", logy=True, figsize=(7, 4))
ax.set_ylabel("median solve time [µs]"); ax.set_xlabel("horizon HL")
show()
display(Image(filename=str(OUT / "sweep" / "sweep_gap.png")))
'''),
    md('''
**Reading the numbers.** They are measured on *this* machine, in one process, in the virtual machine
of CasADi (JIT off for every method, so none is compiled against another interpreted). `workbench compare
furuta` turns JIT on for every method where a C compiler exists. The thesis reports its own timings in
Julia; compare ratios between methods, not absolute microseconds across machines.
'''),
]

# ----------------------------------------------------------------------------- 02
NB02 = [
    md("""
# 02 — Adaptive receding-horizon control: Furuta and SCARA

Thesis §3.3: a receding-horizon optimiser plans on a **heavy** model (masses and inertias ×2, Table 3.2)
with the embedded-dynamics formulation; the optimised trajectory $q^O$ is then tracked on the *exact*
plant by a fixed-point-iteration (FPI) adaptive controller that only knows an **approximate** model
(×0.5). The thesis' claims: the adaptive tracking of the optimised trajectory is precise, and the
tracking forces are much smaller than the optimiser's — the heavy model makes the optimiser plan for
forces the real system never needs.

We run the closed loops through the public experiment runner (`workbench simulate NAME`), then read the
saved logs from disk.
"""),
    code(SIZE_CELL),
    code("""
from workbench.cli.main import main
from workbench.loop.log import load_log, tracking_error, error_metrics
import contextlib, io, json, numpy as np

STEPS = 300 if QUICK else 4000
def simulate(name, folder, *options):
    with contextlib.redirect_stdout(io.StringIO()):   # the CLI prints its JSON summary; we read the file
        code = main(["simulate", name, "--steps", str(STEPS), "--compare-adaptive", "--no-figures", "--no-progress",
                     "--out", str(folder), *options])
    assert code == 0, f"{name} failed"
    return json.loads((folder / "summary.json").read_text())

furuta = simulate("furuta-adaptive-rhc", OUT / "furuta")
"""),
    md("""
## Furuta pendulum (3.28): Dineva's FPI against plain computed-torque control

`--compare-adaptive` runs the same RHC + tracking twice: with the FPI deformation (adaptive) and as
plain CTC with the approximate model (non-adaptive).
"""),
    code("""
logs = {label: load_log(OUT / "furuta", f"log_{label}") for label in ("adaptive", "non_adaptive")}
fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for label, log in logs.items():
    err = tracking_error(log, "q_optimized", "q")
    for j, ax in enumerate(axes):
        ax.plot(log.time, err[:, j], lw=1, label=label.replace("_", "-"))
for j, ax in enumerate(axes):
    ax.set_ylabel(f"$q^O_{j+1} - q_{j+1}$ [rad]"); ax.legend(fontsize=8)
axes[-1].set_xlabel("t [s]"); axes[0].set_title("Tracking error of the optimised trajectory")
show()
for label in logs:
    s = furuta[label]
    print(f"{label:13s} RMS(q^O - q) = {np.array(s['rms_error_optimized'])}  max|F| exerted = {np.array(s['max_abs_force'])}")
"""),
    code("""
log = logs["adaptive"]
fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for j, ax in enumerate(axes):
    ax.plot(log.time, log["force_optimized"][:, j], lw=1, label="$F^o$ planned by the optimiser (heavy model)")
    ax.plot(log.time, log["force_applied"][:, j], lw=1, label="$F^a$ exerted by the adaptive tracker")
    ax.set_ylabel(f"joint {j+1} [N·m]"); ax.legend(fontsize=7)
axes[-1].set_xlabel("t [s]")
show()
ratio = np.max(np.abs(log["force_optimized"]), axis=0) / np.max(np.abs(log["force_applied"]), axis=0)
print("max |F^o| / max |F^a| per joint:", ratio.round(2))
"""),
    md("""
## With unmodelled LuGre friction (§3.3.1.1)

The plant now has LuGre friction (3.30, Table 3.3) with its hidden bristle state $z$; neither the
optimiser nor the tracker models it.
"""),
    code("""
lugre = simulate("furuta-lugre", OUT / "lugre")
for label in ("adaptive", "non_adaptive"):
    print(f"{label:13s} RMS(q^O - q) = {np.array(lugre[label]['rms_error_optimized'])}")
log = load_log(OUT / "lugre", "log_adaptive")
fig, axes = plt.subplots(1, 2, figsize=(9, 3))
axes[0].plot(log.time, log["disturbance_force"][:, 0], lw=0.8); axes[0].set_title("friction force, joint 1")
axes[0].set_xlabel("t [s]")
axes[1].plot(log.time, tracking_error(log, "q_optimized", "q")[:, 0], lw=0.8)
axes[1].set_title("$q^O_1 - q_1$ (adaptive) [rad]"); axes[1].set_xlabel("t [s]")
plt.tight_layout(); show()
"""),
    md("""
## SCARA (3.33)–(3.36) on the heavy model (§3.3.2)

A 4-DOF SCARA arm (q1 prismatic): embedded RHC with the gradient-descent → Newton transition on the
heavy model (Table 3.4), third-order smoothing (3.32, Λ_filt = 800) of the optimised trajectory, and
abstract-rotation FPI tracking (Algorithm 1, Table 3.5). Set 1: Δt = 1e-4 s, HL = 12.
"""),
    code("""
# JIT-compiling the SCARA's HL = 12 derivatives takes longer than the quick run itself
scara = simulate("scara-heavy-rhc", OUT / "scara", "--set", "1", *(["--no-jit"] if QUICK else []))
for label in ("adaptive", "non_adaptive"):
    s = scara[label]
    print(f"{label:13s} RMS(q^O - q) = {np.array(s['rms_error_optimized'])}  "
          f"median RHC solve {s['solve_time_median_s'] * 1e3:.2f} ms, failed solves {s['failed_solves']}")
log = load_log(OUT / "scara", "log_adaptive")
fig, axes = plt.subplots(len(log.coordinates), 1, figsize=(8, 7), sharex=True)
for j, ax in enumerate(axes):
    ax.plot(log.time, log["q_nominal"][:, j], "k--", lw=1, label="$q^N$")
    ax.plot(log.time, log["q_smoothed"][:, j], lw=1, label="$q^{Os}$ smoothed optimum")
    ax.plot(log.time, log["q"][:, j], lw=1, label="$q$")
    ax.set_ylabel(log.coordinates[j])
axes[0].legend(fontsize=7); axes[-1].set_xlabel("t [s]")
show()
"""),
    md("""
## The same SCARA loop at 10 kHz, compiled

`--solver newton-compiled --loop compiled` runs each control cycle — the whole Newton solve, the
smoothing, the abstract-rotation FPI and the CTC — as one compiled C call (`workbench.loop.compiled`);
Python only steps the plant and writes the log. The real-time factor is simulated time / wall time of
the loop (compilation happens once, before it, and is cached on disk). The quick size runs the same
Function in CasADi's virtual machine, so its factor says nothing about speed.
"""),
    code("""
vm = ["--solver-options", '{"jit": false}'] if QUICK else []
fast = simulate("scara-heavy-rhc", OUT / "scara-compiled", "--set", "1", "--solver", "newton-compiled",
                "--loop", "compiled", *vm)
for label in ("adaptive", "non_adaptive"):
    s, slow = fast[label], scara[label]
    simulated = s["steps"] * s["dt"]
    print(f"{label:13s} compiled loop: wall {s['wall_time_s']:.3f} s for {simulated:.3f} s simulated "
          f"(real-time factor {simulated / s['wall_time_s']:.2f}); Python loop, gradient-newton: "
          f"{slow['wall_time_s']:.3f} s; RMS(q^O - q) {np.array(s['rms_error_optimized'])}")
"""),
    md("""
## The report

`workbench report FOLDER` regenerates a Markdown + self-contained HTML report from the saved logs: the
summaries side by side, the RHC solve-time distribution (median, p95, min, max), the error metrics, every
option of the controller and the closed-loop figures.
"""),
    code("""
from workbench.report.renderers import render
path = render(OUT / "furuta")
text = path.read_text()
display(Markdown(text.split("## Error metrics")[0]))
"""),
]

# ----------------------------------------------------------------------------- 03
NB03 = [
    md("""
# 03 — Actuator saturation and the anti-windup scheme

Thesis §3.5: an RFPT-adapted PID controller (Λ = 2.5, K_c = 2e3, B_c = −1, A_c = 0.125/K_c) drives the
modified van der Pol oscillator with quadratic drag (3.38) while it only knows the approximate model
(3.39). The actuator saturates at Q_max = 300 N. With a **big** nominal amplitude the integral of the
PID block winds up while the force is saturated; the thesis reports that the §3.5 scheme (integral clamp
e_int,max = 0.05, deformed-value limit q̈_max = 1e3, and a weight λ interpolating the integral feedback)
prevents that, and that with a **small** amplitude the scheme leaves the tracking unaffected. The cells
below measure both claims on this implementation (the quick size simulates 3 s, the full size 10 s).
"""),
    code(SIZE_CELL),
    code("""
import contextlib, io, json
import numpy as np
from workbench.cli.main import main
from workbench.loop.log import load_log

STEPS = 3000 if QUICK else 10000
def run(tag, *options):
    folder = OUT / tag
    with contextlib.redirect_stdout(io.StringIO()):   # the CLI prints its JSON summary; we read the file
        assert main(["simulate", "vdp-saturation", "--steps", str(STEPS), "--no-figures", "--no-progress",
                     "--out", str(folder), *options]) == 0
    return load_log(folder, "log_adaptive"), json.loads((folder / "summary.json").read_text())

runs = {
    "big, no limit": run("big-nolimit", "--amplitude", "big", "--no-limit"),
    "big, Q_max, no anti-windup": run("big-windup", "--amplitude", "big", "--no-antiwindup"),
    "big, Q_max, anti-windup": run("big-aw", "--amplitude", "big"),
    "small, Q_max, no anti-windup": run("small-windup", "--amplitude", "small", "--no-antiwindup"),
    "small, Q_max, anti-windup": run("small-aw", "--amplitude", "small"),
}
for name, (log, s) in runs.items():
    print(f"{name:30s} RMS(q^N - q) = {s['rms_error_nominal'][0]:.3e} m   max|F| = {s['max_abs_force'][0]:7.1f} N   "
          f"max|e_int| = {np.abs(log['error_integral']).max():.3g}")
"""),
    code("""
fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
for name in ("big, no limit", "big, Q_max, no anti-windup", "big, Q_max, anti-windup"):
    log, _ = runs[name]
    axes[0].plot(log.time, log["q_nominal"][:, 0] - log["q"][:, 0], lw=0.8, label=name)
    axes[1].plot(log.time, log["force_applied"][:, 0], lw=0.8, label=name)
    axes[2].plot(log.time, log["error_integral"][:, 0], lw=0.8, label=name)
axes[0].set_ylabel("$q^N - q$ [m]"); axes[1].set_ylabel("force exerted [N]"); axes[2].set_ylabel("$e_{Int}$ [m·s]")
axes[1].axhline(300, color="k", lw=0.5, ls=":"); axes[1].axhline(-300, color="k", lw=0.5, ls=":")
axes[0].legend(fontsize=7); axes[-1].set_xlabel("t [s]"); axes[0].set_title("Big amplitude")
show()
"""),
    code("""
fig, ax = plt.subplots(figsize=(9, 3))
for name in ("small, Q_max, no anti-windup", "small, Q_max, anti-windup"):
    log, _ = runs[name]
    ax.plot(log.time, log["q_nominal"][:, 0] - log["q"][:, 0], lw=0.8, label=name)
ax.set_ylabel("$q^N - q$ [m]"); ax.set_xlabel("t [s]"); ax.legend(fontsize=7); ax.set_title("Small amplitude")
show()
"""),
    code("""
rms = {name: s["rms_error_nominal"][0] for name, (_, s) in runs.items()}
peak = {name: np.abs(log["error_integral"]).max() for name, (log, _) in runs.items()}
print("measured here:")
print(f"  big amplitude: the integral peaks at {peak['big, Q_max, no anti-windup']:.3g} m·s without the scheme, "
      f"{peak['big, Q_max, anti-windup']:.3g} with it (clamp 0.05)")
print(f"  big amplitude: RMS error {rms['big, Q_max, no anti-windup']:.3g} m without, {rms['big, Q_max, anti-windup']:.3g} m "
      f"with the scheme, {rms['big, no limit']:.3g} m without any force limit")
ratio = rms["small, Q_max, anti-windup"] / rms["small, Q_max, no anti-windup"]
print(f"  small amplitude: RMS error with / without the scheme = {ratio:.2f} "
      f"({'unaffected' if 0.8 < ratio < 1.25 else 'NOT unaffected, unlike the thesis reports'})")
"""),
    md("""
With LuGre friction in the plant (Table 3.8, A_c = 5/K_c) the same comparison runs with `--lugre`;
`workbench simulate vdp-saturation --help` lists every option, and `workbench report FOLDER` renders
any of these runs with all its figures.
"""),
]


# ----------------------------------------------------------------------------- 04
NB04 = [
    md("""
# 04 — Noisy measurements: filters and FPI against the UKF

Thesis §4.5 (van der Pol oscillator, Table 4.3): the position is measured with noise and the
adaptive controller needs position, velocity and acceleration. Two FPI designs (FPI-1: affine moving
window + continuous FPI; FPI-2: third-order low pass + RFPT) are compared with a FilterPy **UKF** on
the approximate model, without noise, with Gaussian noise and with logistic noise. The thesis reports
(Tables 4.4, 4.5) that the UKF is best without noise and FPI-2 best under noise of 1e-4.

Each condition is one run of the experiment `vdp-filters-vs-ukf`; the grid of method × noise × seed is a
**sweep** of kind `experiment` (here serial; `workbench sweep FILE.toml` runs it on a Dask cluster).
Every method sees the *same* noise for the same seed.
"""),
    code(SIZE_CELL),
    code("""
from workbench.experiments.sweep import load_spec, run_sweep, load_sweep
METHODS = ["fpi-2", "ukf-thesis"] if QUICK else ["fpi-1", "fpi-2", "ukf-thesis", "ukf-standard"]
NOISES = [("none", 0.0), ("gaussian", 1e-4)] if QUICK else [("none", 0.0), ("gaussian", 1e-5), ("gaussian", 1e-4), ("logistic", 1e-4)]
SEEDS = [0] if QUICK else [0, 1, 2]
T_END, TRANSIENT = (0.6, 0.2) if QUICK else (10.0, 2.0)

grids = "\\n".join(f\"\"\"
[[grid]]
experiment = ["vdp-filters-vs-ukf"]
method = {METHODS}
noise = ["{noise}"]
amplitude = [{amp}]
seed = {SEEDS if noise != "none" else [0]}
\"\"\" for noise, amp in NOISES)
spec = load_spec(f\"\"\"
[sweep]
name = "filters-vs-ukf"
kind = "experiment"
[args]
t_end = {T_END}
transient = {TRANSIENT}
{grids}
\"\"\")
print(len(spec.runs), "runs")
run_sweep(spec, out=OUT / "sweep", serial=True, progress=False)
table = load_sweep(OUT / "sweep")
cols = ["method", "noise", "amplitude", "seed", "status", "metrics.true.mae_q", "metrics.true.mse_q",
        "metrics.true.mae_qd", "metrics.true.mse_qd", "filter_failures"]
table[cols]
"""),
    md("""
## Mean absolute error of position and velocity, against the plant's true state

Averaged over the seeds. (The thesis' values for its own durations are in each run's `summary.json`,
key `thesis`; the durations here are shorter in the quick size.)
"""),
    code("""
import numpy as np
table["condition"] = table["noise"] + " " + table["amplitude"].map(lambda a: f"{a:g}")
agg = table.groupby(["condition", "method"])[["metrics.true.mae_q", "metrics.true.mae_qd"]].mean().unstack("method")
display(agg.style.format("{:.3e}") if hasattr(agg, "style") else agg)
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
for ax, col, label in zip(axes, ["metrics.true.mae_q", "metrics.true.mae_qd"], ["MAE of q [m]", "MAE of q̇ [m/s]"]):
    agg[col].plot.bar(ax=ax, logy=True, rot=0); ax.set_ylabel(label); ax.legend(fontsize=7)
plt.tight_layout(); show()
"""),
    md("""
## One run up close

The saved log of one run (a labelled netCDF file), read back from the sweep folder:
"""),
    code("""
from workbench.loop.log import load_log
row = table[(table["method"] == METHODS[-1]) & (table["noise"] != "none")].iloc[0]
log = load_log(OUT / "sweep" / "runs" / row["id"], "log")
fig, axes = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
axes[0].plot(log.time, log["q_measured"][:, 0], ",", alpha=0.4, label="measured")
axes[0].plot(log.time, log["q"][:, 0], lw=1, label="true q"); axes[0].plot(log.time, log["q_estimated"][:, 0], lw=1, label="estimate")
axes[0].legend(fontsize=7); axes[0].set_ylabel("q [m]")
axes[1].plot(log.time, log["qd"][:, 0] - log["qd_estimated"][:, 0], lw=0.8); axes[1].set_ylabel("q̇ - estimate [m/s]")
axes[1].set_xlabel("t [s]"); axes[0].set_title(f"{row['method']}, {row['condition']}, seed {row['seed']}")
show()
"""),
]


# ----------------------------------------------------------------------------- 05
NB05 = [
    md("""
# 05 — Particle-swarm identification

Thesis chapter 5: the model used by the controller is identified by particle swarm optimisation (PSO,
eq. 5.2) from the tracking log — the cost is the mismatch of the accelerations the model predicts
with those observed.

* **Offline** (§5.2, 3-DOF robot arm (5.6)–(5.8), Table 5.1): an abstract-rotation FPI teaching run,
  then PSO over five parameters (Θ1, L2, L3, m2, m3), then non-adaptive and adaptive computed-torque
  control with the identified model.
* **Online** (§5.1, van der Pol): every 30 steps the swarm's best replaces the controller's model.
  The thesis' point: only the parameter *combinations* that matter for the trajectory are identified,
  not the individual parameters — yet the tracking is precise.
"""),
    code(SIZE_CELL),
    code("""
from workbench.cli.main import main as _main
import contextlib, io, json, numpy as np, pandas as pd

def main(argv):
    with contextlib.redirect_stdout(io.StringIO()):   # the CLI prints its JSON summary; we read the file
        return _main(argv)

offline = OUT / "robot3"
options = ["--duration", "1", "--iterations", "10"] if QUICK else []
assert main(["simulate", "robot3-pso-offline", *options, "--no-baselines", "--quiet", "--out", str(offline)]) == 0
s = json.loads((offline / "summary.json").read_text())
pd.DataFrame({"true": s["true_parameters"], "identified": s["identified"],
              "relative error": s["relative_errors"]}).style.format("{:.4g}")
"""),
    code("""
ranges = {k: np.array(v) for k, v in s["tracking_error_range"].items()}
print("tracking error ranges per joint [m or rad] (min, max):")
for k, v in ranges.items():
    print(f"  {k:25s}", "  ".join(f"[{lo:+.2e}, {hi:+.2e}]" for lo, hi in v))
display(Image(filename=str(offline / "pso_convergence.png")))
display(Image(filename=str(offline / "tracking_errors.png")))
"""),
    md("""
## Online identification on the van der Pol oscillator (§5.1)
"""),
    code("""
online = OUT / "vdp"
options = ["--duration", "1", "--settle", "0.5"] if QUICK else []
assert main(["simulate", "vdp-pso-online", *options, "--no-baselines", "--quiet", "--out", str(online)]) == 0
v = json.loads((online / "summary.json").read_text())
display(pd.DataFrame({"true": v["true_parameters"], "identified": v["identified"],
                      "relative error": v["relative_errors"]}).style.format("{:.4g}"))
for k, r in v["tracking_error_range"].items():
    print(f"{k:25s} error range [{r[0]:+.3e}, {r[1]:+.3e}] m")
"""),
    code("""
from workbench.loop.log import load_log
log = load_log(online, "log")
fig, ax = plt.subplots(figsize=(8, 3))
ax.plot(log.time, log["q_nominal"][:, 0] - log["q"][:, 0], lw=0.8)
ax.set_xlabel("t [s]"); ax.set_ylabel("$q^N - q$ [m]"); ax.set_title("RFPT tracking while the swarm replaces the model")
show()
"""),
    md("""
The thesis' reading: the individual parameters need not come out right, because the log excites only
some directions of parameter space, yet the tracking with the identified model is precise. Compare the
relative errors and the error ranges above (the quick size runs 1 s, inside the initial transient; the
full size runs the thesis' duration); `details.json` holds the identifiability analysis of the last
window against the whole log.
"""),
]


# ----------------------------------------------------------------------------- 06
NB06 = [
    md("""
# 06 — Inverse kinematics of a redundant 7-DOF arm

Thesis §2.2 and §3.4: a 7-DOF arm (joints r, r, r, s, r, r, r; eqs. 2.6–2.11) follows a Cartesian
pose trajectory; with one degree of redundancy the joint rates are chosen by optimisation. Three
methods, head to head on the same chain, start and per-step update:

* **pseudoinverse** — the Moore–Penrose baseline, $\\dot\\xi = J^+\\dot x$;
* **reduced-gradient** — the single-constraint reduced gradient of §2.2 minimising the cost 2.2.2
  (joint-limit factors) subject to $J(\\xi)\\dot\\xi = \\dot x$;
* **receding-horizon** — the RHC IK of §3.4 (HL = 3, adaptive gradient descent).
"""),
    code(SIZE_CELL),
    code("""
import contextlib, io
from workbench.cli.main import main as _main

def main(argv):
    with contextlib.redirect_stdout(io.StringIO()):   # the CLI prints its JSON summary; we read the files
        return _main(argv)

STEPS = 40 if QUICK else None
def ik_compare(trajectory, methods=None):
    folder = OUT / trajectory
    argv = ["compare", "arm7-ik", "--scenario", trajectory, "--no-jit", "--quiet", "--out", str(folder)]
    if methods:
        argv += ["--methods", ",".join(methods)]
    if STEPS:
        argv += ["--steps", str(STEPS)]
    assert main(argv) == 0
    return folder

simple = ik_compare("simple")
display(Markdown((simple / "compare.md").read_text()))
display(Image(filename=str(simple / "compare-arm7-ik-simple.png")))
"""),
    md("""
## The complex trajectory

$10\\cdot\\text{Ampl}\\cdot\\sin\\Omega t$ drives the arm near singular configurations, where the thesis
reports jumps of the joint rates. The table's *jumps* column counts them per method. As in §2.2, the
reduced gradient is compared with the Moore–Penrose baseline here; the receding-horizon IK is §3.4's
method for motions sampled at Δt = 1 ms and is left out at this trajectory's Δt = 50 ms (its gradient
steps diverge there — try `workbench compare arm7-ik --scenario complex` to see it stop non-finite).
The RHC IK's own motions (fast, slow, stopping) run with `workbench simulate arm-ik-rhc --motion fast`.
"""),
    code("""
complex_ = ik_compare("complex", ["pseudoinverse", "reduced-gradient"])
display(Markdown((complex_ / "compare.md").read_text()))
display(Image(filename=str(complex_ / "compare-arm7-ik-complex.png")))
"""),
    md("""
The report of either folder (`workbench report FOLDER`) gathers the diagnostics (condition of the
Jacobian, manipulability, status counts), the options and the figures into one HTML file:
"""),
    code("""
from workbench.report.renderers import render
print(render(simple).with_suffix(".html"))
"""),
]



NOTEBOOKS = {
    "00-define-your-own-problem": NB00,
    "01-formulations-head-to-head": NB01,
    "02-adaptive-rhc": NB02,
    "03-actuator-saturation": NB03,
    "04-noise-filters-vs-ukf": NB04,
    "05-pso-identification": NB05,
    "06-redundant-arm-ik": NB06,
}


def write(name: str, cells: list) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = cells
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"{name[:2]}-{i:02d}"  # stable ids: rebuilding gives the same file
    nbformat.validate(nb)
    path = HERE / f"{name}.ipynb"
    path.write_text(nbformat.writes(nb) + "\n")
    return path


def main(argv: list[str]) -> None:
    wanted = [n for n in NOTEBOOKS if not argv or any(n.startswith(a) for a in argv)]
    for name in wanted:
        print(write(name, NOTEBOOKS[name]))


if __name__ == "__main__":
    main(sys.argv[1:])
