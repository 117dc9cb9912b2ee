"""Parameter identification (thesis chapter 5): cost, PSO (5.2), baselines, identifiability,
online/offline modes and the CLI, on short noise-free runs."""
from __future__ import annotations

import json

import numpy as np
import pytest

import workbench_problems.robot3 as robot3
import workbench_problems.vdp_pso as vdp
from workbench.blocks.control import RFPT
from workbench.blocks.identification import IdentificationCost, IdentificationData, ParticleSwarm, identifiability, pso
from workbench.blocks.identification.baselines import (differential_evolution, least_squares, pyswarms_gbest,
                                                       run_baselines)
from workbench.blocks.identification.offline import data_from_log
from workbench.experiments.identification.runs import load_data, run_online, save_log


def _synthetic(model, reference, times):
    """Noise-free visited points: u from the exact inverse dynamics along the reference."""
    q, qd, qdd = map(np.array, zip(*[reference(t) for t in times]))
    p = model.parameter_values("exact")
    u = np.array([np.asarray(model.inverse_dynamics(a, b, c, p)).ravel() for a, b, c in zip(q, qd, qdd)])
    return IdentificationData.from_arrays(q, qd, u, qdd, nq=model.nq)


@pytest.fixture(scope="module")
def robot():
    model = robot3.build_model()
    data = _synthetic(model, robot3.teaching_trajectory(), np.linspace(0, 10, 200))
    cost = IdentificationCost(model, robot3.IDENTIFIED, base="approximate")
    return model, data, cost


def test_cost_zero_at_truth_and_positive_elsewhere(robot):
    model, data, cost = robot
    truth, approx = cost.theta_of("exact"), cost.theta_of("approximate")
    assert cost(truth, data) < 1e-9
    assert cost(approx, data) > 1.0
    vmodel = vdp.build_model()
    vdata = _synthetic(vmodel, vdp.nominal_trajectory("growing", 0.5), np.linspace(0, 5, 100))
    vcost = IdentificationCost(vmodel)
    assert vcost(vcost.theta_of("exact"), vdata) < 1e-9
    assert vcost(vcost.theta_of("approximate"), vdata) > 1.0


def test_swarm_evaluation_equals_per_particle_loop(robot):
    _, data, cost = robot
    thetas = cost.theta_of("exact") * np.random.default_rng(3).uniform(0.6, 1.5, (7, cost.n))
    small = data.window(length=20)
    np.testing.assert_allclose(cost.swarm(thetas, small), cost.per_particle_loop(thetas, small), rtol=1e-10)


def test_swarm_of_32_over_1000_samples_equals_per_particle_loop():
    """The large-population path (one JIT-compiled call for 32 particles × 1000 samples) gives
    the per-particle sums (its speed is measured in benchmarks/bench_identification_swarm.py)."""
    model = robot3.build_model()
    data = _synthetic(model, robot3.teaching_trajectory(), np.linspace(0, 10, 1000))
    cost = IdentificationCost(model, robot3.IDENTIFIED, base="approximate")
    thetas = cost.theta_of("exact") * np.random.default_rng(0).uniform(0.5, 2.0, (32, cost.n))
    costs = cost.swarm_callable(data)(thetas)
    assert costs.shape == (32,) and np.all(costs > 0)
    np.testing.assert_allclose(costs[[0, 31]], cost.per_particle_loop(thetas[[0, 31]], data), rtol=1e-10)


def test_thesis_pso_recovers_robot_within_two_percent(robot):
    _, data, cost = robot
    truth, approx = cost.theta_of("exact"), cost.theta_of("approximate")
    res = pso(cost.swarm_callable(data), approx * 0.5, approx * 2.0, n_particles=32, iterations=1500, c4=2.0,
              seed=0, init="vertices", estimate=approx)
    rel = np.abs(res.x - truth) / truth
    assert np.all(rel < 0.02), dict(zip(cost.names, rel))
    assert np.all(np.diff(res.history_cost) <= 0)  # the global best never gets worse
    assert res.n_evaluations == 32 * (res.iterations + 1)


def test_pso_same_seed_same_result_and_bounds(robot):
    _, data, cost = robot
    approx = cost.theta_of("approximate")
    lo, hi = approx * 0.5, approx * 2.0
    f = cost.swarm_callable(data)
    runs = [pso(f, lo, hi, iterations=40, c4=2.0, seed=7) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].history_cost, runs[1].history_cost)
    other = pso(f, lo, hi, iterations=40, c4=2.0, seed=8)
    assert not np.array_equal(other.history_cost, runs[0].history_cost)
    swarm = ParticleSwarm(lo, hi, 16, c4=2.0, seed=1, boundary="reflect")
    swarm.initialize(f)
    for _ in range(30):
        swarm.step(f)
        assert np.all(swarm.positions >= lo) and np.all(swarm.positions <= hi)


def test_vertex_initialisation_follows_fig_5_23():
    est = np.array([1.0, 2.0, 3.0])
    swarm = ParticleSwarm(est * 0.1, est * 10, 8, init="vertices", estimate=est, seed=0)
    pos = swarm.positions
    assert len({tuple(r) for r in pos}) == 8  # the 2^3 distinct vertices of one random box
    for i in range(3):
        assert len(np.unique(pos[:, i])) == 2  # each coordinate takes the box's two ends
        assert pos[:, i].min() < est[i] < pos[:, i].max()


def test_bad_input_raises_value_error(robot):
    model, data, cost = robot
    with pytest.raises(ValueError, match="theta"):
        cost(np.ones(3), data)
    with pytest.raises(ValueError, match="identified"):
        IdentificationCost(model, ["Theta1", "nope"])
    with pytest.raises(ValueError, match="qdd"):
        IdentificationData.from_arrays(data.q, data.qd, data.u, data.qdd[:, :2])
    with pytest.raises(ValueError, match="bounds"):
        ParticleSwarm([1.0, 2.0], [0.5, 3.0])
    with pytest.raises(ValueError, match="rand"):
        ParticleSwarm([0.0], [1.0], rand="sometimes")


def test_least_squares_with_exact_jacobian(robot):
    _, data, cost = robot
    truth, approx = cost.theta_of("exact"), cost.theta_of("approximate")
    r, J = cost.residuals(truth, data)
    h = 1e-6 * truth[0]
    r_plus, _ = cost.residuals(truth + np.array([h, 0, 0, 0, 0]), data)
    np.testing.assert_allclose(J[:, 0], (r_plus - r) / h, rtol=1e-4, atol=1e-6)
    res = least_squares(cost, data, approx * 0.5, approx * 2.0, approx)
    np.testing.assert_allclose(res.x, truth, rtol=1e-6)


def test_library_baselines_run_seeded_and_improve_on_the_initial_model(robot):
    """pyswarms GlobalBestPSO and scipy differential_evolution at a small size: within the box,
    the reported cost is C(x), better than the initial model's, and the same seed repeats."""
    _, data, cost = robot
    small = data.subsample(60)
    approx, truth = cost.theta_of("approximate"), cost.theta_of("exact")
    lo, hi = approx * 0.5, approx * 2.0
    start = cost(approx, small)
    runs = {"pyswarms": lambda seed: pyswarms_gbest(cost, small, lo, hi, n_particles=12, iterations=25, seed=seed),
            "de": lambda seed: differential_evolution(cost, small, lo, hi, iterations=15, popsize=6, seed=seed)}
    for name, run in runs.items():
        res, again = run(3), run(3)
        assert np.all(res.x >= lo) and np.all(res.x <= hi), name
        assert res.cost == pytest.approx(cost(res.x, small), rel=1e-12), name
        assert res.cost < start, (name, res.cost, start)
        np.testing.assert_array_equal(res.x, again.x)
        assert res.n_evaluations > 0
    assert np.all(np.diff(runs["pyswarms"](3).history_cost) <= 0)  # the global best never gets worse
    table = run_baselines(cost, small, lo, hi, approx, seed=1, n_particles=8, iterations=10, truth=truth)
    assert set(table) == {"pyswarms", "differential_evolution", "least_squares"}
    assert all(set(v["relative_errors"]) == set(cost.names) for v in table.values())
    assert max(abs(e) for e in table["least_squares"]["relative_errors"].values()) < 1e-6


def test_identifiability_short_window_is_rank_deficient():
    model = vdp.build_model()
    cost = IdentificationCost(model)
    truth = cost.theta_of("exact")
    rich = _synthetic(model, vdp.nominal_trajectory("growing", 0.5), np.linspace(0, 10, 400))
    window = _synthetic(model, vdp.nominal_trajectory("sinusoid", 0.0), 2.0 + 1e-3 * np.arange(12))
    full = identifiability(cost, truth, rich, combinations=vdp.IDENTIFICATION["combinations"])
    short = identifiability(cost, truth, window)
    assert full.rank == 4
    assert short.rank < 4 and short.relative[-1] < 1e-3 * full.relative[-1]
    # (5.1a) is linear in the four combinations: each one is felt by the data
    assert set(full.combination_sensitivity) == {"k/m", "b/m", "a²b/m", "1/m"}
    assert all(v > 0 for v in full.combination_sensitivity.values())


@pytest.mark.parametrize("rescore", [False, True])
def test_online_replacement_every_n_steps_and_reproducible(rescore):
    model = vdp.build_model()
    ref = vdp.nominal_trajectory("sinusoid", -0.5)
    kw = dict(steps=200, dt=1e-3, x0=[0.0, 0.0], Lambda=6.0, progress=False, window=12, period=30, seed=4,
              rescore=rescore)
    log, ctl = run_online(model, ref, RFPT(1e6, -1.0, 0.1 / 1e6), **kw)
    assert log.finite
    replaced = np.flatnonzero(log["model_replaced"] > 0)
    np.testing.assert_array_equal(replaced, [30, 60, 90, 120, 150, 180])
    theta = log["theta_model"]
    changes = np.flatnonzero(np.any(np.diff(theta, axis=0) != 0, axis=1)) + 1
    assert set(changes) <= set(replaced)
    np.testing.assert_array_equal(theta[0], ctl.cost.theta_of("approximate"))
    np.testing.assert_array_equal(theta[30], log["theta_best"][30])
    log2, _ = run_online(model, ref, RFPT(1e6, -1.0, 0.1 / 1e6), **kw)
    np.testing.assert_array_equal(log["q"], log2["q"])
    np.testing.assert_array_equal(log["theta_model"], log2["theta_model"])


def test_log_round_trip_gives_zero_cost_at_truth(tmp_path):
    model = vdp.build_model()
    log, ctl = run_online(model, vdp.nominal_trajectory("growing", 0.0), RFPT(1e6, -1.0, 0.1 / 1e6), steps=150,
                          dt=1e-3, x0=[0.0, 0.0], Lambda=6.0, progress=False)
    save_log(log, tmp_path / "log")
    data, path = load_data(tmp_path)
    direct = data_from_log(log)
    np.testing.assert_array_equal(data.qdd, direct.qdd)
    assert ctl.cost(ctl.cost.theta_of("exact"), data) < 1e-8
    # the saved run identified by name (the registered "vdp-pso", found by its alias "vdp" too)
    from workbench.experiments.identification.from_log import find_identifiable, identify_from_log
    assert find_identifiable("vdp").name == find_identifiable("van-der-pol").name == "vdp-pso"
    result = identify_from_log("vdp-pso", tmp_path, method="lsq", samples=150, progress=False)
    assert result.summary["cost"] < 1e-3 * result.summary["cost_at_initial_model"]


def test_experiments_and_identify_cli(tmp_path):
    from workbench.cli.main import main

    keys = {"scenario", "true_parameters", "identified", "relative_errors", "tracking_error_range"}
    ranges = {"identification", "ctc_identified", "adaptive_ctc_identified"}
    assert main(["simulate", "vdp-pso-online", "--shift", "-0.5", "--trajectory", "growing", "--c4", "2",
                 "--duration", "0.4", "--settle", "0.1", "--no-baselines", "--quiet", "--no-report",
                 "--json", str(tmp_path / "v.json")]) == 0
    v = json.loads((tmp_path / "v.json").read_text())
    assert set(v) == keys and set(v["tracking_error_range"]) == ranges
    assert len(v["tracking_error_range"]["identification"]) == 2
    out_r = tmp_path / "r3"
    assert main(["simulate", "robot3-pso-offline", "--duration", "0.5", "--iterations", "60", "--samples", "100",
                 "--no-baselines", "--no-figures", "--quiet", "--out", str(out_r),
                 "--json", str(tmp_path / "r.json")]) == 0
    r = json.loads((tmp_path / "r.json").read_text())
    assert set(r) == keys and set(r["tracking_error_range"]) == ranges
    assert np.array(r["tracking_error_range"]["ctc_identified"]).shape == (3, 2)
    assert main(["identify", "robot3", "--log", str(out_r), "--method", "lsq", "--samples", "100", "--quiet",
                 "--json", str(tmp_path / "i.json")]) == 0
    i = json.loads((tmp_path / "i.json").read_text())
    assert max(abs(x) for x in i["relative_errors"].values()) < 1e-6
    assert main(["identify", "no-such-model", "--log", str(out_r)]) == 2


def test_experiments_with_baselines_through_the_api():
    """Both experiments with their library baselines, small: the least-squares fit with the exact
    Jacobian recovers the noise-free truth; the swarm baselines beat the initial model."""
    import workbench as wb

    r3 = wb.run_experiment("robot3-pso-offline", duration=0.3, iterations=10, samples=40, particles=8,
                           progress=False, figures=False)
    details = r3.artifacts["details.json"]
    base = details["baselines"]
    assert set(base) == {"pyswarms", "differential_evolution", "least_squares"}
    assert max(abs(e) for e in base["least_squares"]["relative_errors"].values()) < 1e-6
    for name in ("pyswarms", "differential_evolution"):
        assert base[name]["cost"] < details["pso"]["cost_at_initial_model"], name
    v = wb.run_experiment("vdp-pso-online", duration=0.25, settle=0.1, progress=False, figures=False)
    fits = v.artifacts["details.json"]["offline_whole_log"]
    assert set(fits) == {"thesis_pso_c4=2", "pyswarms", "differential_evolution", "least_squares"}
    assert all(np.isfinite(f["cost"]) for f in fits.values())
    assert fits["least_squares"]["cost"] <= min(f["cost"] for f in fits.values()) + 1e-9
