"""The thesis against the workbench: the runs its claims need (:mod:`.runs`), the claims and what
each reads from those runs (:mod:`.claims`), their judges — pure functions of the numbers
(:mod:`.judges`) — and the run of all of them (:mod:`.reproduce`, ``workbench reproduce``)."""
