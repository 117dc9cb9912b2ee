"""What guards the API boundary: a Ctrl-C that stops the run whichever code it lands in
(:mod:`~workbench.core.boundary.interrupt`), files read back through their schemas
(:mod:`~workbench.core.boundary.schemas`) and the checks of a horizon problem's numbers and
model before any NLP is built (:mod:`~workbench.core.boundary.problem_checks`), and the one wrapper
every user function is called through, with expressions checked for meaning
(:func:`workbench.core.boundary.validation.call_user`)."""
