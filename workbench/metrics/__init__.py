"""Metrics: the numbers a run is judged by, one module per domain, each a pure function of a
run's data (logs, records, summaries) — no run, no figure, no verdict.

* :mod:`.closed_loop` — tracking errors of a closed-loop log (RMS, MAE, MSE, ranges, after a
  transient), the closed-loop summary and its further metrics, a noisy run's metrics on the
  true state and on the estimate, signal ranges, means and peaks, differences between two runs;
* :mod:`.ik` — inverse kinematics: the jumps of the joint rates, limit crossings, per-joint rate peaks,
  a run's summary and diagnostics;
* :mod:`.identification` — identified against true parameters, tracking-error ranges and peaks;
* :mod:`.comparison` — a head-to-head comparison: per-step cost gaps against the best feasible
  cost, the per-method medians and distributions;
* :mod:`.margin` — the margin rule every comparison of two numbers follows (a 5 % difference is a tie).

Experiments compute their summaries with these functions, the reports and figures read them,
and the thesis audit judges the numbers they return (it computes none of its own).
"""
