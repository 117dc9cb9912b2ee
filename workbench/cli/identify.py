"""``workbench identify MODEL --log RUN``: identify parameters from any saved run's log.

    workbench simulate robot3-pso-offline --out results/r3
    workbench identify robot3 --log results/r3                  # its log_teaching.nc
    workbench identify vdp --log results/v1/log.nc --method all
"""
from __future__ import annotations

import argparse
from pathlib import Path

from workbench.cli.common import add_json_argument, check_json_path, emit_json, human, plain
from workbench.cli.options import HelpFormatter, add_options, options_from_namespace


def run(args: argparse.Namespace) -> int:
    from workbench.api import IdentifyOptions, identify

    args.json = check_json_path(args.json)
    options = options_from_namespace(IdentifyOptions, args)
    result = identify(args.model, args.log, options, progress=not args.quiet, force=args.force)
    print(result.text(), file=human(args))
    emit_json(args, result, "json:")
    return 0


def register(subparsers) -> None:
    from workbench.api import IdentifyOptions

    p = subparsers.add_parser("identify", help="identify model parameters from a saved run's log (PSO 5.2)",
                              description=plain(__doc__), formatter_class=HelpFormatter)
    p.add_argument("model", help="identifiable model: robot3, vdp")
    p.add_argument("--log", required=True, type=Path, help="run folder or log file (.nc / .npz)")
    add_options(p, IdentifyOptions, "identification options")
    add_json_argument(p, "write the summary JSON here (- : standard output)")
    p.add_argument("--force", action="store_true", help="run even where the sizes exceed what this machine holds")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
