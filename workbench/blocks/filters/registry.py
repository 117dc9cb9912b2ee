"""Filters chosen by name: :data:`FILTERS` maps ``affine`` (§4.2), ``lowpass`` (4.1), ``ukf``
(§4.5.1 III) and ``none`` to factories ``factory(loop, **options)`` that build the filter of one
closed loop (None: the controller sees the measurement itself).

A filter has ``reset()`` and ``step(q_measured) -> (q, q̇, q̈)`` (the interface of
:func:`workbench.loop.simulate.simulate`); a filter that can fail and recover also offers
``diagnostics() -> {"failures", "resets", "report"}``. A new filter is one module of
:mod:`workbench.blocks.filters` (the registry's home, imported whole on the first lookup) with
one registration::

    FILTERS.add("median", FilterKind("median", lambda loop, width=5: MedianFilter(width, loop.dt),
                                     ("width",), "running median"))

The built-in ones register here, their factories importing the filter modules when called.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from workbench.core.registry import Registry

__all__ = ["FilterLoop", "FilterKind", "FILTERS", "make_filter"]


@dataclass(frozen=True)
class FilterLoop:
    """What a filter factory may need of the loop it sits in.

    dt: step δt [s]; steps: loop length; plant: the simulated plant (its state at reset and the
    force it applied last, for a model-based filter); model: the controllers' model (a
    model-based filter predicts with its ``approximate`` variant); noise_std: the sensor
    noise's standard deviation [m]; reference: t -> (q^N, q̇^N, q̈^N) of the motion tracked.
    """

    dt: float
    steps: int
    plant: Any = None
    model: Any = None
    noise_std: float = 0.0
    reference: Callable[[float], tuple] | None = None


@dataclass(frozen=True)
class FilterKind:
    """A registered filter: ``build(loop, **options)`` and the option names it takes."""

    name: str
    build: Callable[..., Any]
    options: tuple[str, ...]
    description: str = ""


FILTERS: Registry[FilterKind] = Registry("filter", home="workbench.blocks.filters")


def make_filter(name: str, loop: FilterLoop, **options: Any):
    """The filter ``name`` of :data:`FILTERS` for ``loop`` (an unknown name or option: ValueError)."""
    kind = FILTERS.get(name)
    unknown = sorted(set(options) - set(kind.options))
    if unknown:
        raise ValueError(f"filter options: {unknown} not known to filter {name!r}; known: {list(kind.options)}")
    return kind.build(loop, **options)


def _affine(loop: FilterLoop, window: int = 30):
    from workbench.blocks.filters.affine import AffineWindowCascade
    return AffineWindowCascade(int(window), loop.dt)


def _lowpass(loop: FilterLoop, Lambda_filt: float = 250.0):
    from workbench.blocks.filters.lowpass import ThirdOrderLowPass
    return ThirdOrderLowPass(float(Lambda_filt), loop.dt)


def _ukf(loop: FilterLoop, config: str = "ukf-thesis", discretisation: str = "explicit", repair: bool = False):
    from workbench.blocks.filters.ukf_filter import ukf_filter
    return ukf_filter(loop, config, discretisation=discretisation, repair=bool(repair))


FILTERS.add("affine", FilterKind("affine", _affine, ("window",), "cascade of affine moving windows, §4.2 (window L)"))
FILTERS.add("lowpass", FilterKind("lowpass", _lowpass, ("Lambda_filt",), "third-order low pass (4.1), Λ_filt [1/s]"))
FILTERS.add("ukf", FilterKind("ukf", _ukf, ("config", "discretisation", "repair"),
                              "FilterPy UKF on the approximate model (4.10), a named configuration"))
FILTERS.add("none", FilterKind("none", lambda loop: None, (), "no filter: the controller sees the measurement"))
