"""workbench.core.costs: the cost shapes of eqs. (3.29)/(3.31) as CasADi expressions."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from workbench.core import costs


def _derivatives(expr, z):
    g = ca.gradient(expr, z)
    return ca.Function("d", [z], [expr, g, ca.jacobian(g, z)])


@pytest.mark.parametrize("exponent", [1.0, 2.0, 3.0, 5.0, 2.5, 4.0, 7.0])
@pytest.mark.parametrize("smoothing", [costs.SMOOTHING, 1e-3, 0.0])
def test_abs_power_is_the_smoothed_power_with_its_derivatives(exponent, smoothing):
    """(z² + ε²)^(P/2) − ε^P however it is written (a half-integer P/2 as y^k·√y): value,
    gradient and Hessian equal the plain power's to rounding."""
    z = ca.SX.sym("z")
    mine = _derivatives(costs.abs_power(z, exponent, smoothing), z)
    plain = _derivatives(ca.power(z * z + smoothing**2, exponent / 2) - smoothing**exponent, z)
    for v in [-3.0, -0.7, -1e-3, 0.25, 1.0, 2.5, 40.0]:
        for a, b in zip(mine(v), plain(v)):
            np.testing.assert_allclose(float(a), float(b), rtol=1e-13, atol=1e-300)


@pytest.mark.parametrize("exponent", [1.0, 3.0, 5.0])
def test_half_integer_powers_need_no_pow_call(exponent):
    """P = 3 of (3.29): C's pow() costs tens of cycles per call, √ one instruction."""
    z = ca.SX.sym("z")
    expr = costs.quadratic_inside_power_outside(z, 0.1, exponent)
    f = ca.Function("c", [z], [expr, ca.hessian(expr, z)[0]])
    ops = {f.instruction_id(k) for k in range(f.n_instructions())}
    assert not ops & {ca.OP_POW, ca.OP_CONSTPOW}
    assert float(f(0.3)[0]) == pytest.approx(3.0**exponent, rel=1e-6)  # z/Δ = 3, ε = 1e-6
