"""Grids of runs: the one resumable runner (:mod:`.runner`) on its executors (:mod:`.executors`:
serial and processes; :mod:`.dask_cluster`; their interface :mod:`.executor_base`), and its two
front ends, studies (:mod:`.study`; one run as an experiment: :mod:`.study_experiment`; their
claims, judged on the aggregate: :mod:`.claims`) and sweeps (:mod:`.sweep`, files read by
:mod:`.sweep_spec`)."""
