"""Closed-loop experiments: the runner of adaptive vs non-adaptive runs (:mod:`.runner`), noisy
tracking runs judged by their errors (:mod:`.tracking`) and the tracking metrics (:mod:`.metrics`)."""
