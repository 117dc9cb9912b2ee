"""``workbench simulate NAME [options]``: one named experiment; its options come from its
options dataclass (``workbench simulate NAME --help``)."""
from __future__ import annotations

import argparse

from workbench.cli.common import add_output_arguments, check_paths, finish
from workbench.cli.options import HelpFormatter, add_options, options_from_namespace


def run(args: argparse.Namespace) -> int:
    from workbench.api import list_experiments, run_experiment

    experiment = list_experiments()[args.experiment]  # argparse chose among these names
    owner = ("experiment", experiment.name) if experiment.resumes else None
    out = check_paths(args, experiment.name, owner)  # also the work folder of a run that resumes
    options = options_from_namespace(experiment.options, args)
    result = run_experiment(experiment.name, options, out=out, progress=not args.quiet, figures=not args.no_figures,
                            overwrite=args.overwrite, force=args.force)
    return finish(result, args, experiment.name, saved=out)


def register(subparsers) -> None:
    from workbench.api import list_experiments

    experiments = list_experiments()
    p = subparsers.add_parser("simulate", help="run a named experiment (workbench list shows them)",
                              formatter_class=HelpFormatter,
                              description="Run a named experiment of the thesis. "
                                          "workbench simulate NAME --help lists its options.")
    names = p.add_subparsers(dest="experiment", metavar="NAME", required=True)
    for name, exp in sorted(experiments.items()):
        sub = names.add_parser(name, help=exp.description, formatter_class=HelpFormatter, description=exp.description)
        add_options(sub, exp.options, "experiment options")
        add_output_arguments(sub)
        sub.add_argument("--no-figures", action="store_true", help="skip the figures")
        sub.set_defaults(func=run)
