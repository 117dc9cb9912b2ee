"""ocp-workbench: one CasADi model, three receding-horizon formulations, compared head to head."""
from .model import Model, Parameter
from .problem import HorizonProblem, StaticProblem
from . import costs
from .formulations import FORMULATIONS, NLP, build_nlp
from .solvers import SOLVERS, SolveResult, prepared, solve
from .catalog import Method, Scenario, Experiment, ProblemDefinition, load_problem

__all__ = ["Model", "Parameter", "HorizonProblem", "StaticProblem", "costs", "FORMULATIONS", "NLP",
           "build_nlp", "SOLVERS", "SolveResult", "prepared", "solve", "Method", "Scenario", "Experiment",
           "ProblemDefinition", "load_problem"]
__version__ = "0.1.0"
