"""Chapter 4: noise models, the three filters, the UKF wrapper, the closed loop and the study runner."""
from __future__ import annotations

import math

import numpy as np
import pytest

from workbench_problems.vdp_noise import CONTROLLERS, FILTERS_VS_UKF, NoiseCase, build_drag_model, build_vdp_model
from workbench.blocks.filters import ThirdOrderLowPass
from workbench.blocks.filters.affine import AffineWindowCascade, line_end_weights
from workbench.blocks.filters.ukf import UKF_CONFIGS, UKFEstimator
from workbench.blocks.sensors import NoiseModel, Sensor, noise_sequence


# ---------------------------------------------------------------- noise models
@pytest.mark.parametrize("kind", ["uniform", "gaussian", "logistic"])
def test_noise_has_zero_mean_and_the_amplitude_as_standard_deviation(kind):
    noise = NoiseModel(kind, 1e-4)
    seq = noise_sequence(noise, 200_000, seed=1)
    assert abs(seq.mean()) < 5 * 1e-4 / math.sqrt(seq.size)
    assert seq.std() == pytest.approx(1e-4, rel=0.01)
    assert noise.std == pytest.approx(1e-4)


def test_parameter_reading_uses_the_distributions_own_parameter():
    uniform = noise_sequence(NoiseModel("uniform", 6e-3, "parameter"), 100_000, seed=2)
    assert uniform.max() <= 3e-3 and uniform.min() >= -3e-3  # N_A·(0.5 − U[0,1]) ∈ ±N_A/2
    assert uniform.std() == pytest.approx(6e-3 / math.sqrt(12), rel=0.01)
    logistic = NoiseModel("logistic", 1e-4, "parameter")
    assert logistic.std == pytest.approx(1e-4 * math.pi / math.sqrt(3))
    assert noise_sequence(logistic, 200_000, seed=3).std() == pytest.approx(logistic.std, rel=0.02)


def test_same_seed_same_noise_other_seed_other_noise():
    noise = NoiseModel("gaussian", 1e-5)
    a, b, c = (Sensor(noise, 500, seed=s).sequence for s in (7, 7, 8))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.allclose(Sensor(noise, 500, 7).measure(3, [0.25]), 0.25 + a[3])


def test_bad_noise_input_names_the_field():
    with pytest.raises(ValueError, match="noise"):
        NoiseModel("pink", 1.0)
    with pytest.raises(ValueError, match="amplitude"):
        NoiseModel("gaussian", -1.0)
    with pytest.raises(ValueError, match="scale_reading"):
        NoiseModel("gaussian", 1.0, "variance")


# ---------------------------------------------------------------- third-order low pass (4.1)
def _sine_gain(filt, omega: float, dt: float, periods: int = 200) -> float:
    n = int(periods * 2 * math.pi / omega / dt)
    t = np.arange(n) * dt
    y = np.array([filt.step(math.sin(omega * ti))[0][0] for ti in t])
    tail = y[3 * n // 4:]  # the onset transient ∝ (λt)² e^(−λt) has died out
    return 0.5 * (tail.max() - tail.min())


def test_lowpass_unit_dc_gain_third_order_rolloff_and_lag():
    lam, dt = 250.0, 1e-4
    filt = ThirdOrderLowPass(lam, dt, method="exact")
    for _ in range(5000):
        y, _, _ = filt.step(0.3)
    assert y[0] == pytest.approx(0.3, rel=1e-9)
    g10 = _sine_gain(ThirdOrderLowPass(lam, dt, method="exact"), 10 * lam, dt)
    g20 = _sine_gain(ThirdOrderLowPass(lam, dt, method="exact"), 20 * lam, dt)
    assert g10 == pytest.approx(1 / (1 + 10**2) ** 1.5, rel=0.05)   # |H| = (1 + (ω/λ)²)^(−3/2)
    assert g10 / g20 == pytest.approx(8.0, rel=0.05)                # ∝ ω⁻³
    # a ramp comes out delayed by 3/λ (= 12 ms at λ = 250), plus the zero-order hold's half step
    filt = ThirdOrderLowPass(lam, dt, method="exact")
    t = np.arange(20000) * dt
    out = np.array([filt.step(ti)[0][0] for ti in t])
    assert t[-1] + dt - out[-1] == pytest.approx(3 / lam + dt / 2, rel=1e-6)


# ---------------------------------------------------------------- affine moving window (§4.2)
def test_affine_window_is_exact_on_a_straight_line():
    dt = 1e-3
    filt = AffineWindowCascade(30, dt, prefill=False)
    for k in range(200):
        q, qd, qdd = filt.step(0.1 + 0.7 * k * dt)
    assert q[0] == pytest.approx(0.1 + 0.7 * 199 * dt, abs=1e-12)
    assert qd[0] == pytest.approx(0.7, abs=1e-9)
    assert qdd[0] == pytest.approx(0.0, abs=1e-6)


def test_affine_window_unit_dc_gain_noise_reduction_and_high_frequency_attenuation():
    filt = AffineWindowCascade(30, 1e-3)
    for _ in range(200):
        q, qd, _ = filt.step(0.42)
    assert q[0] == pytest.approx(0.42) and qd[0] == pytest.approx(0.0, abs=1e-9)
    # white noise: the end-point variance of a least-squares line over n samples is σ²·Σw²
    n = 31
    w = line_end_weights(n)
    assert np.sum(w**2) == pytest.approx((4 * n - 2) / (n * (n + 1)))
    noise = np.random.default_rng(0).normal(0, 1e-3, 20000)
    filt = AffineWindowCascade(30, 1e-3)
    out = np.array([filt.step(v)[0][0] for v in noise])[100:]
    assert out.std() == pytest.approx(1e-3 * math.sqrt(np.sum(w**2)), rel=0.05)
    # a sine with 5 periods in the window is attenuated to below a quarter
    omega = 5 * 2 * math.pi / (n * 1e-3)
    filt = AffineWindowCascade(30, 1e-3)
    y = np.array([filt.step(math.sin(omega * k * 1e-3))[0][0] for k in range(3000)])[500:]
    assert 0.5 * (y.max() - y.min()) < 0.25


def test_affine_window_rejects_bad_input():
    with pytest.raises(ValueError, match="window"):
        AffineWindowCascade(0)
    with pytest.raises(ValueError, match="levels"):
        AffineWindowCascade(30, levels=4)


# ---------------------------------------------------------------- UKF (FilterPy) wrapper
def _open_loop(model, steps=3000, dt=1e-3):
    """Exact-model Euler roll-out under the exact inverse dynamics of 0.5 sin 2t + 0.08."""
    p = model.parameter_values("exact")
    x, xs, us = np.array([0.08, 1.0]), [], []
    for k in range(steps):
        t = k * dt
        u = float(model.inverse_dynamics(0.5 * math.sin(2 * t) + 0.08, math.cos(2 * t), -2 * math.sin(2 * t), p))
        xs.append(x.copy())
        us.append(u)
        x = np.asarray(model.euler_step(x, u, p, dt)).reshape(2)
    return np.array(xs), np.array(us)


def test_ukf_recovers_a_noise_free_trajectory():
    model = build_vdp_model()
    xs, us = _open_loop(model)
    est = UKFEstimator(model, "ukf-standard", 1e-3, variant="exact", noise_std=0.0, sigma_a=1.0)
    est.reset(xs[0, 0], xs[0, 1])
    out = np.array([np.concatenate(est.step(xs[k, 0], us[k - 1] if k else 0.0)[:2]) for k in range(len(xs))])
    assert np.max(np.abs(out[500:, 0] - xs[500:, 0])) < 1e-6
    assert np.max(np.abs(out[500:, 1] - xs[500:, 1])) < 1e-2
    assert est.failures == 0 and est.resets == 0
    # the thesis' 2-vector reading also tracks the state with its approximate model
    est = UKFEstimator(model, "ukf-thesis-2z", 1e-3, variant="approximate")
    est.reset(xs[0, 0], xs[0, 1])
    out = np.array([est.step(xs[k, 0], us[k - 1] if k else 0.0)[0][0] for k in range(len(xs))])
    assert np.max(np.abs(out[500:] - xs[500:, 0])) < 1e-3


def test_ukf_cholesky_failures_are_caught_counted_and_repaired():
    model = build_vdp_model()
    for repair in (False, True):
        est = UKFEstimator(model, "ukf-thesis", 1e-3, repair=repair)
        est.reset(0.1, 0.0)
        est.ukf.P = np.array([[1e-6, 2e-6], [2e-6, 1e-6]])  # symmetric, indefinite
        q, qd, qdd = est.step(0.1, 0.0)
        assert est.failures >= 1
        assert np.all(np.isfinite(np.concatenate([q, qd, qdd])))
        rep = est.report()
        assert rep["cholesky_failures"] == est.failures
        assert (rep["resets"] >= 1) if not repair else (rep["cholesky_repairs"] >= 1 or rep["resets"] >= 1)


def test_ukf_configurations_follow_table_4_2_and_its_two_readings():
    assert UKF_CONFIGS["ukf-thesis"].alpha == 1e-2 and UKF_CONFIGS["ukf-thesis"].beta == 1e-3
    model = build_vdp_model()
    scalar = UKFEstimator(model, "ukf-thesis")
    two = UKFEstimator(model, "ukf-thesis-2z")
    standard = UKFEstimator(model, "ukf-standard", noise_std=1e-4, sigma_a=2.0)
    assert scalar.ukf.R.shape == (1, 1) and scalar.ukf.R[0, 0] == 1e-2
    assert np.allclose(np.diag(two.ukf.R), [1e-2, 1e-3])           # z = [q̇, q]
    assert np.allclose(np.diag(scalar.ukf.Q), [1e-3, 1e-1])        # x = [q, q̇] ← thesis [q̇, q]
    assert standard.ukf.R[0, 0] == pytest.approx(1e-8)            # the actual noise variance
    # the standard configuration's process noise: piecewise-constant white acceleration of
    # variance σ_a² (σ_a = 2 here, so a standard deviation used as a variance is off by 2×)
    dt, var = standard.dt, 2.0**2
    assert np.allclose(standard.ukf.Q, var * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]]), rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="config"):
        UKFEstimator(model, "ukf-nonsense")


# ---------------------------------------------------------------- models
def test_models_of_chapter_4():
    vdp = build_vdp_model()
    p = vdp.parameter_values("exact")
    # (4.21): m q̈ + b(q² − a²) q̇ + k q = u
    assert float(vdp.inverse_dynamics(0.2, 0.3, 0.4, p)) == pytest.approx(1.0 * 0.4 + 0.6 * (0.04 - 2.25) * 0.3 + 100 * 0.2)
    assert vdp.parameter_dict("approximate") == {"m": 1.3, "k": 120.0, "b": 0.8, "a": 1.7}
    drag = build_drag_model("units")
    pd = drag.parameter_values("exact")
    expected = 20 * 0.4 + 100 * 0.2 + 3.0 * (-0.3) + 2.5 * (0.04 - 2.25) * (-0.3) - 6.0 * 0.09
    assert float(drag.inverse_dynamics(0.2, -0.3, 0.4, pd)) == pytest.approx(expected)
    printed = build_drag_model("as-printed")
    expected = 20 * 0.4 + 100 * 0.2 + 3.0 * (0.04 - 2.5) * (-0.3) - 6.0 * 0.09
    assert float(printed.inverse_dynamics(0.2, -0.3, 0.4, printed.parameter_values("exact"))) == pytest.approx(expected)


# ---------------------------------------------------------------- closed loop and study
SHORT = {"system": "vdp", "t_end": 1.0, "transient": 0.5}
run_case = FILTERS_VS_UKF.run_case  # a case dict → the study's stored result (typed, wired, run, judged)


def test_same_seed_same_result_and_paired_noise():
    case = {**SHORT, "method": "fpi-2", "noise": "logistic", "amplitude": 1e-4, "seed": 4}
    a, b = run_case(case, keep_log=True), run_case(case, keep_log=True)
    assert a["metrics"] == b["metrics"] and not a["diverged"]
    c = run_case({**case, "seed": 5})
    assert c["metrics"]["estimate"]["mae_qd"] != a["metrics"]["estimate"]["mae_qd"]
    # a different method under the same seed sees the identical noise realisation
    u = run_case({**case, "method": "ukf-thesis-2z"}, keep_log=True)
    na = a["log"]["q_measured"] - a["log"]["q"]
    nu = u["log"]["q_measured"] - u["log"]["q"]
    assert np.allclose(na, nu, atol=1e-15)


def test_fpi1_divergence_from_rest_is_reported_and_warmup_avoids_it():
    case = {**SHORT, "t_end": 1.6, "method": "fpi-1", "noise": "none", "amplitude": 0.0, "seed": 0}
    res = run_case(case)
    assert res["diverged"] and "stopped" in res["divergence"]
    warm = run_case({**case, "method": "fpi-1-warmup"})
    assert not warm["diverged"] and warm["metrics"]["true"]["max_abs_q"] < 0.05


def test_study_resumes_without_recomputing(tmp_path):
    from workbench.experiments.grid.study import find_study, run_study
    from workbench.report.figures.data import ResultData
    from workbench.report.figures.registry import draw_figures
    study = find_study("vdp-filters-vs-ukf")
    assert study.figures == ("condition-errors",) and study.run_case is not None
    opts = {"t_end": 0.6, "transient": 0.3, "trace_every": 50}
    kw = dict(methods=["fpi-2", "fpi-1-warmup"], conditions=["gaussian 1e-5"], seeds=2, workers=1,
              options=opts, progress=False)
    first = run_study(study, tmp_path, **kw)
    again = run_study(study, tmp_path, **kw)
    assert first["computed"] == 4 and again["computed"] == 0 and again["reused"] == 4
    assert first["rows"] == again["rows"]
    assert {r["error_on"] for r in first["rows"]} == {"true", "estimate"}
    assert (tmp_path / "study.md").exists() and (tmp_path / "study.json").exists()
    assert first["figures"] == ["condition-errors"] and not list(tmp_path.glob("*.png"))  # drawn by the report
    assert set(CONTROLLERS) >= set(study.methods)
    # a changed case option is a different case: recomputed, the old files stay
    other = run_study(study, tmp_path, **{**kw, "options": {**opts, "t_end": 0.7}, "seeds": 1})
    assert other["computed"] == 2 and len(list((tmp_path / "runs").glob("*.json"))) == 6
    # the figure set, drawn from the stored runs of the first grid: one figure per condition, first
    # seed only, four panels with one curve per controller
    figs = draw_figures(study.figures, ResultData(first, folder=tmp_path))
    assert list(figs) == ["errors-gaussian_1e-5"]
    axes = figs["errors-gaussian_1e-5"].axes
    assert len(axes) == 4 and [len(ax.lines) for ax in axes] == [2, 2, 2, 3]  # + the nominal phase curve


# ---------------------------------------------------------------- blocks chosen by name
def test_filters_are_chosen_by_name_with_checked_options():
    from workbench.blocks.filters import FILTERS, FilterLoop, make_filter
    from workbench.blocks.filters.affine import AffineWindowCascade
    from workbench.blocks.filters.ukf_filter import UKFFilter
    from workbench.blocks.plant import Plant

    assert set(FILTERS.names()) >= {"affine", "lowpass", "ukf", "none"}
    model = build_vdp_model()
    loop = FilterLoop(1e-3, 100, Plant(model, 1e-3, "exact", x0=[0.0, 0.0]), model, 1e-4)
    assert make_filter("none", loop) is None
    affine = make_filter("affine", loop, window=12)
    assert isinstance(affine, AffineWindowCascade) and affine.window == 12
    assert isinstance(make_filter("lowpass", loop, Lambda_filt=100.0), ThirdOrderLowPass)
    ukf = make_filter("ukf", loop, config="ukf-thesis", repair=True)
    assert isinstance(ukf, UKFFilter) and ukf.diagnostics()["failures"] == 0
    assert ukf.config()["config"]["name"] == "ukf-thesis"
    with pytest.raises(ValueError, match="filter 'kalman'.*known: affine"):
        make_filter("kalman", loop)
    with pytest.raises(ValueError, match="window"):
        make_filter("lowpass", loop, window=3)
    with pytest.raises(ValueError, match="reference"):  # Q from the model error needs the nominal motion
        make_filter("ukf", loop, config="ukf-standard")


def test_controllers_build_their_blocks_and_a_case_may_override_the_filter_options():
    from workbench.blocks.control import NoDeformation, RFPT, WarmupTracking
    from workbench_problems.vdp_noise.controllers import build_loop

    def loop_of(case: dict):
        return build_loop(NoiseCase.create(case))

    case = {**SHORT, "noise": "none", "amplitude": 0.0, "seed": 0}
    loop = loop_of({**case, "method": "fpi-2", "Lambda_filt": 100.0, "window": 7})  # window: not a low-pass option
    assert isinstance(loop.filter, ThirdOrderLowPass) and loop.filter.Lambda == 100.0
    assert isinstance(loop.controller, WarmupTracking) and isinstance(loop.controller.tracker.deformation, RFPT)
    ukf = loop_of({**case, "method": "ukf-thesis", "ukf_discretisation": "symplectic"})
    assert ukf.filter.estimator.discretisation == "symplectic"
    assert isinstance(ukf.controller.tracker.deformation, NoDeformation) and ukf.steps == 1000
    assert loop_of({**case, "method": "fpi-1-warmup"}).controller.warmup == 0.5
    assert loop_of({**case, "method": "fpi-1-warmup", "warmup": 0.25}).controller.warmup == 0.25
    with pytest.raises(ValueError, match="method"):
        loop_of({**case, "method": "fpi-3"})
    with pytest.raises(ValueError, match="system"):
        loop_of({**case, "method": "fpi-2", "system": "pendulum"})


def test_a_case_is_typed_and_a_misspelt_key_is_refused_not_defaulted():
    """A study stores its cases as dicts; made typed, every value is checked and a key that is
    not a case key (a typo) is a ValueError naming it and the known keys — before any run."""
    case = {**SHORT, "method": "fpi-2", "noise": "gaussian", "amplitude": 1e-4, "seed": 1}
    typed = NoiseCase.create(case)
    assert (typed.method, typed.seed, typed.t_end, typed.transient, typed.omega) == ("fpi-2", 1, 1.0, 0.5, 2.0)
    assert typed.Lambda is None and typed.window is None  # not given: the method's own value
    with pytest.raises(ValueError, match=r"omgea: not a case key of NoiseCase \(did you mean 'omega'\?\); known: .*"
                                         r"Lambda.*omega.*seed"):
        NoiseCase.create({**case, "omgea": 3.0})
    with pytest.raises(ValueError, match="omgea: not a case key"):
        run_case({**case, "omgea": 3.0})  # the study's run refuses it too, it does not run at omega = 2
    with pytest.raises(ValueError, match="amplitude: must be ≥ 0"):
        NoiseCase.create({**case, "amplitude": -1e-4})
    with pytest.raises(ValueError, match="seed: expected an integer"):
        NoiseCase.create({**case, "seed": 1.5})
    with pytest.raises(ValueError, match="method: a value is required"):
        NoiseCase.create({k: v for k, v in case.items() if k != "method"})
    with pytest.raises(ValueError, match="method: a value is required"):
        NoiseCase.create({**case, "method": None})


# ---------------------------------------------------------------- verdicts on the thesis' claims
def _summary(values: dict, conditions=("no noise", "gaussian 1e-4", "logistic 1e-4")) -> dict:
    """A study summary whose aggregate holds ``values[(condition, method)] = (mae_q, mse_q, mae_qd, mse_qd)``."""
    agg: dict = {}
    for (cond, method), vals in values.items():
        cell = {"runs": 1, "diverged": 0, "filter_failures": 0,
                **{k: {"mean": v, "std": 0.0, "min": v, "max": v, "n": 1}
                   for k, v in zip(("mae_q", "mse_q", "mae_qd", "mse_qd"), vals)}}
        for err in ("true", "estimate"):
            agg.setdefault(err, {}).setdefault(cond, {})[method] = cell
    return {"methods": sorted({m for _, m in values}), "conditions": list(conditions), "aggregate": agg}


def verdicts(summary: dict) -> list[dict]:
    from workbench.experiments.grid.claims import judge_claims
    from workbench_problems.vdp_noise import CLAIMS
    return judge_claims(CLAIMS, summary)


def test_chapter4_verdicts_follow_the_numbers_with_a_five_percent_margin():
    from workbench_problems.vdp_noise import CLAIM_TEXTS as CLAIMS

    thesis_like = {  # the thesis' pattern: UKF best without noise, FPI-2 best with noise, UKF q̇ error grows most
        ("no noise", "fpi-1"): (3e-3, 1e-5, 1e-2, 2e-4), ("no noise", "fpi-2"): (7e-4, 6e-7, 3e-3, 1e-5),
        ("no noise", "ukf-thesis"): (3e-4, 1e-7, 3e-3, 1e-5),
        ("gaussian 1e-4", "fpi-1"): (4e-3, 2e-5, 1.4e-2, 3e-4), ("gaussian 1e-4", "fpi-2"): (7e-4, 6e-7, 5e-3, 4e-5),
        ("gaussian 1e-4", "ukf-thesis"): (2e-3, 7e-6, 6e-2, 7e-3),
        ("logistic 1e-4", "fpi-1"): (4e-3, 2e-5, 1.6e-2, 4e-4), ("logistic 1e-4", "fpi-2"): (7e-4, 6e-7, 8e-3, 1e-4),
        ("logistic 1e-4", "ukf-thesis"): (3e-3, 2e-5, 1.7e-1, 4e-2),
    }
    out = verdicts(_summary(thesis_like))
    assert len(out) == 6 and all(v["holds"] is True for v in out), out
    assert [v["claim"] for v in out[:3]] == [CLAIMS[1], CLAIMS[2], CLAIMS[3]]
    assert out[0]["reason"].startswith("ukf-thesis: MAE 0.0003, MSE 1e-07; fpi-1: MAE 0.003")
    # a UKF only 4 % better than FPI-2 without noise is a tie: claim 1 does not hold
    tie = {**thesis_like, ("no noise", "ukf-thesis"): (7e-4 / 1.04, 6e-7 / 1.04, 3e-3, 1e-5)}
    assert verdicts(_summary(tie))[0]["holds"] is False
    # FPI-1 missing: FPI-1 is left out of the comparisons, a missing FPI-2 makes claim 2 n/a
    no_fpi1 = {k: v for k, v in thesis_like.items() if k[1] != "fpi-1"}
    assert verdicts(_summary(no_fpi1))[0]["holds"] is True
    no_fpi2 = {k: v for k, v in thesis_like.items() if k[1] != "fpi-2"}
    assert [v["holds"] for v in verdicts(_summary(no_fpi2))[:3]] == [True, None, True]


def test_affine_verdicts_expect_adaptivity_to_win_except_for_very_slow_motion():
    from workbench.experiments.grid.claims import judge_claims
    from workbench_problems.vdp_noise import AFFINE_CLAIMS

    def affine_verdicts(summary):
        return judge_claims(AFFINE_CLAIMS, summary)

    values = {("fast: uniform", "affine-adaptive"): (1e-3, 1e-6, 0, 0), ("fast: uniform", "affine-pid"): (2e-3, 4e-6, 0, 0),
              ("very-slow: uniform", "affine-adaptive"): (1e-3, 1e-6, 0, 0),
              ("very-slow: uniform", "affine-pid"): (2e-3, 4e-6, 0, 0)}
    out = affine_verdicts(_summary(values, ("fast: uniform", "very-slow: uniform")))
    assert [(v["claim"], v["holds"]) for v in out[:2]] == [("fast: uniform: affine-adaptive better", True),
                                                           ("very-slow: uniform: affine-pid better", False)]
    assert out[0]["reason"] == "affine-adaptive: MAE 0.001, MSE 1e-06; affine-pid: MAE 0.002, MSE 4e-06"


def test_lowpass_step_response_is_the_closed_form_of_a_triple_pole():
    """(Λ + d/dt)³ y = Λ³ u from rest, u = 1: y(t) = 1 − e^{−Λt} (1 + Λt + (Λt)²/2), ẏ = Λ³ t² e^{−Λt}/2
    (the exact discretisation matches it at every sample; explicit Euler to first order in Δt)."""
    lam, dt, n = 50.0, 1e-3, 200
    t = dt * np.arange(1, n + 1)
    y_true = 1 - np.exp(-lam * t) * (1 + lam * t + (lam * t) ** 2 / 2)
    yd_true = lam ** 3 * t ** 2 * np.exp(-lam * t) / 2
    exact = ThirdOrderLowPass(lam, dt, method="exact")
    out = np.array([exact.step(1.0)[:2] for _ in range(n)])[:, :, 0]
    np.testing.assert_allclose(out[:, 0], y_true, atol=1e-12)
    np.testing.assert_allclose(out[:, 1], yd_true, atol=1e-9)
    euler = ThirdOrderLowPass(lam, dt, method="euler")
    y_euler = np.array([euler.step(1.0)[0][0] for _ in range(n)])
    assert np.max(np.abs(y_euler - y_true)) < 0.05
