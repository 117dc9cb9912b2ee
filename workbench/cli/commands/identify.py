"""``workbench identify MODEL --log RUN``: identify parameters from any saved run's log.

The visited points (q, q̇, Q applied, q̈^Real) of the log are fitted by the thesis' PSO (5.2)
(and optionally the library baselines), and the identifiability of the parameters from that
data is printed (SVD of the residual Jacobian in log-parameters). MODEL is a problem module
that defines ``build_model()`` and ``IDENTIFICATION`` (robot3, vdp), e.g.

    workbench simulate robot3-pso-offline --out results/r3
    workbench identify robot3 --log results/r3                  # its log_teaching.nc
    workbench identify vdp --log results/v1/log.nc --method all
"""
from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
from pathlib import Path

import numpy as np

__all__ = ["register", "find_identification_model"]


def find_identification_model(name: str):
    """The problem module for ``name`` (module name or one of its IDENTIFICATION aliases)."""
    import workbench.problems
    wanted = name.replace("_", "-").lower()
    known = []
    for info in pkgutil.iter_modules(workbench.problems.__path__):
        if info.name.startswith("_"):
            continue
        try:
            module = importlib.import_module(f"workbench.problems.{info.name}")
        except Exception:  # a broken problem file must not hide the others
            continue
        spec = getattr(module, "IDENTIFICATION", None)
        if not isinstance(spec, dict) or not hasattr(module, "build_model"):
            continue
        aliases = {info.name.replace("_", "-").lower(), *(a.lower() for a in spec.get("aliases", ()))}
        known.append(info.name)
        if wanted in aliases:
            return module
    raise ValueError(f"model: no identifiable problem named {name!r}; known: {', '.join(sorted(known)) or 'none'}")


def _run(args: argparse.Namespace) -> int:
    from workbench.blocks.identification import IdentificationCost, identifiability
    from workbench.blocks.identification.baselines import differential_evolution, least_squares, pyswarms_gbest
    from workbench.blocks.identification.offline import identify, load_data
    from workbench.core.io import atomic_write_json, to_jsonable

    module = find_identification_model(args.model)
    spec = module.IDENTIFICATION
    model = module.build_model()
    names = tuple(args.parameters.split(",")) if args.parameters else tuple(spec["identified"])
    data, path = load_data(args.log)
    if data.q.shape[1] != model.nq:
        raise ValueError(f"log: {path} has {data.q.shape[1]} coordinates, model {model.name!r} has {model.nq}")
    data = data.subsample(args.samples)
    initial = spec.get("initial_variant", "exact")
    cost = IdentificationCost(model, names, base=initial)
    theta0 = cost.theta_of(initial)
    reference = cost.theta_of("exact")
    lo_f, hi_f = args.bounds if args.bounds else spec.get("bounds_factors", (0.5, 2.0))
    if not 0 < lo_f < 1 < hi_f:
        raise ValueError(f"bounds: expected 0 < LOW < 1 < HIGH, got {(lo_f, hi_f)}")
    lower, upper = theta0 * lo_f, theta0 * hi_f
    methods = ["pso", "pyswarms", "de", "lsq"] if args.method == "all" else [args.method]
    results = {}
    for method in methods:
        if method == "pso":
            res = identify(cost, data, lower=lower, upper=upper, estimate=theta0, n_particles=args.particles,
                           iterations=args.iterations, c4=args.c4, seed=args.seed, progress=not args.quiet)
        elif method == "pyswarms":
            res = pyswarms_gbest(cost, data, lower, upper, n_particles=args.particles, iterations=args.iterations,
                                 seed=args.seed)
        elif method == "de":
            res = differential_evolution(cost, data, lower, upper, iterations=args.iterations, seed=args.seed)
        else:
            res = least_squares(cost, data, lower, upper, theta0)
        results[method] = {"method": res.method, "identified": dict(zip(names, res.x.tolist())), "cost": res.cost,
                           "relative_errors": dict(zip(names, ((res.x - reference) / reference).tolist())),
                           "wall_time": res.wall_time}
    best = results[methods[0]]
    theta_best = np.array([best["identified"][n] for n in names])
    report = identifiability(cost, theta_best, data, combinations=spec.get("combinations"))
    summary = {"scenario": f"identify {model.name} from {path} ({data.n_samples} samples, {methods[0]})",
               "true_parameters": dict(zip(names, reference.tolist())),
               "identified": best["identified"], "relative_errors": best["relative_errors"],
               "cost": best["cost"], "cost_at_exact_variant": cost(reference, data),
               "cost_at_initial_model": cost(theta0, data), "methods": results,
               "identifiability": report.as_dict()}
    print(json.dumps(to_jsonable({k: summary[k] for k in ("scenario", "true_parameters", "identified",
                                                          "relative_errors", "cost")}), indent=2))
    for m, r in results.items():
        worst = max(abs(v) for v in r["relative_errors"].values())
        print(f"{m:9s} {r['method']:45s} cost {r['cost']:.4g}   max |rel. error| vs exact variant {worst:.2e}   "
              f"{r['wall_time']:.1f} s")
    print(report.text())
    if args.json:
        atomic_write_json(args.json, summary)
        print(f"json: {args.json}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("identify", help="identify model parameters from a saved run's log (PSO 5.2)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", help="identifiable problem: robot3, vdp")
    p.add_argument("--log", required=True, type=Path, help="run folder or log file (.nc / .npz)")
    p.add_argument("--parameters", default=None, help="comma-separated parameters to identify (default: the problem's)")
    p.add_argument("--method", choices=("pso", "pyswarms", "de", "lsq", "all"), default="pso")
    p.add_argument("--samples", type=int, default=500, help="evenly spaced log samples in the cost")
    p.add_argument("--iterations", type=int, default=2000)
    p.add_argument("--particles", type=int, default=32)
    p.add_argument("--c4", type=float, default=2.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bounds", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                   help="search box as factors of the initial model (default: the problem's)")
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_run)
