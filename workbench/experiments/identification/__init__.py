"""Parameter identification (thesis chapter 5): the closed-loop runs and measures (:mod:`.runs`),
the online and offline PSO experiments (:mod:`.pso_online`, :mod:`.pso_offline`) and identification
from any saved run's log (:mod:`.from_log`, ``workbench identify``)."""
