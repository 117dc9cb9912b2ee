"""ocp-workbench: one CasADi model, three receding-horizon formulations, compared head to head."""
from workbench.core.model import Model, Parameter
from workbench.core.problem import HorizonProblem, StaticProblem
from workbench.core import costs
from workbench.core.formulations import FORMULATIONS, NLP, build_nlp
from workbench.core.solvers import SOLVERS, SolveResult, prepared, solve
from workbench.experiments.catalog import Method, Scenario, Experiment, ProblemDefinition, load_problem

__all__ = ["Model", "Parameter", "HorizonProblem", "StaticProblem", "costs", "FORMULATIONS", "NLP",
           "build_nlp", "SOLVERS", "SolveResult", "prepared", "solve", "Method", "Scenario", "Experiment",
           "ProblemDefinition", "load_problem"]
__version__ = "0.1.0"
