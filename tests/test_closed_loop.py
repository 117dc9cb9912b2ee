"""Short closed-loop runs of every scenario (adaptive beats non-adaptive), the anti-windup
scheme under saturation, the simulation loop's failure handling, RHC fallback, logs on disk."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import workbench as wb
from workbench.experiments.problems import find_experiment
from workbench.loop.log import load_log, save_log
from workbench.metrics.closed_loop import SUMMARY_KEYS, error_metrics, rms
from workbench.loop.simulate import simulate


def options(name: str, **kw):
    return find_experiment(name).options.create(kw)


def run(name: str, out=None, figures: bool = False, **kw) -> dict:
    return wb.run_experiment(name, out=out, progress=False, figures=figures, **kw).summary


def test_furuta_adaptive_rhc_short(tmp_path):
    summary = run("furuta-adaptive-rhc", tmp_path, steps=400, compare_adaptive=True)
    assert set(summary) == {"adaptive", "non_adaptive"}
    for s in summary.values():
        assert tuple(s) == SUMMARY_KEYS
        assert s["finite"] and s["steps"] == 400 and s["failed_solves"] == 0
    a, n = summary["adaptive"], summary["non_adaptive"]
    assert all(x * 5 < y for x, y in zip(a["rms_error_optimized"], n["rms_error_optimized"]))
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    # tracking forces smaller than the heavy model's optimized forces (Fig. 3.8)
    assert all(x < y for x, y in zip(a["max_abs_force"], metrics["adaptive"]["max_abs_force_optimized"]))
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(summary))
    log = load_log(tmp_path, "log_adaptive")
    assert log.steps == 400 and log.config["experiment"] == "furuta-adaptive-rhc"
    np.testing.assert_allclose(rms(log["q_optimized"] - log["q"]), a["rms_error_optimized"])


def test_furuta_lugre_short():
    summary = run("furuta-lugre", steps=150, compare_adaptive=True, max_iter=10, jit=False)
    a, n = summary["adaptive"], summary["non_adaptive"]
    assert a["finite"] and n["finite"]
    assert all(x < y for x, y in zip(a["rms_error_optimized"], n["rms_error_optimized"]))


def test_scara_short_adaptive_tracks_the_smoothed_trajectory_better():
    scara = find_experiment("scara-heavy-rhc")
    errors = {}
    for adaptive in (True, False):
        r = scara.build_run(options("scara-heavy-rhc", steps=200, jit="off"), adaptive)
        log = simulate(r.plant, r.controller, r.steps, r.x0, progress=False)
        assert log.finite and log["solve_failed"].sum() == 0
        errors[adaptive] = rms(log["q_smoothed"] - log["q"])
    assert np.all(errors[True] < errors[False])


def test_vdp_short_adaptive_beats_ctc():
    summary = run("vdp-saturation", steps=3000, limit=False, compare_adaptive=True)
    assert summary["adaptive"]["rms_error_nominal"][0] < summary["non_adaptive"]["rms_error_nominal"][0]


def test_vdp_antiwindup_keeps_signals_bounded_and_windup_without(tmp_path):
    out, rms = {}, {}
    for key, kw in (("free", {"deformed_state": "free"}), ("clip", {"deformed_state": "clip"}),
                    ("off", {"antiwindup": False})):
        folder = tmp_path / key
        rms[key] = run("vdp-saturation", folder, steps=4000, amplitude="big", **kw)["rms_error_nominal"][0]
        out[key] = json.loads((folder / "metrics.json").read_text())["adaptive"]
    off = out["off"]
    for key in ("free", "clip"):
        on = out[key]
        # the drive saturates at the big amplitude, so the scheme engages: the integral reaches its clamp …
        assert on["max_abs_error_integral"][0] == pytest.approx(0.05, rel=1e-9)
        # … and the approximate model's input stays below q̈_max (step 3), far below the unlimited run's
        assert on["max_abs_qdd_model_input"][0] < 1e3 < off["max_abs_qdd_model_input"][0] / 2
        assert rms[key] < rms["off"]  # measured: 1.07 (free) / 0.99 (clip) against 1.19 m without the scheme
    # without the scheme the integral winds up far beyond the clamp
    assert off["max_abs_error_integral"][0] > 5 * 0.05
    # step 3 as printed limits the model's input only: the iteration's own q̈^Def winds up (≈ 2400) …
    assert out["free"]["max_abs_qdd_deformed"][0] > 2e3
    # … the clip reading holds it at q̈_max
    assert out["clip"]["max_abs_qdd_deformed"][0] == pytest.approx(1e3)


class _NaNController:
    def __init__(self, at: int):
        self.at = at

    def reset(self):
        self.k = 0

    def step(self, t, m):
        self.k += 1
        value = np.nan if self.k > self.at else 0.0
        return np.array([0.0]), {"probe": value}


def test_non_finite_signal_stops_and_keeps_the_log():
    from workbench_problems.vdp import make_model
    from workbench.blocks.plant import Plant
    plant = Plant(make_model(), 1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        log = simulate(plant, _NaNController(7), 20, [0.1, 0.0], progress=False)
    assert log.status == "stopped" and log.steps == 7
    assert log.stop["step"] == 7 and log.stop["signal"] == "probe"
    assert np.isclose(log.stop["time"], 7e-3)
    assert np.all(np.isfinite(log["q"]))


def test_rhc_failed_solve_is_logged_and_replaced_by_shifted_solution():
    from workbench_problems.furuta import build, nominal
    from workbench.loop.rhc import RecedingHorizon
    prob = build()
    rhc = RecedingHorizon(prob)
    rhc.reset(prob.start_state(0.0, nominal))
    first = rhc.step(0.0)
    U_prev = rhc.U.copy()
    real_solve = rhc._solve

    def broken(w0, p):
        raise RuntimeError("solver crashed")

    rhc._solve = broken
    second = rhc.step(prob.dt)
    assert second.failed and "solver crashed" in second.message and rhc.failed_solves == 1
    np.testing.assert_allclose(rhc.U, np.concatenate([U_prev[:, 1:], U_prev[:, -1:]], axis=1))
    np.testing.assert_allclose(second.q_opt, first.x_next[:2])
    rhc._solve = real_solve
    assert not rhc.step(2 * prob.dt).failed


def test_same_seed_same_log(tmp_path):
    from workbench_problems.vdp import make_run
    from workbench.blocks.sensors import NoiseModel, Sensor
    logs = []
    for _ in range(2):
        r = make_run(options("vdp-saturation", steps=300, limit=False), True)
        sensor = Sensor(NoiseModel("uniform", 1e-3), r.steps, seed=3)
        logs.append(simulate(r.plant, r.controller, r.steps, r.x0, sensor=sensor, progress=False))
    for name in logs[0].signals:
        np.testing.assert_array_equal(logs[0][name], logs[1][name])
    assert not np.array_equal(logs[0]["q_measured"], logs[0]["q"])
    save_log(logs[0], tmp_path, "noisy")
    back = load_log(tmp_path, "noisy")
    np.testing.assert_array_equal(back["q"], logs[0]["q"])
    assert back.coordinates == ("q",)
    m = error_metrics(back["q_nominal"] - back["q"], back.time, skip=0.1)
    assert set(m) == {"rms", "mae", "mse", "min", "max"}


class _PD:
    """u = −(2q + q̇); signals: the error, a text label and, from step ``extra_from`` on, one more."""

    def __init__(self, extra_from: int | None = None, clash: bool = False):
        self.extra_from, self.clash = extra_from, clash

    def reset(self):
        self.k = 0

    def step(self, t, m):
        u = -(2.0 * m.q + m.qd)
        sig = {"e": -m.q, "mode": "pd" if self.k < 5 else "pd-late"}
        if self.clash:
            sig["q"] = m.q  # clashes with the driver's "q": logged as ctrl_q, general path
        if self.extra_from is not None and self.k >= self.extra_from:
            sig["late"] = 1.0
        self.k += 1
        return u, sig


def _vdp_plant():
    from workbench_problems.vdp import make_model
    from workbench.blocks.plant import Plant
    return Plant(make_model(), 1e-3)


def test_driver_in_place_and_general_paths_log_the_same_rows(tmp_path):
    """The block layout of the first row (in place) and the by-name path give the same log; a
    signal appearing later gets NaN before; text signals are kept; the observer measures after
    the step; the callback sees each row."""
    seen_rows = []
    base = simulate(_vdp_plant(), _PD(), 12, [0.5, 0.0], progress=False,
                    observer=lambda k, t, plant: {"x_after": plant.x, "t_after": t},
                    callback=lambda k, row: seen_rows.append((k, float(row["e"][0]), row["mode"])))
    general = simulate(_vdp_plant(), _PD(clash=True), 12, [0.5, 0.0], progress=False,
                       observer=lambda k, t, plant: {"x_after": plant.x, "t_after": t})
    late = simulate(_vdp_plant(), _PD(extra_from=4), 12, [0.5, 0.0], progress=False)
    assert base.status == general.status == late.status == "completed"
    for name, arr in base.signals.items():
        np.testing.assert_array_equal(general[name], arr, err_msg=name)
        if name in late.signals:
            np.testing.assert_array_equal(late[name], arr, err_msg=name)
    np.testing.assert_array_equal(general["ctrl_q"], base["q"])
    assert list(base["mode"]) == ["pd"] * 5 + ["pd-late"] * 7 and base["mode"].dtype.kind == "U"
    assert np.all(np.isnan(late["late"][:4])) and np.all(late["late"][4:] == 1.0)
    np.testing.assert_array_equal(base["x_after"][:-1, 0], base["q"][1:, 0])  # after step k = state at k+1
    np.testing.assert_array_equal(base["t_after"], base.time + 1e-3)
    assert [r[0] for r in seen_rows] == list(range(12)) and seen_rows[7][2] == "pd-late"
    assert [r[1] for r in seen_rows] == base["e"][:, 0].tolist()
    assert base.config["loop"] == "python" and "loop_fallback" not in base.config
    save_log(base, tmp_path, "pd")  # text signals and the table's units survive the netCDF file
    back = load_log(tmp_path, "pd")
    np.testing.assert_array_equal(back["mode"], base["mode"])
    import xarray as xr
    with xr.open_dataset(tmp_path / "pd.nc") as ds:
        assert ds["qdd_real"].attrs["units"] == "[q]/s²" and "realized acceleration" in ds["qdd_real"].attrs["long_name"]


class _Raises:
    def __init__(self, at):
        self.at = at

    def __call__(self, k, *args):
        if k == self.at:
            raise RuntimeError("boom")
        return {}


def test_driver_stops_on_plant_observer_and_divergence_with_their_names():
    class BadPlant:
        """A plant whose step raises at k = 3."""

        def __init__(self):
            self.inner = _vdp_plant()
            self.k = 0

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def reset(self, x0):
            self.k = 0
            return self.inner.reset(x0)

        def step(self, u):
            self.k += 1
            if self.k == 4:
                raise RuntimeError("actuator fault")
            return self.inner.step(u)

    class Big(_PD):
        def step(self, t, m):
            u, sig = super().step(t, m)
            return (u * 1e15 if t > 4e-3 else u), sig

    with pytest.warns(RuntimeWarning, match="simulation stopped"):
        a = simulate(BadPlant(), _PD(), 10, [0.5, 0.0], progress=False)
        b = simulate(_vdp_plant(), _PD(), 10, [0.5, 0.0], progress=False, observer=_Raises(6))
        c = simulate(_vdp_plant(), Big(), 10, [0.5, 0.0], progress=False)
    assert (a.steps, a.stop["signal"], a.stop["reason"]) == (3, "plant", "RuntimeError: actuator fault")
    assert (b.steps, b.stop["signal"], b.stop["reason"]) == (6, "observer", "RuntimeError: boom")
    assert (c.steps, c.stop["signal"], c.stop["reason"]) == (5, "force_command", "diverged (|value| > 1e+12)")
    assert np.all(np.abs(c["force_applied"]) < 1e3)  # the diverged force never reached the plant


def test_divergence_limit_is_exact_for_many_large_values():
    """30 signals of 0.9·limit each: Σv² exceeds limit², yet no value exceeds the limit — the run
    goes on; one value of 1.1·limit stops it, named."""
    class Large(_PD):
        def __init__(self, factor):
            super().__init__()
            self.factor = factor

        def step(self, t, m):
            u, sig = super().step(t, m)
            sig["large"] = np.full(30, 0.9e12)
            if t > 2e-3:
                sig["large"][7] = self.factor * 1e12
            return u, sig
    ok = simulate(_vdp_plant(), Large(0.95), 6, [0.5, 0.0], progress=False)
    assert ok.status == "completed" and ok.steps == 6
    with pytest.warns(RuntimeWarning, match="simulation stopped"):
        bad = simulate(_vdp_plant(), Large(1.1), 6, [0.5, 0.0], progress=False)
    assert (bad.steps, bad.stop["signal"], bad.stop["reason"]) == (3, "large", "diverged (|value| > 1e+12)")


def test_bad_input_raises_value_error():
    from workbench_problems.vdp import make_model
    from workbench.blocks.plant import Plant
    plant = Plant(make_model(), 1e-3)
    with pytest.raises(ValueError, match="steps"):
        simulate(plant, _NaNController(1), 0, [0.0, 0.0], progress=False)
    with pytest.raises(ValueError, match="divergence_limit"):
        simulate(plant, _NaNController(1), 5, [0.0, 0.0], progress=False, divergence_limit=float("inf"))
    with pytest.raises(ValueError, match="observer"):
        simulate(plant, _NaNController(1), 5, [0.0, 0.0], progress=False, observer="pose")
    with pytest.raises(ValueError, match="stepper"):
        simulate(plant, _NaNController(1), 5, [0.0, 0.0], progress=False, stepper="compiled")
    with pytest.raises(ValueError, match="x0"):
        plant.reset([0.0])
    with pytest.raises(ValueError, match="amplitude"):
        run("vdp-saturation", amplitude="huge", steps=5)


@pytest.mark.parametrize("formulation,solver", [("constrained", "ipopt"), ("single-constraint", "reduced-gradient"),
                                                ("embedded", "gradient-newton")])
def test_receding_horizon_runs_every_formulation_and_they_agree(formulation, solver):
    """RecedingHorizon works with any formulation (the warm start maps controls to each one's
    decision vector); constrained/IPOPT and embedded/Newton follow the same optimised path."""
    from workbench_problems.furuta import build
    from workbench.loop.rhc import RecedingHorizon
    problem = build()
    opts = {"a1": 0.5, "eps": 1e-10, "a2": 1e-6, "adaptive_step": True, "a2_min": 1e-12, "a2_max": 1e-3,
            "max_iter": 20} if solver == "reduced-gradient" else {}
    rhc = RecedingHorizon(problem, formulation, solver, opts)
    rhc.reset(problem.start_state())
    steps = [rhc.step(k * problem.dt) for k in range(5)]
    xs = [np.array(s.x_next, copy=True) for s in steps]
    assert all(np.all(np.isfinite(x)) for x in xs)
    ref = RecedingHorizon(problem, "embedded", "gradient-newton")
    ref.reset(problem.start_state())
    exact = [np.array(ref.step(k * problem.dt).x_next, copy=True) for k in range(5)]
    if formulation != "single-constraint":
        for x, e in zip(xs, exact):
            np.testing.assert_allclose(x, e, atol=1e-9)
    else:
        # the single-constraint reduced gradient does not converge in 20 iterations here: every
        # such step is reported as not converged (never counted as a solve), and the path it
        # follows stays near the exact one (it moves towards the optimum, 7e-5 rad after 5 steps)
        for s, x, e in zip(steps, xs, exact):
            if s.converged:  # a converged step is at the optimum like the others
                np.testing.assert_allclose(x, e, atol=1e-9)
            else:
                assert s.status == "max_iter" and np.max(np.abs(x - e)) < 1e-3
