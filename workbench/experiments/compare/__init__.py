"""Head-to-head comparison of formulations × solvers on one scenario: the run and its typed
result (:mod:`.comparison`) and its verdict (:mod:`.verdict`)."""
