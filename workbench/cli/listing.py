"""``workbench list``: the built-in problems with their scenarios, the experiments, studies and problem collections."""
from __future__ import annotations

import argparse


def run(args: argparse.Namespace) -> int:
    from workbench.api import list_collections, list_experiments, list_problems, list_studies

    print("Problems (workbench compare NAME [--scenario S]):")
    for prob in list_problems():
        print(f"  {prob.name:14s} {prob.description}")
        for s in prob.scenarios.values():
            mark = " (default)" if s.name == prob.default_scenario else ""
            print(f"      scenario {s.name}{mark}: {s.description}")
    print("\nExperiments (workbench simulate NAME --help):")
    for name, exp in list_experiments().items():
        print(f"  {name:26s} {exp.section:9s} {exp.description}")
    print("\nStudies (workbench study NAME --help):")
    for name, study in list_studies().items():
        print(f"  {name:26s} {study.description.split(':')[0]}")
    print("\nProblem collections (workbench benchmark NAME --size tiny|quick|full):")
    for name, coll in list_collections().items():
        print(f"  {name:26s} {len(coll.entries)} problems: {coll.description}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("list", help="built-in problems, scenarios, experiments and studies")
    p.set_defaults(func=run)
