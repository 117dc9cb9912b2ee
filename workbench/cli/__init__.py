"""The command line: argv → typed options → the Python API (:mod:`workbench.api`); nothing else."""
from workbench.cli.main import main

__all__ = ["main"]
