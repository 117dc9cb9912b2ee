"""Closed-loop experiments: adaptive vs non-adaptive side by side, summaries, figures.

An experiment (in ``problems/``) supplies ``make_run(args, adaptive) -> ClosedLoopRun`` (plant,
controller, initial state, steps, configuration); :func:`run_experiment` runs it (adaptive, or
both with ``--compare-adaptive``), saves every log with its configuration, writes the figures
the thesis shows and returns the summary

    {"scenario", "steps", "dt", "wall_time_s", "failed_solves", "solve_time_median_s",
     "rms_error_optimized", "rms_error_nominal", "max_abs_force", "finite"}

(or ``{"adaptive": {...}, "non_adaptive": {...}}``). Further numbers (error ranges, MAE, the
optimization's forces, solve-time percentiles, windup indicators) go to ``metrics.json``.
Without an optimized trajectory (plain tracking of q^N, e.g. vdp-saturation) the "optimized"
error is the error against the tracked reference, i.e. equal to the nominal one, and
``failed_solves`` = 0, ``solve_time_median_s`` = 0.
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from workbench.loop.compiled import simulate_compiled, why_not_compiled
from workbench.core.io import atomic_write_json, atomic_write_text
from workbench.loop.log import error_metrics, save_log
from workbench.loop.simulate import RunLog, simulate

__all__ = ["ClosedLoopRun", "add_common_arguments", "summarize", "run_experiment", "plot_log", "SUMMARY_KEYS"]

SUMMARY_KEYS = ("scenario", "steps", "dt", "wall_time_s", "failed_solves", "solve_time_median_s",
                "rms_error_optimized", "rms_error_nominal", "max_abs_force", "finite")


@dataclass
class ClosedLoopRun:
    """Everything one closed-loop run needs."""

    scenario: str
    plant: Any
    controller: Any
    x0: np.ndarray
    steps: int
    config: dict = field(default_factory=dict)
    sensor: Any = None
    filter: Any = None


def add_common_arguments(parser: argparse.ArgumentParser, steps: int | None) -> None:
    """Options every closed-loop experiment shares (``steps`` None: the scenario decides)."""
    parser.add_argument("--steps", type=int, default=steps,
                        help=f"number of control steps (default {steps if steps else 'that of the scenario'})")
    parser.add_argument("--compare-adaptive", action="store_true",
                        help="run adaptive and non-adaptive side by side (summary holds both)")
    parser.add_argument("--non-adaptive", action="store_true", help="run only the non-adaptive controller (CTC)")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--skip", type=float, default=0.0,
                        help="initial transient [s] left out of the extra metrics (not of the summary RMS)")


def add_rhc_arguments(parser: argparse.ArgumentParser, solver: str = "gradient-newton") -> None:
    parser.add_argument("--solver", default=solver,
                        help=f"RHC solver (default {solver}; 'gradient-descent' is the thesis' §3.3.1 method)")
    parser.add_argument("--formulation", default="embedded", help="RHC formulation (default embedded)")
    parser.add_argument("--mode", choices=["hypothetical", "classic"], default="hypothetical",
                        help="hypothetical model (§3.3: next x(1) = optimized x(2)) or classic (measured state)")
    parser.add_argument("--apply", choices=["tracker", "optimized-force"], default="tracker",
                        help="drive the plant by the adaptive tracker along q^O (default) or exert the optimized "
                             "force u(1) directly (classic RHC; pair with --mode classic)")
    parser.add_argument("--loop", choices=["python", "compiled", "auto"], default="python",
                        help="python: the controller's blocks as Python objects (default); compiled: the whole "
                             "control cycle (RHC solve, smoothing, FPI tracking) as one compiled Function "
                             "(workbench.loop.compiled; needs --solver newton-compiled); auto: compiled where "
                             "it applies")


def _error(log: RunLog, target: str) -> np.ndarray:
    tgt = target if target in log.signals else "q_nominal"
    return np.asarray(log[tgt]) - np.asarray(log["q"])


def summarize(log: RunLog, scenario: str) -> dict:
    """The summary of the issue, exactly :data:`SUMMARY_KEYS`."""
    has = log.steps > 0
    nq = len(log.coordinates)
    st = log.signals.get("solve_time")
    failed = log.signals.get("solve_failed")
    return {
        "scenario": scenario,
        "steps": int(log.steps),
        "dt": float(log.dt),
        "wall_time_s": float(log.wall_time),
        "failed_solves": int(np.sum(failed)) if failed is not None else 0,
        "solve_time_median_s": float(np.median(st)) if st is not None and st.size else 0.0,
        "rms_error_optimized": np.sqrt(np.mean(_error(log, "q_optimized") ** 2, axis=0)).tolist() if has else [None] * nq,
        "rms_error_nominal": np.sqrt(np.mean(_error(log, "q_nominal") ** 2, axis=0)).tolist() if has else [None] * nq,
        "max_abs_force": np.max(np.abs(log["force_applied"]), axis=0).tolist() if has else [None] * nq,
        "finite": bool(log.finite),
    }


def extra_metrics(log: RunLog, skip: float = 0.0) -> dict:
    """Error ranges / MAE / MSE, the optimization's forces, solve-time percentiles, peaks."""
    out: dict[str, Any] = {"status": log.status, "stop": log.stop}
    if log.steps == 0:
        return out
    t = log.time
    out["error_nominal"] = error_metrics(_error(log, "q_nominal"), t, skip)
    if "q_optimized" in log.signals:
        out["error_optimized"] = error_metrics(_error(log, "q_optimized"), t, skip)
        out["error_nominal_vs_optimized"] = error_metrics(log["q_nominal"] - log["q_optimized"], t, skip)
        out["max_abs_force_optimized"] = np.max(np.abs(log["force_optimized"]), axis=0).tolist()
    if "q_smoothed" in log.signals:
        out["error_smoothed"] = error_metrics(log["q_smoothed"] - log["q"], t, skip)
    if "solve_time" in log.signals:
        st = log["solve_time"]
        out["solve_time_s"] = {"median": float(np.median(st)), "p90": float(np.percentile(st, 90)),
                               "p99": float(np.percentile(st, 99)), "max": float(np.max(st)),
                               "mean": float(np.mean(st)), "total": float(np.sum(st))}
        out["solve_converged_fraction"] = float(np.mean(log["solve_converged"]))
        out["solve_iterations_mean"] = float(np.mean(log["solve_iterations"]))
    for name in ("qdd_deformed", "qdd_model_input", "error_integral", "force_computed", "force_applied",
                 "friction_z", "friction_force"):
        if name in log.signals:
            out[f"max_abs_{name}"] = np.max(np.abs(log[name]), axis=0).tolist()
    if "weight" in log.signals:
        out["weight_range"] = [float(np.min(log["weight"])), float(np.max(log["weight"]))]
    return out


def plot_log(log: RunLog, folder: Path, prefix: str, title: str) -> list[Path]:
    """The thesis' figures for one run: tracking, errors, forces, accelerations, adaptation,
    solve time, and (when logged) friction z and the anti-windup signals."""
    import matplotlib.pyplot as plt

    if log.steps == 0:
        return []
    t = log.time
    names = log.coordinates
    nq = len(names)
    S = log.signals
    paths: list[Path] = []

    def save(fig, what: str) -> None:
        fig.suptitle(f"{title}: {what}")
        fig.tight_layout()
        path = folder / f"{prefix}{what}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)

    def per_joint(what: str, draw: Callable) -> None:
        """One panel per joint, ``draw(ax, j)`` plots into it; labelled, legend where any, saved."""
        fig, axes = plt.subplots(nq, 1, figsize=(8, 2.2 * nq + 0.6), sharex=True, squeeze=False)
        for j, ax in enumerate(axes[:, 0]):
            draw(ax, j)
            ax.set_ylabel(names[j])
            if ax.get_legend_handles_labels()[0]:  # a log may carry none of the signals
                ax.legend(fontsize=7, loc="upper right")
        axes[-1, 0].set_xlabel("t [s]")
        save(fig, what)

    def tracking(ax, j):
        ax.plot(t, S["q_nominal"][:, j], "k--", lw=1, label="$q^N$")
        if "q_optimized" in S:
            ax.plot(t, S["q_optimized"][:, j], lw=1, label="$q^O$")
        if "q_smoothed" in S:
            ax.plot(t, S["q_smoothed"][:, j], lw=1, label="$q^{Os}$")
        ax.plot(t, S["q"][:, j], lw=1, label="$q$")

    def errors(ax, j):
        if "q_optimized" in S:
            ax.plot(t, S["q_nominal"][:, j] - S["q_optimized"][:, j], lw=1, label="$q^N - q^O$")
            ax.plot(t, S["q_optimized"][:, j] - S["q"][:, j], lw=1, label="$q^O - q$")
            if "q_smoothed" in S:
                ax.plot(t, S["q_smoothed"][:, j] - S["q"][:, j], lw=1, label="$q^{Os} - q$ (tracked)")
        else:
            ax.plot(t, S["q_nominal"][:, j] - S["q"][:, j], lw=1, label="$q^N - q$")

    def forces(ax, j):
        if "force_optimized" in S:
            ax.plot(t, S["force_optimized"][:, j], lw=1, label="$F^o$ (optimization)")
        if "force_computed" in S:
            ax.plot(t, S["force_computed"][:, j], lw=0.8, alpha=0.7, label="$Q$ computed")
        ax.plot(t, S["force_applied"][:, j], lw=1, label="$F^a$ exerted")
        if "friction_force" in S:
            ax.plot(t, S["friction_force"][:, j], lw=0.8, label="friction")

    def accelerations(ax, j):
        for key, lab in (("qdd_nominal", r"$\ddot q^N$"), ("qdd_optimized", r"$\ddot q^O$"),
                         ("qdd_smoothed", r"$\ddot q^{Os}$"), ("qdd_desired", r"$\ddot q^{Des}$"),
                         ("qdd_deformed", r"$\ddot q^{Def}$"), ("qdd_real", r"$\ddot q^{Real}$")):
            if key in S:
                ax.plot(t, S[key][:, j], lw=0.8, label=lab)

    for what, draw in (("tracking", tracking), ("errors", errors), ("forces", forces),
                       ("accelerations", accelerations)):
        per_joint(what, draw)

    if "adaptation" in S:
        fig, ax = plt.subplots(figsize=(8, 2.6))
        ax.plot(t, S["adaptation"], lw=0.8)
        ax.set_ylabel("adaptation signal")
        ax.set_xlabel("t [s]")
        save(fig, "adaptation")

    if "solve_time" in S:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 2.8))
        a1.plot(t, 1e3 * S["solve_time"], lw=0.6)
        a1.set_xlabel("t [s]")
        a1.set_ylabel("solve time [ms]")
        a2.hist(1e3 * S["solve_time"], bins=50)
        a2.set_xlabel("solve time [ms]")
        save(fig, "solve_time")

    if "friction_z" in S:
        fig, axes = plt.subplots(nq, 2, figsize=(9, 2.2 * nq + 0.6), squeeze=False)
        for j in range(nq):
            axes[j, 0].plot(t, S["friction_force"][:, j], lw=0.8)
            axes[j, 0].set_ylabel(f"F friction {names[j]}")
            axes[j, 1].plot(S["qd"][:, j], S["friction_z"][:, j], lw=0.8)
            axes[j, 1].set_xlabel(f"velocity {names[j]}")
            axes[j, 1].set_ylabel("z")
        save(fig, "friction")

    if "error_integral" in S and "weight" in S:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 2.8))
        a1.plot(t, S["error_integral"], lw=0.8)
        a1.set_ylabel("$e_{Int}$")
        a1.set_xlabel("t [s]")
        a2.plot(t, S["weight"], lw=0.8)
        a2.set_ylabel(r"$\lambda$")
        a2.set_xlabel("t [s]")
        save(fig, "integral_weight")
    return paths


def run_experiment(args: argparse.Namespace, name: str, make_run: Callable[[argparse.Namespace, bool], ClosedLoopRun]) -> dict:
    """Run an experiment (adaptive; non-adaptive with --non-adaptive; both with
    --compare-adaptive), save logs/config/figures into ``args.out`` (if set), print a table and
    return the summary."""
    out_dir = getattr(args, "out", None)
    out_dir = Path(out_dir) if out_dir is not None else None
    if getattr(args, "compare_adaptive", False):
        variants = [("adaptive", True), ("non_adaptive", False)]
    elif getattr(args, "non_adaptive", False):
        variants = [("non_adaptive", False)]
    else:
        variants = [("adaptive", True)]
    summaries: dict[str, dict] = {}
    metrics: dict[str, dict] = {}
    for label, adaptive in variants:
        run = make_run(args, adaptive)
        if run.steps < 1:
            raise ValueError(f"steps: must be >= 1, got {run.steps}")
        config = {"experiment": name, "scenario": run.scenario, "variant": label, "steps": run.steps,
                  "arguments": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()
                                if not callable(v)},
                  "plant": run.plant.config(), "controller": run.controller.config(),
                  "x0": np.asarray(run.x0).tolist(), **run.config}
        progress = False if getattr(args, "no_progress", False) else f"{name} ({label})"
        loop = getattr(args, "loop", "python")
        reason = why_not_compiled(run.controller, run.sensor, run.filter) if loop != "python" else "not asked for"
        if loop == "compiled" and reason is not None:
            raise ValueError(f"--loop compiled: {reason}")
        if reason is None:
            log = simulate_compiled(run.plant, run.controller, run.steps, run.x0, progress=progress, config=config)
        else:
            if loop == "auto":
                print(f"[{name} {label}] --loop auto: Python loop ({reason})")
            log = simulate(run.plant, run.controller, run.steps, run.x0, sensor=run.sensor, filter=run.filter,
                           progress=progress, config=config)
        summaries[label] = summarize(log, run.scenario)
        metrics[label] = extra_metrics(log, getattr(args, "skip", 0.0))
        if out_dir is not None:
            save_log(log, out_dir, f"log_{label}")
            if not getattr(args, "no_figures", False):
                plot_log(log, out_dir, f"{label}_", f"{name} {run.scenario} ({label.replace('_', '-')})")
        if log.stop:
            print(f"[{name} {label}] {log.summary()}")
    summary = summaries if len(variants) > 1 else next(iter(summaries.values()))
    if out_dir is not None:
        atomic_write_json(out_dir / "summary.json", summary)
        atomic_write_json(out_dir / "metrics.json", metrics)
        atomic_write_text(out_dir / "table.txt", format_table(summaries, metrics))
    print(format_table(summaries, metrics))
    return summary


def _fmt(values) -> str:
    if values is None:
        return "-"
    return " ".join("-" if v is None else f"{v:.3e}" for v in values)


def format_table(summaries: dict[str, dict], metrics: dict[str, dict]) -> str:
    """A plain-text side-by-side table of RMS errors, error ranges and forces."""
    lines = []
    for label, s in summaries.items():
        m = metrics.get(label, {})
        lines.append(f"== {label}: {s['scenario']}  steps={s['steps']} dt={s['dt']:g}  wall={s['wall_time_s']:.2f}s "
                     f"finite={s['finite']} failed_solves={s['failed_solves']} "
                     f"solve_median={1e3 * s['solve_time_median_s']:.3f}ms")
        lines.append(f"   RMS q^O - q : {_fmt(s['rms_error_optimized'])}")
        lines.append(f"   RMS q^N - q : {_fmt(s['rms_error_nominal'])}")
        if "error_smoothed" in m:
            lines.append(f"   RMS q^Os - q: {_fmt(m['error_smoothed']['rms'])}  (the smoothed trajectory the tracker follows)")
        if "error_nominal_vs_optimized" in m:
            lines.append(f"   RMS q^N - q^O: {_fmt(m['error_nominal_vs_optimized']['rms'])}")
        if "error_optimized" in m:
            lines.append(f"   range q^O-q : min {_fmt(m['error_optimized']['min'])} | max {_fmt(m['error_optimized']['max'])}")
        if "error_nominal" in m:
            lines.append(f"   range q^N-q : min {_fmt(m['error_nominal']['min'])} | max {_fmt(m['error_nominal']['max'])}")
        lines.append(f"   max |F| exerted    : {_fmt(s['max_abs_force'])}")
        if "max_abs_force_optimized" in m:
            lines.append(f"   max |F| optimization: {_fmt(m['max_abs_force_optimized'])}")
        if "max_abs_qdd_deformed" in m:
            lines.append(f"   max |qdd_Def| : {_fmt(m['max_abs_qdd_deformed'])}   max |e_Int| : "
                         f"{_fmt(m.get('max_abs_error_integral'))}")
    return "\n".join(lines)
