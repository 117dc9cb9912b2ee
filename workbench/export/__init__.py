"""Standalone C of a compiled solve: the header, the static work space, an example main and a
Makefile (:func:`export_solve`), checked against the Python solve and timed without Python.

Only solvers whose whole solve is one CasADi Function export (``solve_function``: the compiled
Newton solvers, their augmented-Lagrangian outer loop included); :func:`exportable` gives the
reason for the others.
"""
from workbench.export.function import exportable, exportable_solvers, export_function
from workbench.export.package import c_timing, check_name, export_solve
from workbench.export.result import CHECK_TOLERANCE, ExportResult

__all__ = ["exportable", "exportable_solvers", "export_function", "export_solve", "c_timing", "check_name",
           "ExportResult", "CHECK_TOLERANCE"]
