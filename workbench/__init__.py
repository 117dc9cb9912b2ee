"""ocp-workbench: one CasADi model, three receding-horizon formulations, compared head to head.

The public API (stable), in three groups:

* **Defining a problem**: ``Model``, ``Parameter``, ``HorizonProblem``, ``StaticProblem``,
  ``costs``, ``build_nlp``, ``solve``, ``prepared`` and the catalogue entries
  ``ProblemDefinition``, ``Scenario``, ``Method``, ``load_problem``.
* **Declaring experiments, studies and identifiable models** (what a problem file lists as
  ``EXPERIMENTS = [...]``, ``STUDIES = [...]``, ``IDENTIFIABLES = [...]``): ``Experiment`` with
  ``Options`` / ``option`` (or ``register_experiment``, the equivalent call) and the experiment
  kinds, each taking the wiring, never a runner — ``ClosedLoopExperiment`` (``ClosedLoopRun``,
  ``ClosedLoopOptions``, ``RHCOptions``, ``RHCLoop``), ``ReductionExperiment``,
  ``ReducedGradientIKExperiment`` / ``RecedingHorizonIKExperiment`` (``IKProblem``,
  ``NominalTrajectory``), ``OfflinePSOExperiment`` / ``OnlinePSOExperiment`` (``OfflineSystem``,
  ``OnlineSystem``), ``TrackingCaseExperiment`` and ``StudyExperiment``; the studies
  ``StudyDefinition`` / ``StudyOptions``, ``TrackingStudy`` (``TrackingCase``, ``TrackingLoop``)
  and what a study claims about its aggregate, as data — ``Outperforms``, ``GrowsMost`` with the
  roles ``EachOf``, ``FirstCompleted``; ``Identifiable``; ``Verdict`` and the judge combinators
  ``verdicts`` (the margin rule, readings) every verdict is made with. The closed-loop building blocks
  they wire (plant, sensors, filters, controllers, kinematics) are the public namespace
  :mod:`workbench.blocks`.
* **Running**: ``compare`` → ``Comparison`` with one ``MethodRow`` per method, ``benchmark`` →
  ``BenchmarkResult`` (every method on every problem of a collection: ``BenchmarkRow`` per
  (problem, method), performance profiles; collections are ``ProblemCollection`` of
  ``CollectionEntry``, listed by ``list_collections``),
  ``run_experiment`` → ``ExperimentResult``, ``run_study`` → ``StudyResult``, ``run_sweep`` →
  ``SweepResult``, ``identify`` → ``IdentificationResult``, ``reproduce``, ``export`` → ``ExportResult`` (a
  compiled solve as standalone C), with the typed options
  of every experiment (``experiment_options(name)`` lists them); ``Result``, ``SolveResult``; and
  the functions of :mod:`workbench.api` the command line and the benchmarks are made of (listings,
  reports, sweeps, closed-loop observation, JSON).

The declaration names are imported on first use (``wb.ClosedLoopExperiment``), so ``import
workbench`` stays light.
"""
import importlib as _importlib

from workbench.core.model import Model, Parameter
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core import costs
from workbench.core.formulations import FORMULATIONS, NLP, build_nlp
from workbench.core.solvers import SOLVERS, SolveResult, prepared, solve
from workbench.experiments.problems import Method, Scenario, ProblemDefinition, load_problem
from workbench.experiments.experiment import Experiment, register_experiment
from workbench.experiments.options import Options, option
from workbench.experiments.result import ExperimentResult, Result
from workbench.experiments.compare.comparison import Comparison, MethodRow
from workbench.experiments.grid.results import StudyResult, SweepResult
from workbench.experiments.identification.from_log import IdentificationResult
from workbench.blocks.identification import IdentificationCost, IdentificationData
from workbench.export import ExportResult
from workbench.api import (IdentifyOptions, benchmark, check_json_file, check_output_folder, compare, compile_log, experiment_options, export,
                           identify, jit_available, list_collections, list_experiments, list_problems, list_studies,
                           load_sweep, machine_info,
                           observe_closed_loops, plan_sweep, render_report, reproduce, run_experiment, run_study,
                           run_sweep, write_json)

_CL, _ID, _GRID = "workbench.experiments.closed_loop", "workbench.experiments.identification", "workbench.experiments.grid"
#: declaration name -> the module that defines it (imported on first use)
_DECLARATIONS = {
    **dict.fromkeys(("ClosedLoopExperiment", "ClosedLoopRun", "ClosedLoopOptions", "RHCOptions"), f"{_CL}.runner"),
    "RHCLoop": f"{_CL}.controller",
    **dict.fromkeys(("TrackingStudy", "TrackingCase", "TrackingCaseExperiment"), f"{_CL}.tracking_study"),
    "TrackingLoop": f"{_CL}.tracking",
    "ReductionExperiment": "workbench.experiments.compare.reduction",
    **dict.fromkeys(("IKProblem", "ReducedGradientIKExperiment", "RecedingHorizonIKExperiment"),
                    "workbench.experiments.ik.runs"),
    "NominalTrajectory": "workbench.loop.ik",
    **dict.fromkeys(("OfflinePSOExperiment", "OfflineSystem"), f"{_ID}.pso_offline"),
    **dict.fromkeys(("OnlinePSOExperiment", "OnlineSystem"), f"{_ID}.pso_online"),
    "Identifiable": f"{_ID}.from_log",
    **dict.fromkeys(("StudyDefinition", "StudyOptions"), f"{_GRID}.study"),
    "StudyExperiment": f"{_GRID}.study_experiment",
    **dict.fromkeys(("ProblemCollection", "CollectionEntry"), "workbench.experiments.compare.collection"),
    "BenchmarkResult": "workbench.experiments.compare.benchmark",
    "BenchmarkRow": "workbench.report.benchmark_text",
    **dict.fromkeys(("Outperforms", "GrowsMost", "EachOf", "FirstCompleted"), f"{_GRID}.claims"),
    "Verdict": "workbench.experiments.verdicts",
}
_MODULES = {"verdicts": "workbench.experiments.verdicts"}

__all__ = ["Model", "Parameter", "HorizonProblem", "StaticProblem", "costs", "FORMULATIONS", "NLP",
           "build_nlp", "SOLVERS", "SolveResult", "prepared", "solve", "Method", "Scenario", "ProblemDefinition",
           "load_problem", "Experiment", "register_experiment", "Options", "option", "Result", "ExperimentResult",
           "Comparison", "MethodRow", "StudyResult", "SweepResult", "IdentificationResult", "IdentificationCost",
           "IdentificationData",
           # workbench.api
           "compare", "run_experiment", "run_study", "run_sweep", "reproduce", "experiment_options", "list_problems",
           "list_experiments", "list_studies", "identify", "IdentifyOptions", "render_report", "plan_sweep",
           "load_sweep", "observe_closed_loops", "machine_info", "jit_available", "compile_log", "write_json",
           "check_output_folder", "check_json_file", "export", "ExportResult", "benchmark", "list_collections",
           *_DECLARATIONS, *_MODULES]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name in _MODULES:
        value = _importlib.import_module(_MODULES[name])
    elif name in _DECLARATIONS:
        value = getattr(_importlib.import_module(_DECLARATIONS[name]), name)
    else:
        raise AttributeError(f"module 'workbench' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
