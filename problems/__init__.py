"""Built-in problems: one file (or package) per system — model, parameter variants, default costs,
scenarios — and the experiments, studies and identifiable models it declares.

A module defines ``PROBLEM``, a :class:`workbench.ProblemDefinition`, and/or declares
``EXPERIMENTS``, ``STUDIES``, ``IDENTIFIABLES`` (lists); :func:`workbench.experiments.problems.load_builtins`
walks this package (installed as ``workbench_problems``) and registers them, exactly as
:func:`workbench.load_problem` does for a user's file. The modules import only the public API
(``workbench`` and :mod:`workbench.blocks`), casadi, numpy and each other: data and wiring, no
solving, metrics, figures or text (``tests/test_layers.py`` checks it).
"""
