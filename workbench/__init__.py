"""ocp-workbench: one CasADi model, three receding-horizon formulations, compared head to head.

The public API (stable): the problem-definition layer (``Model``, ``HorizonProblem``,
``StaticProblem``, ``costs``, ``build_nlp``, ``solve``, ``prepared``), the problem catalogue
(``ProblemDefinition``, ``Scenario``, ``Method``, ``load_problem``) and the runs above it
(``compare`` → ``Comparison``, ``run_experiment`` → ``ExperimentResult``, ``export`` →
``ExportResult``: a compiled solve as standalone C), with the typed
options of every experiment (``experiment_options(name)`` lists them).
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
from workbench.experiments.compare.comparison import Comparison
from workbench.export import ExportResult
from workbench.api import compare, experiment_options, export, run_experiment, run_study, run_sweep, reproduce

__all__ = ["Model", "Parameter", "HorizonProblem", "StaticProblem", "costs", "FORMULATIONS", "NLP",
           "build_nlp", "SOLVERS", "SolveResult", "prepared", "solve", "Method", "Scenario", "ProblemDefinition",
           "load_problem", "Experiment", "register_experiment", "Options", "option", "Result", "ExperimentResult",
           "Comparison", "compare", "run_experiment", "run_study", "run_sweep", "reproduce", "experiment_options",
           "export", "ExportResult"]
__version__ = "0.1.0"
