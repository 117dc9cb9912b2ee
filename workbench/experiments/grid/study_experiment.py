"""A grid study run as one experiment (``workbench simulate NAME``): the study's grid through the
resumable study runner, in the run's output folder when it has one (so an interrupted run
resumes there), else in a temporary folder. The summary is the study's aggregate, verdicts and
figure sets; study.json and study.md are kept beside it, and the traced runs as runs.json, from
which the study's figures are drawn."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar

from workbench.experiments.experiment import Experiment, RunContext
from workbench.experiments.grid.study import StudyDefinition
from workbench.experiments.result import ExperimentResult
from workbench.report.figures.data import ResultData

__all__ = ["StudyExperiment"]


@dataclass(frozen=True, kw_only=True)
class StudyExperiment(Experiment):
    """``study``'s grid as an experiment. The options class has ``seeds`` and ``workers`` and what
    the study's ``case_options(options)`` reads."""

    study: StudyDefinition
    resumes: ClassVar[bool] = True
    run: Callable[[Any, RunContext], Any] = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", self._run)

    def _run(self, opts: Any, context: RunContext) -> ExperimentResult:
        import tempfile

        from workbench.experiments.grid.runner import GridInterrupted
        from workbench.experiments.grid.study import run_study

        study, name = self.study, self.name
        with tempfile.TemporaryDirectory() as tmp:
            work = context.workdir or Path(tmp)
            try:
                summary = run_study(study, work, seeds=opts.seeds, workers=opts.workers,
                                    options=study.case_options(opts), progress=context.progress)
            except GridInterrupted as exc:  # say where the runs are, or that none were kept
                if context.workdir is None:
                    raise KeyboardInterrupt("interrupted: nothing kept (no output folder: give one to make the run "
                                            "resumable)") from None
                raise GridInterrupted(exc.outcome, f"run it again with the same output folder ({work})") from None
            artifacts = {fname: (work / fname).read_text() for fname in ("study.json", "study.md")}
            artifacts["runs.json"] = [r for r in ResultData(summary, folder=work).runs() if "trace" in r]
        out = {k: summary[k] for k in ("study", "aggregate", "verdicts", "figures", "wall_time_s", "out") if k in summary}
        where = f" ({self.section})" if self.section else ""
        lines = [f"{name}{where}: {summary['computed']} runs computed, {summary['reused']} reused, "
                 f"{summary['wall_time_s']:.1f} s"]
        for v in summary.get("verdicts", []):
            state = "holds" if v["holds"] else ("n/a" if v["holds"] is None else "FAILS")
            lines.append(f"  [{state}] {v['claim']} (error on {v['error_on']})")
        return ExperimentResult("experiment", out, {"experiment": name, "options": opts.to_dict()},
                                tuple(study.figures), artifacts, experiment=name, options=opts, lines=lines)
