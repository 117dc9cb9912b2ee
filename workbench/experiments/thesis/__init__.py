"""The thesis against the workbench: its claims and their judges (:mod:`.claims`) and the run of
all of them (:mod:`.reproduce`, ``workbench reproduce``)."""
