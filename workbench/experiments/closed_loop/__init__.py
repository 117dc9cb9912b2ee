"""Closed-loop experiments: the runner of adaptive vs non-adaptive runs (:mod:`.runner`, the
:class:`~.runner.ClosedLoopExperiment` kind), the receding-horizon controller a run declares and
its solver defaults (:mod:`.controller`), noisy tracking runs judged by their errors
(:mod:`.tracking`), their typed cases, studies and one-case experiment (:mod:`.tracking_study`)
and the tracking metrics (:mod:`.metrics`)."""
