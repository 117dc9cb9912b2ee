"""The metrics layer on hand-made numbers: cost gaps per instance against the best *feasible* cost
(a cheaper infeasible solve never serves), the per-method statistics, the tracking-error measures
the peaks and means of logged signals, the IK rate peaks, and the relative errors of an
identification."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from workbench.loop.log import RunLog
from workbench.metrics.closed_loop import error_metrics, max_abs_signal, rms, signal_mean, signal_range
from workbench.metrics.comparison import cost_gaps, method_statistics
from workbench.metrics.identification import relative_errors, worst_relative_error
from workbench.metrics.ik import max_joint_rates, peak_position_error


def _records(rows):
    return pd.DataFrame([{"method": m, "point": pt, "step": k, "cost": c, "max_violation": v}
                         for m, pt, k, c, v in rows])


def test_cost_gaps_ignore_a_cheaper_infeasible_solve_and_group_by_instance():
    rec = _records([
        ("a", 0, 0, 1.0, 1e-9), ("b", 0, 0, 0.5, 1e-3),      # b is cheaper but infeasible: a is the reference
        ("a", 1, 0, 4.0, 0.0), ("b", 1, 0, 2.0, 0.0),        # another grid point: its own reference
        ("a", None, 0, 3.0, 1.0), ("b", None, 0, 2.0, 1.0),  # nobody feasible: no gap
    ])
    gaps = cost_gaps(rec, 1e-6, by=("point", "step"))
    assert gaps.tolist()[:4] == [0.0, pytest.approx(-0.5), pytest.approx(1.0), 0.0]
    assert all(math.isnan(g) for g in gaps.tolist()[4:])
    per_record = pd.Series([1e-6, 1e-2, 1e-6, 1e-6, 1e-6, 1e-6])  # a looser tolerance for b makes it feasible
    assert cost_gaps(rec, per_record, by=("point", "step"))[0] == pytest.approx(0.5)  # (1 − 0.5)/max(0.5, 1)


def test_method_statistics_take_the_worst_violation_and_finite_costs():
    d = pd.DataFrame({"success": [True, True, False], "wall_time_s": [1.0, 3.0, 2.0],
                      "solver_time_s": [0.5, 1.5, 1.0], "iterations": [3, 5, 9], "cost": [1.0, 3.0, np.nan],
                      "cost_gap": [0.0, 0.1, np.nan], "max_violation": [0.0, 1e-7, 2.0],
                      "max_abs_control": [1.0, 2.0, 3.0]})
    s = method_statistics(d)
    assert s["success_rate"] == pytest.approx(2 / 3) and s["solve_time_median_s"] == 2.0
    assert s["cost_median"] == 2.0 and s["cost_gap_max"] == pytest.approx(0.1) and s["max_violation"] == 2.0


def test_tracking_error_measures_after_the_transient():
    t = np.arange(10) * 0.1
    err = np.where(t < 0.45, 10.0, 2.0)[:, None]  # one row per sample, one column per joint
    assert rms(err, t, skip=0.5)[0] == pytest.approx(2.0)
    assert rms(err)[0] == pytest.approx(math.sqrt((5 * 100 + 5 * 4) / 10))
    m = error_metrics(np.hstack([err, -err]), t, skip=0.5)
    assert m["rms"] == [pytest.approx(2.0), pytest.approx(2.0)]


def test_relative_errors_of_an_identification():
    errors = relative_errors(["m", "l"], [1.1, 0.45], [1.0, 0.5])
    assert errors == {"m": pytest.approx(0.1), "l": pytest.approx(-0.1)}  # signed: (estimate − truth)/truth
    assert worst_relative_error({"m": 0.1, "l": -0.3}) == pytest.approx(0.3)


def test_signal_peaks_and_means_of_a_log_per_coordinate_and_past_the_start():
    force = np.array([[900.0, -1.0], [-10.0, 2.0], [3.0, -40.0], [5.0, 4.0]])  # a start-up spike on joint 1
    log = RunLog(time=np.arange(4) * 0.1, signals={"force_optimized": force, "weight": np.array([0.5, 1.0, 0.9, 0.6])},
                 coordinates=("a", "b"), dt=0.1)
    assert max_abs_signal(log, "force_optimized").tolist() == [900.0, 40.0]
    assert max_abs_signal(log, "force_optimized", skip_fraction=0.5).tolist() == [5.0, 40.0]  # rows 2 and 3 only
    with pytest.raises(ValueError, match="skip_fraction"):
        max_abs_signal(log, "force_optimized", skip_fraction=1.0)
    assert signal_mean(log, "weight") == pytest.approx(0.75) and signal_range(log, "weight") == (0.5, 1.0)


def test_ik_rate_peaks_per_joint_and_the_largest_position_error():
    qdot = np.array([[0.1, -3.0, 0.0], [-0.4, 2.0, 0.2]])
    assert max_joint_rates(qdot).tolist() == [0.4, 3.0, 0.2]
    assert peak_position_error([-4.5e-4, 1e-5]) == pytest.approx(4.5e-4)
    assert peak_position_error([-1e-5, 2e-4]) == pytest.approx(2e-4)
