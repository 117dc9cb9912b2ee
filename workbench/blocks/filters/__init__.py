"""Signal filters: the third-order low pass / smoother (3.32)/(4.1), the affine moving windows
(§4.2), the UKF (§4.5.1 III, :mod:`.ukf`, :mod:`.ukf_filter`), chosen by name through
:data:`~workbench.blocks.filters.registry.FILTERS`."""
from workbench.blocks.filters.lowpass import ThirdOrderLowPass
from workbench.blocks.filters.registry import FILTERS, FilterKind, FilterLoop, make_filter

__all__ = ["ThirdOrderLowPass", "FILTERS", "FilterKind", "FilterLoop", "make_filter"]
