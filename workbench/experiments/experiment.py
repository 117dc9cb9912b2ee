"""Experiments as typed objects, and the registries of what problem modules declare.

An :class:`Experiment` is a name, a description, an options dataclass
(:mod:`workbench.experiments.options`) and a ``run(options, context)`` returning an
:class:`~workbench.experiments.result.ExperimentResult`; the experiment kinds (closed loop,
reduction, IK, PSO, tracking case, study) are subclasses that derive ``run`` from their data.

A problem module *declares* its experiments, studies and identifiable models as module
attributes ``EXPERIMENTS = [...]``, ``STUDIES = [...]``, ``IDENTIFIABLES = [...]``; the one loader
(:func:`workbench.experiments.problems.register_declarations`, for the built-ins and for a user's
file alike) registers them here in :data:`EXPERIMENTS`, :data:`STUDIES` and :data:`IDENTIFIABLE`.
Calling :func:`register_experiment` (:func:`register_study`, :func:`register_identifiable`) in the
module does the same. :func:`workbench.run_experiment` and ``workbench simulate NAME`` look the
experiments up by name.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar

from workbench.core.registry import Registry
from workbench.experiments.options import Options

__all__ = ["Experiment", "RunContext", "EXPERIMENTS", "STUDIES", "IDENTIFIABLE", "register_experiment",
           "register_study", "register_identifiable"]


@dataclass
class RunContext:
    """How a run is carried out, not what it computes (so never part of the summary).

    progress: show progress bars; workdir: a folder for work that must survive an interruption
    (a study inside an experiment resumes from it), or None. (Figures are no part of a run: a
    result names its figure sets, drawn from its data when asked for or saved.)
    """

    progress: bool = True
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
    #: whether a run keeps work in its output folder and resumes from it (a study inside): the
    #: folder is then the run's own, resumed by the same experiment, not refused as another run's
    resumes: ClassVar[bool] = False


def _admit_experiment(experiment: Any) -> None:
    if not isinstance(experiment, Experiment):
        raise TypeError(f"expected an Experiment, got a {type(experiment).__name__}")
    if not (isinstance(experiment.options, type) and issubclass(experiment.options, Options)):
        raise TypeError(f"experiment {experiment.name!r}: options must be an Options dataclass")
    if not experiment.options.experiment:  # its options learn the name for their messages
        experiment.options.experiment = experiment.name


def _admit_study(study: Any) -> None:
    if getattr(study, "options", None) is None:
        raise TypeError(f"study {getattr(study, 'name', study)!r}: needs an options class (a StudyOptions)")
    if not study.options.experiment:
        study.options.experiment = study.name


def _admit_identifiable(item: Any) -> None:
    if not (isinstance(getattr(item, "name", None), str) and callable(getattr(item, "build_model", None))):
        raise TypeError(f"identifiable {item!r}: expected an Identifiable (a name and build_model)")


#: Home: the built-in problems; each module of :mod:`workbench_problems` declares its experiments
#: in ``EXPERIMENTS = [...]`` (read on the first lookup), a user's problem file likewise when it is
#: loaded (:func:`workbench.experiments.problems.load_problem`).
EXPERIMENTS: Registry[Experiment] = Registry("experiment", home="workbench_problems", declared="EXPERIMENTS",
                                             admit=_admit_experiment)
#: grid studies by name (:class:`~workbench.experiments.grid.study.StudyDefinition`), ``STUDIES = [...]``
STUDIES: Registry[Any] = Registry("study", home="workbench_problems", declared="STUDIES", admit=_admit_study)
#: identifiable models by name (:class:`~workbench.experiments.identification.from_log.Identifiable`),
#: ``IDENTIFIABLES = [...]``
IDENTIFIABLE: Registry[Any] = Registry("identifiable model", home="workbench_problems", declared="IDENTIFIABLES",
                                       admit=_admit_identifiable)


def register_experiment(experiment: Experiment) -> Experiment:
    """Add an experiment to :data:`EXPERIMENTS` — the call equivalent to listing it in the module's
    ``EXPERIMENTS`` (its options class learns the name for messages)."""
    EXPERIMENTS.add(getattr(experiment, "name", None), experiment)
    return experiment


def register_study(study: Any) -> Any:
    """Add a :class:`~workbench.experiments.grid.study.StudyDefinition` to :data:`STUDIES` (the call
    equivalent to listing it in ``STUDIES``)."""
    STUDIES.add(getattr(study, "name", None), study)
    return study


def register_identifiable(item: Any) -> Any:
    """Add an :class:`~workbench.experiments.identification.from_log.Identifiable` to :data:`IDENTIFIABLE`
    (the call equivalent to listing it in ``IDENTIFIABLES``)."""
    IDENTIFIABLE.add(getattr(item, "name", None), item)
    return item
