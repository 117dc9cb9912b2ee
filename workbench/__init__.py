"""ocp-workbench: one CasADi model, three receding-horizon formulations, compared head to head.

The public API (stable): the problem-definition layer (``Model``, ``HorizonProblem``,
``StaticProblem``, ``costs``, ``build_nlp``, ``solve``, ``prepared``), the problem catalogue
(``ProblemDefinition``, ``Scenario``, ``Method``, ``load_problem``) and the runs above it
(``compare`` → ``Comparison`` with one ``MethodRow`` per method, ``run_experiment`` →
``ExperimentResult``, ``run_study`` → ``StudyResult``, ``run_sweep`` → ``SweepResult``,
``identify`` → ``IdentificationResult``), with the typed options of every experiment
(``experiment_options(name)`` lists them), and the functions of :mod:`workbench.api` the command
line and the benchmarks are made of (listings, reports, sweeps, closed-loop observation, JSON).
"""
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
from workbench.api import (IdentifyOptions, check_output_folder, compare, compile_log, experiment_options, identify,
                           jit_available, list_experiments, list_problems, list_studies, load_sweep, machine_info,
                           observe_closed_loops, plan_sweep, render_report, reproduce, run_experiment, run_study,
                           run_sweep, write_json)

__all__ = ["Model", "Parameter", "HorizonProblem", "StaticProblem", "costs", "FORMULATIONS", "NLP",
           "build_nlp", "SOLVERS", "SolveResult", "prepared", "solve", "Method", "Scenario", "ProblemDefinition",
           "load_problem", "Experiment", "register_experiment", "Options", "option", "Result", "ExperimentResult",
           "Comparison", "MethodRow", "StudyResult", "SweepResult", "IdentificationResult", "IdentificationCost",
           "IdentificationData",
           # workbench.api
           "compare", "run_experiment", "run_study", "run_sweep", "reproduce", "experiment_options", "list_problems",
           "list_experiments", "list_studies", "identify", "IdentifyOptions", "render_report", "plan_sweep",
           "load_sweep", "observe_closed_loops", "machine_info", "jit_available", "compile_log", "write_json",
           "check_output_folder"]
__version__ = "0.1.0"
