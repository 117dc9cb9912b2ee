"""Built-in problems: one file per system (model, parameter variants, default costs, scenarios).

Each module defines ``PROBLEM``, a :class:`workbench.experiments.problems.ProblemDefinition`.
"""
