"""The thesis' claims (:data:`CLAIMS`), each judged under the readings its passages admit, and the
runs they need (:data:`~.runs.RUNS`).

Every outcome the thesis reports for its experiments (../shared/EXPERIMENTS.md) is a
:class:`~.readings.Claim`; each of its :class:`~.readings.Reading` s is one row of
``workbench reproduce``: the setup, the passage it rests on (quoted, numbered), the criterion
(fixed before the runs), the measured numbers and the verdict of a pure judge
(:mod:`.judges`, a :class:`~workbench.experiments.verdicts.Verdict`: holds, fails or not testable
as set up). A claim's verdict over its readings is "depends on reading" where some hold and some
fail (:func:`~.judges.claim_outcome`).
The claims live by chapter in :mod:`.chapter2` … :mod:`.chapter5`.
"""
from __future__ import annotations

from workbench.experiments.thesis import chapter2, chapter3, chapter4, chapter5
from workbench.experiments.thesis.judges import claim_outcome
from workbench.experiments.thesis.readings import Claim, Reading
from workbench.experiments.thesis.runs import RUNS, SIZES, Run

__all__ = ["Claim", "Reading", "Run", "RUNS", "CLAIMS", "SIZES", "claim_outcome"]

CLAIMS: tuple[Claim, ...] = chapter2.CLAIMS + chapter3.CLAIMS + chapter4.CLAIMS + chapter5.CLAIMS

_unknown = sorted({k for c in CLAIMS for k in c.runs} - set(RUNS))
if _unknown:  # a claim names a run that is not declared: a programming error, caught at import
    raise RuntimeError(f"thesis claims name undeclared runs: {_unknown}")
