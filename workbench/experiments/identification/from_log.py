"""Identify model parameters from any saved run's log (``workbench identify MODEL --log RUN``).

The visited points (q, q̇, Q applied, q̈^Real) of the log are fitted by the thesis' PSO (5.2)
(and optionally the library baselines), and the identifiability of the parameters from that
data is reported (SVD of the residual Jacobian in log-parameters). The identifiable models are
declared by their problem modules (``IDENTIFIABLES = [Identifiable(...)]``), e.g. robot3 and vdp.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from workbench.experiments.experiment import IDENTIFIABLE, register_identifiable
from workbench.experiments.options import Options, option
from workbench.experiments.result import Result
from workbench.metrics.identification import relative_errors, worst_relative_error

__all__ = ["Identifiable", "IDENTIFIABLE", "register_identifiable", "find_identifiable", "IdentifyOptions",
           "IdentificationResult", "identify_from_log", "IDENTIFY_METHODS"]

IDENTIFY_METHODS = ("pso", "pyswarms", "de", "lsq")


@dataclass(frozen=True)
class Identifiable:
    """A model that can be identified: its builder and its identification defaults.

    identified: parameter names; initial_variant: the model the search starts from;
    bounds_factors: the default search box as factors of it; combinations(theta) -> dict of the
    parameter combinations the output depends on (optional); aliases: further names.
    """

    name: str
    build_model: Callable[[], Any]
    identified: tuple[str, ...]
    initial_variant: str = "exact"
    bounds_factors: tuple[float, float] = (0.5, 2.0)
    combinations: Any = None
    aliases: tuple[str, ...] = ()


def find_identifiable(name: str) -> Identifiable:
    wanted = str(name).replace("_", "-").lower()
    for item in (IDENTIFIABLE.get(n) for n in IDENTIFIABLE.names()):
        if wanted in {item.name, *(a.lower() for a in item.aliases)}:
            return item
    raise ValueError(f"model: no identifiable model named {name!r}; known: {', '.join(sorted(IDENTIFIABLE.names()))}")


@dataclass(frozen=True, kw_only=True)
class IdentifyOptions(Options):
    """Options of ``workbench identify`` (:func:`workbench.identify`): the parameters to
    identify, the method (the thesis' PSO (5.2), a library baseline, or all), the log samples in
    the cost, the swarm's iterations and size, c4, the seed and the search box."""

    parameters: tuple[str, ...] | None = option(None, "parameters to identify (None: the model's)")
    method: str = option("pso", "the thesis' PSO (5.2), a library baseline, or all of them",
                         choices=IDENTIFY_METHODS + ("all",))
    samples: int = option(500, "evenly spaced log samples in the cost", low=1)
    iterations: int = option(2000, "iterations of the swarm methods", low=1)
    particles: int = option(32, "swarm size", low=1)
    c4: float = option(2.0, "random term c4 of (5.2)")
    seed: int = option(0, "random seed", low=0)
    bounds: tuple[float, float] | None = option(None, "search box as factors (LOW, HIGH) of the initial model (None: "
                                                "the model's)", metavar=("LOW", "HIGH"))

    def check(self) -> None:
        if self.bounds is not None and not 0 < self.bounds[0] < 1 < self.bounds[1]:
            raise ValueError(f"bounds: expected 0 < LOW < 1 < HIGH, got {self.bounds}")


@dataclass
class IdentificationResult(Result):
    """What :func:`workbench.identify` (``workbench identify MODEL --log RUN``) returns.

    model: the identifiable model's name; log: the log file the data came from; options: the
    :class:`IdentifyOptions` it ran with; identifiability: the
    :class:`~workbench.blocks.identification.IdentifiabilityReport` at the first method's
    estimate; summary: exactly the ``--json`` dict — scenario, true_parameters (the exact
    variant's values), identified, relative_errors, cost (the first method's), cost_at_exact_variant,
    cost_at_initial_model, methods ({method: {"method", "identified", "cost", "relative_errors",
    "wall_time"}}, in the order run) and identifiability (the report as a dict).
    """

    model: str = ""
    log: Path | None = None
    options: IdentifyOptions | None = None
    identifiability: Any = None

    @property
    def identified(self) -> dict[str, float]:
        """Parameter → value found by the first method."""
        return dict(self.summary["identified"])

    @property
    def methods(self) -> dict[str, dict[str, Any]]:
        """Method → its fit ({"method", "identified", "cost", "relative_errors", "wall_time"})."""
        return dict(self.summary["methods"])


def identify_from_log(model: str, log: "str | os.PathLike", *, progress: bool = True,
                      **options: Any) -> IdentificationResult:
    """Fit ``model``'s parameters to the visited points of a saved log (a run folder or a .nc/.npz)."""
    from workbench.blocks.identification import IdentificationCost, identifiability
    from workbench.blocks.identification.baselines import differential_evolution, least_squares, pyswarms_gbest
    from workbench.blocks.identification.offline import identify
    from workbench.experiments.identification.runs import load_data

    item = find_identifiable(model)
    opts = IdentifyOptions.create(options)
    built = item.build_model()
    names = tuple(opts.parameters) if opts.parameters else tuple(item.identified)
    unknown = [n for n in names if n not in built.parameter_names]
    if unknown:
        raise ValueError(f"parameters: {unknown} are not parameters of {built.name!r}; known: "
                         f"{', '.join(built.parameter_names)}")
    try:
        data, path = load_data(log)
    except Exception as exc:  # a truncated or foreign file: name it
        raise ValueError(f"log: cannot read {str(log)!r} as a run log ({type(exc).__name__}: {exc})") from None
    if data.q.shape[1] != built.nq:
        raise ValueError(f"log: {path} has {data.q.shape[1]} coordinates, model {built.name!r} has {built.nq}")
    data = data.subsample(opts.samples)
    if data.n_samples * built.nq < len(names):
        need = -(-len(names) // built.nq)
        raise ValueError(f"samples: {data.n_samples} sample(s) × {built.nq} coordinate(s) give {data.n_samples * built.nq} "
                         f"equation(s) for {len(names)} parameters ({', '.join(names)}); use at least {need} samples")
    cost = IdentificationCost(built, names, base=item.initial_variant)
    theta0 = cost.theta_of(item.initial_variant)
    reference = cost.theta_of("exact")
    lo_f, hi_f = opts.bounds if opts.bounds else item.bounds_factors
    lower, upper = theta0 * lo_f, theta0 * hi_f
    methods = list(IDENTIFY_METHODS) if opts.method == "all" else [opts.method]
    fits = {  # method name -> fit(); the same cost, data and box for each
        "pso": lambda: identify(cost, data, lower=lower, upper=upper, estimate=theta0, n_particles=opts.particles,
                                iterations=opts.iterations, c4=opts.c4, seed=opts.seed, progress=progress),
        "pyswarms": lambda: pyswarms_gbest(cost, data, lower, upper, n_particles=opts.particles,
                                           iterations=opts.iterations, seed=opts.seed),
        "de": lambda: differential_evolution(cost, data, lower, upper, iterations=opts.iterations, seed=opts.seed),
        "lsq": lambda: least_squares(cost, data, lower, upper, theta0)}
    results = {}
    for method in methods:
        res = fits[method]()
        results[method] = {"method": res.method, "identified": dict(zip(names, res.x.tolist())), "cost": res.cost,
                           "relative_errors": relative_errors(names, res.x, reference),
                           "wall_time": res.wall_time}
    best = results[methods[0]]
    theta_best = np.array([best["identified"][n] for n in names])
    report = identifiability(cost, theta_best, data, combinations=item.combinations)
    summary = {"scenario": f"identify {built.name} from {path} ({data.n_samples} samples, {methods[0]})",
               "true_parameters": dict(zip(names, reference.tolist())),
               "identified": best["identified"], "relative_errors": best["relative_errors"],
               "cost": best["cost"], "cost_at_exact_variant": cost(reference, data),
               "cost_at_initial_model": cost(theta0, data), "methods": results,
               "identifiability": report.as_dict()}
    lines = [summary["scenario"]]
    for m, r in results.items():
        worst = worst_relative_error(r["relative_errors"])
        lines.append(f"  {m:9s} cost {r['cost']:.4g}, max |relative error| vs the exact variant {worst:.2e}, "
                     f"{r['wall_time']:.1f} s")
    lines += ["  " + line for line in report.text().splitlines()[:6]]
    return IdentificationResult("experiment", summary, {"experiment": "identify", "model": item.name, "log": str(path),
                                                        "options": opts.to_dict()}, lines=lines,
                                model=item.name, log=Path(path), options=opts, identifiability=report)
