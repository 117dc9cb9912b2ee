"""Head-to-head comparison of formulations × solvers on one scenario: the run and its typed
result (:mod:`.comparison`) and its verdict (:mod:`.verdict`); the reduction variants of one
static problem side by side (:mod:`.reduction`, the §2.1.1 experiment kind)."""
