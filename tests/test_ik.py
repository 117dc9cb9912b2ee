"""The three per-step IK methods on the 7-DOF arm (workbench.loop.ik, problems/arm7_ik.py)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from workbench_problems.arm7_ik import ARM7, TRAJECTORIES, make_chain
from workbench.metrics.ik import detect_jumps, summarize
from workbench.loop.ik import (TABLE_2_2, JointLimitCost, NominalTrajectory, PseudoinverseIK, RecedingHorizonIK,
                               ReducedGradientIK, ReducedGradientSettings, RHCSettings, ik_log, run_ik, simulate_ik)

NO_JIT_RG = ReducedGradientSettings(jit=False)
KEYS = {"scenario", "method", "steps", "position_error_range_m", "orientation_error_max", "max_joint_rate",
        "jumps", "solve_time_median_s"}


@pytest.fixture(scope="module")
def arm():
    return make_chain()


def test_reduced_gradient_goes_through_the_core_with_table_2_2(arm):
    traj, dt, _ = TRAJECTORIES["simple"]
    m = ReducedGradientIK(arm, traj, dt, settings=NO_JIT_RG)
    assert m.nlp.formulation == "single-constraint" and m.nlp.n_g == 1
    opts = m.settings.solver_options()
    assert (opts["a1"], opts["a2"], opts["eps"], opts["gtol"], opts["max_iter"]) == (0.1, 1e-4, 5e-4, 5e-4, 500)


def test_all_methods_realise_the_commanded_tcp_velocity_away_from_singularities(arm):
    """One step at a non-singular pose: the pseudoinverse exactly, the reduced gradient within its
    constraint tolerance G ≤ μ; the RHC (no hard constraint) over a short run to 1 %."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.4, 0.4, 7)
    assert arm.smallest_singular_value(q) > 0.3
    qdot_ref = rng.uniform(-0.02, 0.02, 7)
    xdot = arm.twist(q, qdot_ref)
    traj = NominalTrajectory("simple", tuple(qdot_ref), q_start=tuple(q))
    pinv = PseudoinverseIK(arm, traj, 1e-3, target="feedforward").solve(q, 0.0)  # ẋ = J(q)ξ̇_ref
    np.testing.assert_allclose(arm.twist(q, pinv.qdot), arm.twist(q, qdot_ref), atol=1e-9)
    rg = ReducedGradientIK(arm, traj, 1e-3, settings=NO_JIT_RG, target="feedforward")
    res = rg.solve(q, 0.0)
    assert not res.status.startswith("fallback")
    G = float(np.sum((arm.twist(q, res.qdot) - xdot) ** 2))
    assert G <= TABLE_2_2["mu"] * (1 + 1e-9)
    v_err = np.linalg.norm(arm.tcp_velocity(q, res.qdot) - arm.tcp_velocity(q, qdot_ref))
    assert v_err <= np.sqrt(TABLE_2_2["mu"]) * (1 + np.linalg.norm(arm.position(q)))
    # the minimum-norm property of the baseline (2.5), among rates that realise ẋ exactly
    other = pinv.qdot + 0.01 * np.linalg.svd(arm.jacobian(q))[2][-1]  # plus a null-space motion
    np.testing.assert_allclose(arm.twist(q, other), xdot, atol=1e-9)
    assert np.linalg.norm(pinv.qdot) < np.linalg.norm(other)
    # RHC: mean TCP velocity over 100 steps of the simple trajectory
    traj, dt, _ = TRAJECTORIES["simple"]
    log = run_ik(RecedingHorizonIK(arm, traj, dt, RHCSettings(jit=False)), arm, traj, 100, dt, progress=False)
    T = log["t"][-1] - log["t"][0]
    v = (log["r"][-1] - log["r"][0]) / T
    vn = (log["r_nominal"][-1] - log["r_nominal"][0]) / T
    assert np.linalg.norm(v - vn) <= 0.01 * np.linalg.norm(vn)
    assert np.abs(log["position_error"]).max() < 1e-3


def test_simple_trajectory_error_small_and_seeded_runs_equal(arm):
    traj, dt, _ = TRAJECTORIES["simple"]
    logs = [run_ik(ReducedGradientIK(arm, traj, dt, settings=NO_JIT_RG), arm, traj, 60, dt, progress=False)
            for _ in range(2)]
    np.testing.assert_array_equal(logs[0]["q"], logs[1]["q"])
    s = summarize(logs[0], "simple", "reduced-gradient")
    assert set(s) == KEYS
    lo, hi = s["position_error_range_m"]
    assert -5e-4 <= lo <= hi <= 5e-4  # ±0.5 mm: the thesis' −0.45 … +0.01 mm, read as 'small'
    assert not logs[0]["stopped"]


def test_reduced_gradient_respects_the_safe_range_better_than_pseudoinverse(arm):
    """Joint 6 (C6 = 8) starts at 0.78 and is driven past the safe range Δ = 0.8 by the nominal
    motion; the §2.2.2 cost keeps it closer to the range than the minimum-norm solution.
    (Measured, stated: for the cheap joint 3, C3 = 1, the order is the opposite.)"""
    q0 = np.zeros(7)
    q0[5] = 0.78
    rate = np.zeros(7)
    rate[5] = 0.02
    traj = NominalTrajectory("simple", tuple(rate), q_start=tuple(q0))
    dt, steps = 0.05, 120
    excursion = {}
    for m in (PseudoinverseIK(arm, traj, dt), ReducedGradientIK(arm, traj, dt, settings=NO_JIT_RG)):
        log = run_ik(m, arm, traj, steps, dt, progress=False)
        excursion[m.name] = float(np.clip(np.abs(log["q"]) - TABLE_2_2["safe_range"], 0, None).max())
    assert excursion["pseudoinverse"] > 0.05  # the trajectory really leaves the safe range
    assert excursion["reduced-gradient"] < 0.8 * excursion["pseudoinverse"]


def test_rhc_relaxed_has_smaller_rates_and_larger_error(arm):
    traj, dt, _ = TRAJECTORIES["slow"]
    out = {}
    for name, s in (("basic", RHCSettings(jit=False)), ("relaxed", RHCSettings.relaxed(jit=False))):
        log = run_ik(RecedingHorizonIK(arm, traj, dt, s), arm, traj, 250, dt, progress=False)
        out[name] = (np.abs(log["qdot"]).max(), np.abs(log["position_error"]).max())
    assert out["relaxed"][0] < out["basic"][0]
    assert out["relaxed"][1] > out["basic"][1]


def test_rhc_at_a_coarse_step_stays_finite_and_tracks_or_says_it_did_not(arm):
    """The thesis' α2 ≥ 1e-6 is too large for Φ^X's curvature at Δt = 0.05 / 0.2 s (it grows as
    (Δt/Δx)²): the plain descent blew up to |q̇| > 1e12 at step 0. Its steps are kept at or below
    Φ(warm start), so the rates stay finite; the complex trajectory is tracked like the §2.2
    methods do, the coarser complex-limits step ends max_iter, never 'converged'."""
    for name, tol in (("complex", 1e-4), ("complex-limits", None)):
        traj, dt, _ = TRAJECTORIES[name]
        m = RecedingHorizonIK(arm, traj, dt, RHCSettings(jit=False))
        log = run_ik(m, arm, traj, 3, dt, progress=False)
        assert not log["stopped"] and len(log["t"]) == 3, (name, log["stopped"])
        assert np.all(np.isfinite(log["qdot"])) and np.abs(log["qdot"]).max() < 1.0, name
        assert set(log["status"]) <= {"converged", "max_iter", "line_search_failed"}, log["status"]
        if tol is not None:
            assert np.abs(log["position_error"]).max() < tol, name  # 0.1 mm; pseudoinverse: 0.02 mm
        elif np.abs(log["position_error"]).max() > 1e-3:
            assert "converged" not in log["status"], log["status"]


def test_ik_runs_go_through_the_closed_loop_driver(arm):
    """An IK run is the method as controller of a kinematic plant (ξ ← ξ + Δt ξ̇) with the
    task-space observer: the log rows after each step are those of a hand-written Euler loop."""
    traj, dt, _ = TRAJECTORIES["simple"]
    log = simulate_ik(PseudoinverseIK(arm, traj, dt), arm, traj, 20, dt, progress=False)
    assert log.config["loop"] == "python" and log.status == "completed" and log.steps == 20
    assert set(log["solve_status"]) == {"ok"} and log["solve_status"].dtype.kind == "U"  # a text signal
    m, q = PseudoinverseIK(arm, traj, dt), traj(0.0)
    for k in range(20):  # the reference loop
        q = q + dt * m.solve(q, k * dt).qdot
        np.testing.assert_array_equal(log["q_next"][k], q)
    np.testing.assert_array_equal(log["q"][1:], log["q_next"][:-1])  # row k: ξ(k); q_next: ξ(k+1)
    d = ik_log(log, "pseudoinverse")
    np.testing.assert_array_equal(d["t"], dt * np.arange(20) + dt)  # t_k + Δt, after the step
    r, _ = arm.pose(log["q_next"][-1])
    np.testing.assert_array_equal(d["position_error"][-1], arm.pose(traj(20 * dt))[0] - r)
    assert np.all(np.isnan(d["a2"])) and d["iterations"].dtype.kind == "i" and not d["stopped"]


class _Exploding(PseudoinverseIK):
    def solve(self, q, t):
        res = super().solve(q, t)
        if t >= 5e-3:
            res.qdot = res.qdot * np.inf
        return res


def test_ik_non_finite_rates_stop_the_run_before_the_arm_moves(arm):
    traj, dt, _ = TRAJECTORIES["simple"]
    log = run_ik(_Exploding(arm, traj, dt), arm, traj, 20, dt, progress=False)
    assert len(log["t"]) == 5 and log["stopped"].startswith("non-finite value in")
    assert np.all(np.isfinite(log["q"]))
    s = summarize(log, "simple", "pseudoinverse")
    assert s["steps"] == 5


def test_jump_detection_reports_step_and_joint():
    t = np.arange(800)
    qdot = 0.01 * np.sin(0.02 * t)[:, None] * np.ones((1, 7))
    qdot[172:, 1] += 0.5  # a jump of joint 2 at (1-based) step 173
    qdot[664:, 5] -= 0.3  # and one of joint 6 at step 665, both inside the array
    qdot[300:, 3] += 1e-4  # a step far below the joint's own rate scale: not a jump
    jumps = detect_jumps(qdot)
    assert [(j["step"], j["joint"]) for j in jumps] == [(173, 2), (665, 6)]
    assert np.allclose([j["size"] for j in jumps], [0.5, -0.3], atol=1e-3)  # the jump plus one sine step


def test_bad_inputs_raise_value_errors(arm):
    with pytest.raises(ValueError, match="kind"):
        NominalTrajectory("zigzag", (0.0,) * 7)
    with pytest.raises(ValueError, match="omega"):
        NominalTrajectory("complex", (0.1,) * 7)
    with pytest.raises(ValueError, match="orientation"):
        RHCSettings(orientation="sideways")
    with pytest.raises(ValueError, match="rate_scale"):
        JointLimitCost(rate_scale=0.0)
    traj, dt, _ = TRAJECTORIES["simple"]
    with pytest.raises(ValueError, match="steps"):
        run_ik(PseudoinverseIK(arm, traj, dt), arm, traj, 0, dt)
    with pytest.raises(ValueError, match="target"):
        PseudoinverseIK(arm, traj, dt, target="backwards")


def test_experiments_and_compare_write_outputs(tmp_path):
    import workbench as wb
    from workbench.experiments.problems import all_experiments
    assert {"arm-ik-reduced-gradient", "arm-ik-rhc"} <= set(all_experiments())
    r = wb.run_experiment("arm-ik-reduced-gradient", trajectory="simple", steps=5, jit=False, progress=False,
                          out=tmp_path / "rg")
    assert set(r.summary) == KEYS and r.summary["steps"] == 5
    assert (tmp_path / "rg" / "arm-ik-reduced-gradient-simple.png").is_file()
    s = wb.run_experiment("arm-ik-rhc", motion="stopping", relaxed=True, steps=5, jit=False, progress=False,
                          figures=False).summary
    assert set(s) == KEYS and s["scenario"] == "stopping-relaxed"
    comp = wb.compare("arm7-ik", steps=5, jit=False, progress=False, out=tmp_path / "cmp")
    summary = comp.summary
    assert set(summary["methods"]) == {"pseudoinverse", "reduced-gradient", "receding-horizon"}
    for m in summary["methods"].values():
        assert set(m) == KEYS
        assert m["solve_time_median_s"] > 0
    assert (tmp_path / "cmp" / "compare.md").is_file() and (tmp_path / "cmp" / "report.html").is_file()
    json.dumps(summary)
    with pytest.raises(ValueError, match="methods"):
        ARM7.compare(steps=2, methods=["newton"], progress=False)


def test_the_ik_compare_is_generic_a_planar_three_joint_chain():
    """workbench.experiments.ik.runs on a chain that is not the thesis arm: three z-axis joints,
    unit links, its own trajectory table and method factory. Both methods track the nominal
    pose (checked by the chain's own forward kinematics at the logged joints), and, the chain
    being non-redundant for a planar pose (J has full column rank), they find the same rates."""
    import io

    from workbench.blocks.kinematics import SerialChain
    from workbench.experiments.ik.runs import IKProblem, compare as compare_ik

    def planar():
        return SerialChain(np.array([[0, 0, 0], [0, 0, 0], [1, 1, 1]], float),
                           np.array([[0, 1, 1], [0, 0, 0], [0, 0, 0]], float), "rrr", (1.0, 0.0, 0.0, 1.0),
                           name="planar3")

    traj = NominalTrajectory("sine", (0.3, -0.2, 0.25), (2.0, 3.0, 2.5), q_start=(0.3, 0.6, 0.5))
    # the IK methods by their registered names; the chain's own joint weights as the method's setting
    problem = IKProblem("planar3-ik", planar, {"wave": (traj, 1e-2, 40)}, ("pseudoinverse", "reduced-gradient"),
                        {"link": 1.0}, default_trajectory="wave",
                        settings={"reduced-gradient": {"cost": JointLimitCost(weights=(1.0, 2.0, 1.0)), "rg": NO_JIT_RG}})
    assert isinstance(problem.make_ik_method("reduced-gradient", planar(), traj, 1e-2), ReducedGradientIK)
    assert isinstance(problem.make_ik_method("pseudoinverse", planar(), traj, 1e-2), PseudoinverseIK)
    r = compare_ik(problem, progress=False)
    assert (r.summary["problem"], r.summary["scenario"], r.summary["steps"]) == ("planar3-ik", "wave", 40)
    assert set(r.summary["methods"]) == {"pseudoinverse", "reduced-gradient"}
    assert r.artifacts["compare.md"].startswith("# planar3-ik: two IK methods, wave trajectory")
    assert set(r.figures) == {"compare-planar3-ik-wave"}
    chain = planar()
    logs = {m: np.load(io.BytesIO(r.artifacts[f"log-{m}.npz"])) for m in problem.methods}
    for m, log in logs.items():
        assert log["q"].shape == (40, 3) and set(log["status"]) <= {"ok", "converged"}, m
        miss = max(np.linalg.norm(chain.position(q) - chain.position(traj(t))) for q, t in zip(log["q"], log["t"]))
        assert miss < 1e-4, (m, miss)  # < 0.1 mm while the tool travels ≈ 0.4 m
        assert np.linalg.norm(chain.position(log["q"][-1]) - chain.position(traj(0.0))) > 0.1
    np.testing.assert_allclose(logs["reduced-gradient"]["qdot"], logs["pseudoinverse"]["qdot"], atol=1e-9)
    with pytest.raises(ValueError, match="known: pseudoinverse, reduced-gradient"):
        compare_ik(problem, methods=["receding-horizon"], progress=False)
    with pytest.raises(ValueError, match="unknown IK method.*'newton'.*known: pseudoinverse"):
        IKProblem("bad", planar, {"wave": (traj, 1e-2, 40)}, ("newton",), {}, default_trajectory="wave")
