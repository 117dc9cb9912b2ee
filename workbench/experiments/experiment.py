"""Experiments as typed objects: an :class:`Experiment` is a name, a description, an options
dataclass (:mod:`workbench.experiments.options`) and a ``run(options, context)`` returning an
:class:`~workbench.experiments.result.ExperimentResult`.

Problem modules register theirs in :data:`EXPERIMENTS` (``register_experiment(Experiment(…))``);
:func:`workbench.run_experiment` and ``workbench simulate NAME`` look them up there by name.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from workbench.core.registry import Registry
from workbench.experiments.options import Options

__all__ = ["Experiment", "RunContext", "EXPERIMENTS", "register_experiment"]


@dataclass
class RunContext:
    """How a run is carried out, not what it computes (so never part of the summary).

    progress: show progress bars; figures: make the figures; workdir: a folder for work that
    must survive an interruption (a study inside an experiment resumes from it), or None.
    """

    progress: bool = True
    figures: bool = True
    workdir: Path | None = None

    def label(self, text: str) -> str | bool:
        """The progress argument of :func:`workbench.loop.simulate.simulate`: a label, or False."""
        return text if self.progress else False


@dataclass(frozen=True)
class Experiment:
    """A named run of ``workbench simulate NAME`` / :func:`workbench.run_experiment`.

    name: unique name; description: one line (``workbench list``); options: its options
    dataclass; run: ``run(options, context) -> ExperimentResult``; section: the thesis section.
    """

    name: str
    description: str
    options: type[Options]
    run: Callable[[Any, RunContext], Any]
    section: str = ""
    tags: tuple[str, ...] = field(default_factory=tuple)


#: home: the built-in problems (every module of :mod:`workbench_problems` is imported on the first
#: lookup); a user's problem file registers its experiments when it is loaded.
EXPERIMENTS: Registry[Experiment] = Registry("experiment", home="workbench_problems")


def register_experiment(experiment: Experiment) -> Experiment:
    """Add an experiment to :data:`EXPERIMENTS` (its options class learns the name for messages)."""
    if not (isinstance(experiment.options, type) and issubclass(experiment.options, Options)):
        raise TypeError(f"experiment {experiment.name!r}: options must be an Options dataclass")
    if not experiment.options.experiment:
        experiment.options.experiment = experiment.name
    EXPERIMENTS.add(experiment.name, experiment)
    return experiment
