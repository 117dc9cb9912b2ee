"""Grids of runs: the one resumable runner (:mod:`.runner`) on its executors (:mod:`.executors`),
and its two front ends, studies (:mod:`.study`; one run as an experiment: :mod:`.study_experiment`)
and sweeps (:mod:`.sweep`, files read by :mod:`.sweep_spec`)."""
