"""The UKF as a closed-loop filter: :class:`UKFFilter` gives
:class:`~workbench.blocks.filters.ukf.UKFEstimator` the filter interface of
:func:`workbench.loop.simulate.simulate`, and :func:`ukf_filter` builds one for a loop."""
from __future__ import annotations

import numpy as np

__all__ = ["UKFFilter", "ukf_filter"]


class UKFFilter:
    """``reset()`` / ``step(q_o)`` over a UKFEstimator: the control of the last step is read from
    the plant (``plant.applied_force``); the initial estimate is the plant's initial state (known:
    at rest)."""

    gives_acceleration = True

    def __init__(self, estimator, plant) -> None:
        self.estimator, self.plant = estimator, plant

    def reset(self) -> None:
        self.estimator.reset(self.plant.q, self.plant.qd)

    def step(self, q_measured):
        return self.estimator.step(q_measured, self.plant.applied_force)

    def diagnostics(self) -> dict:
        """Cholesky failures caught, resets to the model prediction, and the estimator's report."""
        return {"failures": int(self.estimator.failures), "resets": int(self.estimator.resets),
                "report": self.estimator.report()}

    def config(self) -> dict:
        return {"type": "ukf", **self.estimator.report()}


def ukf_filter(loop, config: str = "ukf-thesis", discretisation: str = "explicit", repair: bool = False) -> UKFFilter:
    """A UKF (the named configuration of :data:`~workbench.blocks.filters.ukf.UKF_CONFIGS`) predicting
    with the approximate variant of ``loop.model``, R from ``loop.noise_std`` where the configuration
    says so; a configuration with Q from the model error (q_noise = "model") gets σ_a a priori from
    the two variants along ``loop.reference`` (:func:`~workbench.blocks.filters.ukf.acceleration_error_std`)."""
    from workbench.blocks.filters.ukf import UKF_CONFIGS, UKFEstimator, acceleration_error_std

    if config not in UKF_CONFIGS:
        raise ValueError(f"config: unknown UKF configuration {config!r}; known: {sorted(UKF_CONFIGS)}")
    sigma_a = None
    if UKF_CONFIGS[config].q_noise == "model":
        if loop.reference is None:
            raise ValueError(f"reference: UKF configuration {config!r} derives Q from the nominal motion; give one")
        t = np.arange(loop.steps) * loop.dt
        qn, qdn, qddn = (np.array([loop.reference(ti)[i][0] for ti in t])[None] for i in range(3))
        sigma_a = acceleration_error_std(loop.model, "approximate", "exact", qn, qdn, qddn)
    est = UKFEstimator(loop.model, config, loop.dt, variant="approximate", noise_std=loop.noise_std, sigma_a=sigma_a,
                       discretisation=discretisation, repair=repair)
    return UKFFilter(est, loop.plant)
