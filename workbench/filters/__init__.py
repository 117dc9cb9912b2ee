"""Signal filters: the third-order low-pass / smoother of eqs. (3.32) and (4.1)."""
from .lowpass import ThirdOrderLowPass

__all__ = ["ThirdOrderLowPass"]
