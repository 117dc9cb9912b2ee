"""Signal filters: the third-order low-pass / smoother of eqs. (3.32) and (4.1)."""
from workbench.blocks.filters.lowpass import ThirdOrderLowPass

__all__ = ["ThirdOrderLowPass"]
