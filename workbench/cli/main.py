"""``workbench list | compare | simulate | report`` and plug-in sub-commands.

Plug-ins: every module in :mod:`workbench.cli.commands` defining ``register(subparsers)`` adds its
own sub-command (e.g. ``study``, ``identify``, ``sweep``); the CLI itself is never edited.
"""
from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
import time
from datetime import datetime
from pathlib import Path

from workbench.core.io import atomic_write_json, to_jsonable

__all__ = ["main"]


def _default_out(name: str) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("results") / f"{name.replace('/', '_').replace('.py', '')}-{stamp}"


def cmd_list(args: argparse.Namespace) -> int:
    from workbench.experiments.catalog import all_experiments, list_problems
    print("Problems (workbench compare NAME [--scenario S]):")
    for prob in list_problems():
        print(f"  {prob.name:14s} {prob.description}")
        for s in prob.scenarios.values():
            mark = " (default)" if s.name == prob.default_scenario else ""
            print(f"      scenario {s.name}{mark}: {s.description}")
    exps = all_experiments()
    if exps:
        print("\nExperiments (workbench simulate NAME --help):")
        for name, (_, exp) in sorted(exps.items()):
            print(f"  {name:26s} {exp.description}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from workbench.experiments.catalog import load_problem
    from workbench.experiments.compare import compare
    from workbench.report.render import save_comparison
    definition = load_problem(args.problem)
    out = Path(args.out) if args.out else _default_out(f"compare-{definition.name}")
    methods = [m.strip() for m in args.methods.split(",")] if args.methods else None
    t0 = time.perf_counter()
    if definition.compare is not None:
        out.mkdir(parents=True, exist_ok=True)
        args.out, args.methods = out, methods
        summary = definition.compare(args)
        print(json.dumps(to_jsonable(summary), indent=2))
    else:
        from workbench.core.fastcall import compiler_available
        jit = compiler_available() if args.jit is None else args.jit
        comp = compare(definition, scenario=args.scenario, methods=methods, steps=args.steps,
                       progress=not args.quiet, jit=jit)
        print(f"\n{definition.name} / {comp.config['scenario']}: {comp.config['steps']} steps, "
              f"{comp.config['instance_generation']}; JIT {'on' if jit else 'off'} for every method\n")
        print(comp.table())
        summary = comp.to_json()
        if not args.no_report:
            save_comparison(comp, out)
            print(f"\nreport: {out / 'report.md'}")
    if args.json:
        atomic_write_json(args.json, summary)
        print(f"json: {args.json}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    return 0


def cmd_simulate(args: argparse.Namespace, rest: list[str]) -> int:
    from workbench.experiments.catalog import find_experiment
    exp = find_experiment(args.experiment)
    parser = argparse.ArgumentParser(prog=f"workbench simulate {exp.name}", description=exp.description)
    parser.add_argument("--json", type=Path, default=None, help="write the summary JSON here")
    parser.add_argument("--out", type=Path, default=None, help="folder for the log, config and figures")
    exp.add_arguments(parser)
    sub = parser.parse_args(rest)
    sub.out = Path(sub.out) if sub.out else _default_out(exp.name)
    sub.out.mkdir(parents=True, exist_ok=True)
    summary = exp.run(sub)
    print(json.dumps(to_jsonable(summary), indent=2))
    if sub.json:
        atomic_write_json(sub.json, summary)
        print(f"json: {sub.json}")
    print(f"results: {sub.out}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from workbench.report.render import render
    path = render(args.folder)
    print(f"report: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="workbench", description=__doc__.splitlines()[0])
    subs = parser.add_subparsers(dest="command", required=True)
    subs.add_parser("list", help="built-in problems, scenarios and experiments").set_defaults(func=cmd_list)

    p = subs.add_parser("compare", help="head-to-head comparison of formulations × solvers on one problem")
    p.add_argument("problem", help="built-in problem name or path to a problem .py file")
    p.add_argument("--scenario", default=None, help="scenario name (default: the problem's default)")
    p.add_argument("--methods", default=None, help="comma-separated subset, e.g. embedded/gradient-newton,constrained/ipopt")
    p.add_argument("--steps", type=int, default=None, help="receding-horizon steps to replay (default: the scenario's, 50)")
    p.add_argument("--json", type=Path, default=None, help="write the machine-readable summary here")
    p.add_argument("--out", type=Path, default=None, help="report folder (default results/compare-PROBLEM-<time>)")
    p.add_argument("--no-report", action="store_true", help="print the table only")
    p.add_argument("--jit", dest="jit", action="store_true", default=None,
                   help="JIT-compile the CasADi functions of every method (default: on where a C compiler exists)")
    p.add_argument("--no-jit", dest="jit", action="store_false", help="run every method in CasADi's virtual machine")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_compare)

    p = subs.add_parser("simulate", help="run a named closed-loop experiment (workbench list shows them)",
                        add_help=False)
    p.add_argument("experiment")
    p.set_defaults(func=cmd_simulate)

    p = subs.add_parser("report", help="regenerate the report of a saved run folder from disk")
    p.add_argument("folder", type=Path)
    p.set_defaults(func=cmd_report)

    from workbench.cli import commands
    for mod in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{mod.name}")
        if hasattr(module, "register"):
            module.register(subs)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        if argv and argv[0] == "simulate":
            if len(argv) < 2 or argv[1].startswith("-"):
                from workbench.experiments.catalog import all_experiments
                print("usage: workbench simulate EXPERIMENT [options]\nexperiments: "
                      + ", ".join(sorted(all_experiments())), file=sys.stderr)
                return 2
            args = argparse.Namespace(experiment=argv[1])
            return cmd_simulate(args, argv[2:])
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
