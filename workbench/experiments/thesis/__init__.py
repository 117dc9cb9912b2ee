"""The thesis against the workbench: the runs its claims need (:mod:`.runs`), the claims
(:mod:`.claims`, by chapter in :mod:`.chapter2` … :mod:`.chapter5`) and their readings — each
the setup, the passage it rests on and what it reads from those runs (:mod:`.readings`) —, their
judges — pure functions of the numbers returning a Verdict (:mod:`.judges`) — and the run of all
of them (:mod:`.reproduce`, ``workbench reproduce``)."""
